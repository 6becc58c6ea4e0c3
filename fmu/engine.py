"""The FMU's numerical core: exact modal steps on modes that follow the arm's configuration.

Everything that runs per communication step is numpy (no scipy): the ``modal`` solver is only
called to compute the modes at the nodes of a configuration grid, once per node.

How the configuration update works
----------------------------------
The modes, and with them the model ``(omega, B, C, D)``, depend on the joint angles theta2 and
theta3. A full solve costs milliseconds, too slow for every step of a moving arm, so the model is
tabulated on a grid in (theta2, theta3) with spacing ``grid_step``, anchored at the configuration
at initialisation (so that a configuration which never moves is modelled exactly, from a solve at
that very configuration). Nodes are solved lazily, when the arm first enters a cell, and cached
per parameter set.

- **Model between nodes.** Per cell the corner nodes' mode shapes are brought to a common sign
  (by the sign of the diagonal of Eq. (37)'s cross inner products along the cell's edges), and
  ``omega``, ``B``, ``C``, ``D`` (and the elbow twist used below) are interpolated bilinearly. The
  interpolant is continuous across cell boundaries, so nothing jumps when the arm crosses one.
- **State transfer.** When the configuration moves by ``d``, the modal state is carried over with
  the Eq. (37) projection ``P = <new_j, old_i>``, which for a small move is
  ``P = I - d (S - W/2) + O(d^2)``: ``S`` is the skew "connection" of the modes, obtained on each
  cell edge from the exact projection between its two nodes (``S = -skew(P_edge)/length``,
  second-order accurate at the edge's midpoint, interpolated linearly across the cell), and
  ``W = dJc/dtheta3 eta(L2) eta(L2)^T`` is the change of the elbow's inertia weight (the only
  configuration-dependent weight of Eq. (37); taken at each edge's midpoint, which integrates
  it exactly to second order over the edge). The step transfer is ``T = I - X + X^2/2`` with
  ``X = d2 S2 + d3 (S3 - W/2)``: orthogonal to O(X^4) when W vanishes, so a moving undamped arm
  neither gains nor loses energy through the transfer. Over many small steps this is the limit
  of re-solving and projecting at every step; a long jump is walked cell by cell along the
  straight segment between the two configurations.
- **Time step.** Each mode is advanced exactly over the step with the inputs held (zero-order
  hold), closed form per mode (:func:`step_coefficients`).

Joint motion
------------
The model's coordinates are relative to the arm turning rigidly with the joint-1 reference
angle theta1 (the clamped joint's prescribed angle, the servo's reference): its acceleration
loads the modes through ``B[:, alpha1]`` (``modal.loads.rigid_rotation_load``), and its rate
times the rates of theta2 and theta3 through the Coriolis columns. :class:`Joint1Motion` turns
what the host gives into these loads, step by step:

- **samples** (``joint1_motion = 0``, the default): theta1 is taken as linear between the
  samples received at the communication points. Its acceleration is then a train of rate jumps
  at the samples. The jump at sample k-1, ``(theta1_k - theta1_(k-1))/h_(k-1) - rate``, is known
  only once sample k arrives, at the start of step k: it is applied then as a modal velocity jump
  propagated exactly over the step it was late (:meth:`ModalEngine.impulse` with ``elapsed``), so
  the state is the exact response to the piecewise-linear theta1; the outputs at a communication
  point miss only the effect of the last jump over one step (``O((w h)^2)`` of the response). Over
  step k the reference turns at the slope of the last interval, which also multiplies the rates of
  theta2 and theta3 (backward differences of their samples) in the Coriolis load. The static
  correction of the alpha1 load uses the jump divided by its interval (the local mean
  acceleration).
- **input derivatives** (a host that sets ``fmi2SetRealInputDerivatives`` on theta1; the native
  FMU, which declares ``canInterpolateInputs``): order 1 is the rate over the coming step, order 2
  the acceleration held over it (0 if not set). The jump between the rate the model has reached
  and the given one is applied at once (no delay), the acceleration loads the step.
- **rates** (``joint1_motion = 1``): the inputs omega1 and alpha1 (a multibody host), alpha1 held
  over the step; a jump of omega1 beyond what alpha1 explains is applied at once as a rate jump.
"""

from __future__ import annotations

import collections
import dataclasses
import math
import typing

import numpy as np

from ._modal import (
    SIN_THETA2_MIN,
    ArmParameters,
    Clamped,
    Gauges,
    ModalModel,
    PinnedSpring,
    solve_modes,
)


__all__ = [
    "Joint1Motion",
    "ModelSpec",
    "ModeGrid",
    "ModalEngine",
    "step_coefficients",
    "theta2_limits",
    "THETA3_LIMITS",
    "N_OUTPUTS",
    "N_INPUTS",
]

#: Limits of the relative elbow angle [rad].
THETA3_LIMITS = (-math.pi, math.pi)
#: Number of outputs of :meth:`ModalEngine.outputs` (the seven of ``modal.response.OUTPUT_NAMES``).
N_OUTPUTS = 7
#: Number of inputs of the modal model (``modal.response.INPUT_NAMES``: tau1, tip_force, alpha1,
#: coriolis2, coriolis3).
N_INPUTS = 5
#: Index of alpha1 among the inputs.
ALPHA1 = 2
#: Largest number of cached nodes per grid (least recently used are dropped; they are recomputed
#: identically when needed again).
MAX_NODES = 4096
#: Below this |diagonal| of an edge's cross inner product the grid is too coarse for a mode that
#: rotates fast (a close veering): a warning is queued.
AMBIGUOUS_OVERLAP = 0.5


def theta2_limits(joint) -> tuple[float, float]:
    """Accepted shoulder angles [rad]: [0, pi], or sin(theta2) >= SIN_THETA2_MIN for the pinned joint.

    Examples
    --------
    >>> from modal import Clamped
    >>> theta2_limits(Clamped()) == (0.0, math.pi)
    True
    """
    if isinstance(joint, PinnedSpring):
        lo = math.asin(SIN_THETA2_MIN)
        hi = math.pi - lo
        while math.sin(lo) < SIN_THETA2_MIN:  # round inwards, so that modal accepts both ends
            lo = math.nextafter(lo, math.pi)
        while math.sin(hi) < SIN_THETA2_MIN:
            hi = math.nextafter(hi, 0.0)
        return lo, hi
    return 0.0, math.pi


@dataclasses.dataclass(frozen=True)
class ModelSpec:
    """Everything the mode tables depend on (hashable: it keys the grid cache).

    Parameters
    ----------
    params : ArmParameters
    joint : Clamped or PinnedSpring
    n_modes : int
    torsion : bool
    gauges : Gauges
    static_correction : bool
    gravity : float, optional
        Gravitational acceleration [m/s^2]. 0 (default): no gravity, the model exactly as without this
        field. Above 0: the modes about the weights' sagged equilibrium (``solve_modes(..., gravity=,
        sag=True)``: the preload, the bending-torsion coupling and the sag's geometry; needs torsion) and
        the exact static correction of that model (:mod:`modal.gravity_statics`). The weights' own static
        deflection is the equilibrium the coordinates are measured from: it is not an output.
    """

    params: ArmParameters
    joint: object
    n_modes: int = 4
    torsion: bool = True
    gauges: Gauges = dataclasses.field(default_factory=Gauges)
    static_correction: bool = True
    gravity: float = 0.0

    #: Number of model inputs (``modal.response.INPUT_NAMES``) and outputs (``OUTPUT_NAMES``).
    n_inputs: typing.ClassVar[int] = N_INPUTS
    n_outputs: typing.ClassVar[int] = N_OUTPUTS

    def make_layout(self) -> "_Layout":
        """The packing of a node's model vector (see :meth:`solve_node`)."""
        return _Layout(self.n_modes)

    def solve(self, theta2: float, theta3: float):
        """The modes at (theta2, theta3) [rad] (with gravity: about the sag, ``solve_modes(..., sag=True)``)."""
        if self.gravity:
            return solve_modes(self.params, theta2=theta2, theta3=theta3, joint=self.joint, n_modes=self.n_modes,
                               torsion=self.torsion, gravity=self.gravity, sag=True)
        return solve_modes(self.params, theta2=theta2, theta3=theta3, joint=self.joint, n_modes=self.n_modes,
                           torsion=self.torsion)

    def solve_node(self, theta2: float, theta3: float) -> tuple[object, np.ndarray]:
        """The modes at (theta2, theta3) [rad] and their packed model ``[omega | B | C | D | eta(L2)]``.

        The modes object only needs ``inner_product(other)`` (Eq. (37) cross products), which the
        grid uses for sign alignment and the state transfer.
        """
        modes = self.solve(theta2, theta3)
        model = ModalModel(modes, gauges=self.gauges, static_correction=self.static_correction)
        eta = modes.eta([self.params.L2])[:, 0]
        return modes, np.concatenate([modes.omega, model.B.ravel(), model.C.ravel(), model.D.ravel(), eta])


def step_coefficients(omega: np.ndarray, zeta: float, dt: float) -> tuple[np.ndarray, ...]:
    """Exact zero-order-hold step of ``q'' + 2 zeta w q' + w^2 q = Q`` per mode.

    Returns ``(p00, p01, p10, p11, g0, g1)``: ``q+ = p00 q + p01 q' + g0 Q``,
    ``q'+ = p10 q + p11 q' + g1 Q`` (arrays may be shared between entries: do not modify).
    Closed forms for under-, critically and over-damped modes and for rigid modes (w = 0),
    written without overflow for large ``w dt`` and without cancellation in ``1 - p00`` for small
    ``w dt``.

    Parameters
    ----------
    omega : numpy.ndarray
        Circular frequencies [rad/s], >= 0.
    zeta : float
        Damping ratio, >= 0.
    dt : float
        Step [s], > 0.

    Examples
    --------
    >>> p00, p01, p10, p11, g0, g1 = step_coefficients(np.array([2.0]), 0.0, 0.5)
    >>> bool(np.isclose(p00[0], math.cos(1.0)) and np.isclose(g0[0], (1 - math.cos(1.0)) / 4))
    True
    """
    w = np.asarray(omega, dtype=float)
    return _coefficients(w, float(zeta), float(dt), bool(w.size) and float(w.min()) > 0.0)


def _coefficients(w: np.ndarray, zeta: float, dt: float, positive: bool) -> tuple[np.ndarray, ...]:
    if not positive:  # rigid modes: q'' = Q
        rigid = w == 0.0
        wf = np.where(rigid, 1.0, w)
        out = _coefficients(wf, zeta, dt, True)
        ones, zeros = np.ones_like(w), np.zeros_like(w)
        fill = (ones, ones * dt, zeros, ones, ones * (0.5 * dt * dt), ones * dt)
        return tuple(np.where(rigid, f, o) for f, o in zip(fill, out))
    if zeta == 0.0:
        x = w * dt
        c = np.cos(x)
        sn = np.sin(x)
        half = np.sin(0.5 * x)
        p01 = sn / w
        g0 = 2.0 * (half / w) ** 2  # (1 - cos x) / w^2 without cancellation
        return c, p01, -w * sn, c, g0, p01
    sig = zeta * w
    w2 = w * w
    if zeta < 1.0:
        wd = w * math.sqrt(1.0 - zeta * zeta)
        x = wd * dt
        e = np.exp(-sig * dt)
        c = np.cos(x)
        p01 = e * np.sin(x) / wd
        half = np.sin(0.5 * x)
        one_minus_p00 = -np.expm1(-sig * dt) + 2.0 * e * half * half - sig * p01
        p00 = 1.0 - one_minus_p00
        p11 = e * c - sig * p01
    elif zeta == 1.0:
        e = np.exp(-w * dt)
        p01 = e * dt
        one_minus_p00 = -np.expm1(-w * dt) - w * p01
        p00 = 1.0 - one_minus_p00
        p11 = e - w * p01
    else:  # overdamped: roots r1 = -w / (zeta + sqrt(zeta^2 - 1)) and r2 = -w (zeta + sqrt(zeta^2 - 1))
        k = zeta + math.sqrt(zeta * zeta - 1.0)
        r1, r2 = -w / k, -w * k
        e1, e2 = np.exp(r1 * dt), np.exp(r2 * dt)
        d = r2 - r1
        p01 = (e1 - e2) / (-d)
        one_minus_p00 = (-r2 * np.expm1(r1 * dt) + r1 * np.expm1(r2 * dt)) / d
        p00 = 1.0 - one_minus_p00
        p11 = (r2 * e2 - r1 * e1) / d
    return p00, p01, -w2 * p01, p11, one_minus_p00 / w2, p01


class _Layout:
    """Slices of a node's packed vector ``[omega | B (n x ni) | C (no x n) | D (no x ni) | eta(L2)]``."""

    def __init__(self, n: int, n_inputs: int = N_INPUTS, n_outputs: int = N_OUTPUTS):
        self.n = n
        self.n_inputs, self.n_outputs = n_inputs, n_outputs
        k = 0
        self.omega = slice(k, k + n)
        k += n
        self.B = slice(k, k + n_inputs * n)
        k += n_inputs * n
        self.C = slice(k, k + n_outputs * n)
        k += n_outputs * n
        self.D = slice(k, k + n_inputs * n_outputs)
        k += n_inputs * n_outputs
        self.eta = slice(k, k + n)
        k += n
        self.size = k

    def sign_multiplier(self, sigma: np.ndarray) -> np.ndarray:
        """Factors that flip mode k's entries (B rows, C columns, eta) by sigma[k]."""
        m = np.ones(self.size)
        m[self.B] = np.repeat(sigma, self.n_inputs)
        m[self.C] = np.tile(sigma, self.n_outputs)
        m[self.eta] = sigma
        return m


class _Node:
    __slots__ = ("modes", "vec")

    def __init__(self, modes, vec):
        self.modes = modes
        self.vec = vec


def _lerp(get, s: float) -> np.ndarray:
    """``(1 - s) get(0) + s get(1)``, without computing a side whose weight is zero."""
    if s == 0.0:
        return get(0)
    if s == 1.0:
        return get(1)
    return (1.0 - s) * get(0) + s * get(1)


class _Cell:
    """One grid cell: corners 0=(i,j), 1=(i,j+1), 2=(i+1,j), 3=(i+1,j+1), computed lazily."""

    def __init__(self, grid: "ModeGrid", i: int, j: int):
        self.grid = grid
        self.i, self.j = i, j
        self.x2 = (grid.coord2(i), grid.coord2(i + 1))
        self.x3 = (grid.coord3(j), grid.coord3(j + 1))
        self.w2 = self.x2[1] - self.x2[0]
        self.w3 = self.x3[1] - self.x3[0]
        n = grid.spec.n_modes
        self._keys = ((i, j), (i, j + 1), (i + 1, j), (i + 1, j + 1))
        self._sigma = [np.ones(n), None, None, None]
        self._V = [None, None, None, None]
        self._S3 = [None, None]  # along theta3 at theta2 = x2[0], x2[1]
        self._S2 = [None, None]  # along theta2 at theta3 = x3[0], x3[1]

    # signs of each corner's modes relative to corner 0 ----------------------------------
    def sigma(self, k: int) -> np.ndarray:
        s = self._sigma[k]
        if s is None:
            if k == 1:
                s = self._align(0, 1)
            elif k == 2:
                s = self._align(0, 2)
            else:
                s = self._align(1, 3)
                if self._sigma[2] is not None:
                    alt = self._align(2, 3)
                    if not np.array_equal(alt, s):
                        self.grid.warn(f"mode signs are inconsistent around the configuration cell at "
                                       f"theta2 = {self.x2[0]:.6g}..{self.x2[1]:.6g} rad, theta3 = "
                                       f"{self.x3[0]:.6g}..{self.x3[1]:.6g} rad: reduce config_grid_step")
            self._sigma[k] = s
        return s

    def _align(self, a: int, b: int) -> np.ndarray:
        P = self.grid.edge(self._keys[a], self._keys[b])
        d = np.diag(P) * self.sigma(a)
        if float(np.min(np.abs(d))) < AMBIGUOUS_OVERLAP:
            self.grid.warn(f"modes rotate fast between theta2, theta3 = {self.grid.coords(self._keys[a])} and "
                           f"{self.grid.coords(self._keys[b])} rad (smallest overlap {float(np.min(np.abs(d))):.3g}): "
                           "the interpolated modes are inaccurate there; reduce config_grid_step")
        return np.where(d < 0.0, -1.0, 1.0) * 1.0

    def corner(self, k: int) -> np.ndarray:
        v = self._V[k]
        if v is None:
            raw = self.grid.node(*self._keys[k]).vec
            v = raw if k == 0 else raw * self.grid.layout.sign_multiplier(self.sigma(k))
            self._V[k] = v
        return v

    def _edge_connection(self, a: int, b: int, length: float) -> np.ndarray:
        n = self.grid.spec.n_modes
        if length <= 0.0:
            return np.zeros((n, n))
        P = self.grid.edge(self._keys[a], self._keys[b])
        Pa = self.sigma(b)[:, None] * P * self.sigma(a)[None, :]
        return -(Pa - Pa.T) / (2.0 * length)

    def G3(self, r: int) -> np.ndarray:
        """Generator along theta3 on the edge at theta2 = x2[r]: ``S - W/2`` (W at the edge's midpoint)."""
        g = self._S3[r]
        if g is None:
            a, b = (0, 1) if r == 0 else (2, 3)
            g = self._edge_connection(a, b, self.w3)
            jc = self.grid.spec.params.Jc_sin2
            if jc != 0.0 and self.w3 > 0.0:
                L = self.grid.layout
                eta = 0.5 * (self.corner(a)[L.eta] + self.corner(b)[L.eta])
                g = g - (0.5 * jc * math.sin(self.x3[0] + self.x3[1])) * np.outer(eta, eta)
            self._S3[r] = g
        return g

    def S2(self, r: int) -> np.ndarray:
        s = self._S2[r]
        if s is None:
            s = self._S2[r] = self._edge_connection(0, 2, self.w2) if r == 0 else self._edge_connection(1, 3, self.w2)
        return s

    # interpolation -------------------------------------------------------------------------
    def weights(self, t2: float, t3: float) -> tuple[float, float]:
        s2 = (t2 - self.x2[0]) / self.w2 if self.w2 > 0.0 else 0.0
        s3 = (t3 - self.x3[0]) / self.w3 if self.w3 > 0.0 else 0.0
        return min(max(s2, 0.0), 1.0), min(max(s3, 0.0), 1.0)

    def values(self, s2: float, s3: float) -> np.ndarray:
        w = ((1.0 - s2) * (1.0 - s3), (1.0 - s2) * s3, s2 * (1.0 - s3), s2 * s3)
        out = None
        for k in range(4):
            if w[k] != 0.0:
                term = w[k] * self.corner(k)
                out = term if out is None else out + term
        return out

    def generator(self, s2: float, s3: float, d2: float, d3: float) -> np.ndarray:
        """``X`` of the transfer ``T = I - X + X^2/2`` for a move (d2, d3) [rad] centred at weights (s2, s3)."""
        X = None
        if d3 != 0.0:
            X = d3 * _lerp(self.G3, s2)
        if d2 != 0.0:
            X2 = d2 * _lerp(self.S2, s3)
            X = X2 if X is None else X + X2
        return X


class ModeGrid:
    """Lazily solved mode tables of one :class:`ModelSpec` on a grid anchored at ``origin``.

    Node (i, j) sits at ``(origin[0] + i h, origin[1] + j h)``, each coordinate clipped to its
    accepted range. Node (0, 0) is the origin itself, solved exactly.

    Parameters
    ----------
    spec : ModelSpec
    origin : tuple of float
        (theta2, theta3) [rad] of node (0, 0).
    step : float
        Grid spacing h [rad], > 0.
    """

    def __init__(self, spec: ModelSpec, origin: tuple[float, float], step: float):
        self.spec = spec
        self.origin = (float(origin[0]), float(origin[1]))
        self.step = float(step)
        self.lim2 = theta2_limits(spec.joint)
        self.lim3 = THETA3_LIMITS
        self.layout = spec.make_layout()
        self._nodes: collections.OrderedDict = collections.OrderedDict()
        self._edges: collections.OrderedDict = collections.OrderedDict()
        self._cells: collections.OrderedDict = collections.OrderedDict()
        self.messages: list[str] = []
        self._warned: set[str] = set()
        self.solves = 0

    def warn(self, msg: str) -> None:
        """Queue a warning once (the FMU logs the queue)."""
        if msg not in self._warned:
            self._warned.add(msg)
            self.messages.append(msg)

    def coord2(self, i: int) -> float:
        """theta2 of node row i [rad]."""
        return min(max(self.origin[0] + i * self.step, self.lim2[0]), self.lim2[1]) if i else self.origin[0]

    def coord3(self, j: int) -> float:
        """theta3 of node column j [rad]."""
        return min(max(self.origin[1] + j * self.step, self.lim3[0]), self.lim3[1]) if j else self.origin[1]

    def coords(self, key: tuple[int, int]) -> tuple[float, float]:
        """(theta2, theta3) of a node [rad], rounded for messages."""
        return (round(self.coord2(key[0]), 6), round(self.coord3(key[1]), 6))

    def cell_of(self, t2: float, t3: float) -> tuple[int, int]:
        """Index of the cell containing (t2, t3) (floor rule)."""
        h = self.step
        return (math.floor((t2 - self.origin[0]) / h), math.floor((t3 - self.origin[1]) / h))

    def node(self, i: int, j: int) -> _Node:
        """The solved node (i, j)."""
        key = (i, j)
        nd = self._nodes.get(key)
        if nd is not None:
            self._nodes.move_to_end(key)
            return nd
        modes, vec = self.spec.solve_node(self.coord2(i), self.coord3(j))
        nd = _Node(modes, vec)
        self.solves += 1
        self._nodes[key] = nd
        if len(self._nodes) > MAX_NODES:
            self._nodes.popitem(last=False)
        return nd

    def edge(self, a: tuple[int, int], b: tuple[int, int]) -> np.ndarray:
        """Eq. (37) cross inner products ``<b_j, a_i>`` (b's weights) of two nodes' raw modes."""
        key = (a, b)
        P = self._edges.get(key)
        if P is None:
            P = self.node(*b).modes.inner_product(self.node(*a).modes)
            self._edges[key] = P
            if len(self._edges) > 2 * MAX_NODES:
                self._edges.popitem(last=False)
        return P

    def cell(self, i: int, j: int) -> _Cell:
        """The cell (i, j)."""
        key = (i, j)
        c = self._cells.get(key)
        if c is None:
            c = self._cells[key] = _Cell(self, i, j)
            if len(self._cells) > MAX_NODES:
                self._cells.popitem(last=False)
        return c


_GRIDS: collections.OrderedDict = collections.OrderedDict()
_MAX_GRIDS = 8


def _shared_grid(spec: ModelSpec, origin: tuple[float, float], step: float) -> ModeGrid:
    key = (spec, float(origin[0]), float(origin[1]), float(step))
    g = _GRIDS.get(key)
    if g is None:
        g = _GRIDS[key] = ModeGrid(spec, origin, step)
        if len(_GRIDS) > _MAX_GRIDS:
            _GRIDS.popitem(last=False)
    else:
        _GRIDS.move_to_end(key)
    return g


class ModalEngine:
    """Modal state, configuration following and exact stepping of the arm (no FMI in here).

    The state is ``x = [q, q']`` in the modes of the current configuration. One step is one
    matrix product ``[x+, y+] = M [x, u]``, with ``M`` rebuilt only when the configuration or
    the step size changes.

    Parameters
    ----------
    spec : ModelSpec
    theta2, theta3 : float
        Initial configuration [rad], the grid's origin (modelled exactly).
    damping_ratio : float, optional
        Modal damping ratio of every mode.
    grid_step : float, optional
        Configuration grid spacing [rad].
    shared : bool, optional
        Use the process-wide grid cache (default), or a private grid.

    Examples
    --------
    >>> from modal import ArmParameters, PinnedSpring
    >>> spec = ModelSpec(ArmParameters.preset("paper"), PinnedSpring(K1=100.0))
    >>> eng = ModalEngine(spec, math.pi / 2, 0.0, shared=False)
    >>> round(float(eng.static_outputs([1.0, 0.0])[0]), 9)   # tau1 (L2 + L3) / K1
    0.0104
    """

    def __init__(self, spec: ModelSpec, theta2: float, theta3: float, *, damping_ratio: float = 0.0,
                 grid_step: float = math.radians(1.0), shared: bool = True):
        self.spec = spec
        self._pinned = isinstance(spec.joint, PinnedSpring)
        self.zeta = float(damping_ratio)
        self.origin = (float(theta2), float(theta3))
        self.grid_step = float(grid_step)
        self.grid = _shared_grid(spec, self.origin, grid_step) if shared else ModeGrid(spec, self.origin, grid_step)
        n = self.n = spec.n_modes
        self._layout = self.grid.layout
        self.x = np.zeros(2 * n)
        self.t2, self.t3 = self.origin
        self.cell_index = (0, 0)
        self._dt = None
        self._M = None
        ni, no = self._ni, self._no = spec.n_inputs, spec.n_outputs
        self._z = np.zeros(2 * n + ni)
        self._u = np.zeros(ni)
        ar = np.arange(n)
        ncol = 2 * n + ni
        self._diag_flat = np.concatenate((ar * ncol + ar, ar * ncol + n + ar, (n + ar) * ncol + ar,
                                          (n + ar) * ncol + n + ar))
        self._M_buf = np.zeros((2 * n + no, ncol))
        self._M_flat = self._M_buf.reshape(-1)
        cell = self.grid.cell(0, 0)
        self._s = cell.weights(self.t2, self.t3)
        self._set_model(cell.values(*self._s))
        self.y = self.outputs(self._u)

    # --- model at the current configuration ------------------------------------------------
    def _set_model(self, vec: np.ndarray) -> None:
        L = self._layout
        n = self.n
        self.omega = vec[L.omega]
        self.B = vec[L.B].reshape(n, self._ni)
        self.C = vec[L.C].reshape(self._no, n)
        self.D = vec[L.D].reshape(self._no, self._ni)
        self.eta = vec[L.eta]
        self._positive = bool(self.omega[0] > 0.0)  # omega ascending
        self._M = None
        self._moved = True

    def _build_step(self, dt: float) -> None:
        n = self.n
        p00, p01, p10, p11, g0, g1 = _coefficients(self.omega, self.zeta, dt, self._positive)
        M = self._M_buf
        self._M_flat[self._diag_flat] = np.concatenate((p00, p01, p10, p11))
        Gq = g0[:, None] * self.B
        M[:n, 2 * n:] = Gq
        M[n:2 * n, 2 * n:] = g1[:, None] * self.B
        M[2 * n:, :n] = self.C * p00
        M[2 * n:, n:2 * n] = self.C * p01
        M[2 * n:, 2 * n:] = self.C @ Gq + self.D
        self._M = M
        self._dt = float(dt)
        self._p01, self._p11 = p01, p11

    @property
    def q(self) -> np.ndarray:
        """Modal coordinates in the current configuration's modes (a view)."""
        return self.x[:self.n]

    @property
    def v(self) -> np.ndarray:
        """Modal velocities (a view)."""
        return self.x[self.n:]

    @property
    def frequencies_hz(self) -> np.ndarray:
        """Natural frequencies at the current configuration [Hz]."""
        return self.omega / (2.0 * math.pi)

    # --- configuration change --------------------------------------------------------------
    def set_configuration(self, theta2: float, theta3: float) -> None:
        """Move to (theta2, theta3) [rad], carrying the modal state along (see the module docstring)."""
        t2n, t3n = float(theta2), float(theta3)
        if t2n == self.t2 and t3n == self.t3:
            return
        cell = self.grid.cell(*self.cell_index)
        if cell.x2[0] <= t2n <= cell.x2[1] and cell.x3[0] <= t3n <= cell.x3[1]:
            # common case: the move stays inside the current cell
            s_old = self._s
            s_new = cell.weights(t2n, t3n)
            vec = cell.values(*s_new)
            X = cell.generator(0.5 * (s_old[0] + s_new[0]), 0.5 * (s_old[1] + s_new[1]),
                               t2n - self.t2, t3n - self.t3)
            self.x = _transport(self.x, X, self.n)
            self.t2, self.t3, self._s = t2n, t3n, s_new
            self._set_model(vec)
            return
        self._walk(t2n, t3n)

    def _walk(self, t2n: float, t3n: float) -> None:
        """Carry the state along the straight segment to (t2n, t3n), cell by cell."""
        i, j = self.cell_index
        a2, a3 = self.t2, self.t3
        x = self.x
        for _ in range(1000000):
            cell = self.grid.cell(i, j)
            d2, d3 = t2n - a2, t3n - a3
            lam, exit_ = 1.0, None
            if d2 > 0.0 and t2n > cell.x2[1]:
                lam, exit_ = (cell.x2[1] - a2) / d2, (1, 0)
            elif d2 < 0.0 and t2n < cell.x2[0]:
                lam, exit_ = (cell.x2[0] - a2) / d2, (-1, 0)
            if d3 > 0.0 and t3n > cell.x3[1]:
                l3 = (cell.x3[1] - a3) / d3
                if l3 < lam:
                    lam, exit_ = l3, (0, 1)
            elif d3 < 0.0 and t3n < cell.x3[0]:
                l3 = (cell.x3[0] - a3) / d3
                if l3 < lam:
                    lam, exit_ = l3, (0, -1)
            lam = min(max(lam, 0.0), 1.0)
            if exit_ is None:
                b2, b3 = t2n, t3n
            else:
                b2 = cell.x2[1] if exit_ == (1, 0) else cell.x2[0] if exit_ == (-1, 0) else a2 + lam * d2
                b3 = cell.x3[1] if exit_ == (0, 1) else cell.x3[0] if exit_ == (0, -1) else a3 + lam * d3
            p2, p3 = b2 - a2, b3 - a3
            if p2 != 0.0 or p3 != 0.0:
                s2, s3 = cell.weights(a2 + 0.5 * p2, a3 + 0.5 * p3)
                x = _transport(x, cell.generator(s2, s3, p2, p3), self.n)
            if exit_ is None:
                break
            if exit_ == (0, 1):
                x = x * np.tile(cell.sigma(1), 2)
                j += 1
            elif exit_ == (0, -1):
                j -= 1
                x = x * np.tile(self.grid.cell(i, j).sigma(1), 2)
            elif exit_ == (1, 0):
                x = x * np.tile(cell.sigma(2), 2)
                i += 1
            else:
                i -= 1
                x = x * np.tile(self.grid.cell(i, j).sigma(2), 2)
            a2, a3 = b2, b3
        else:  # pragma: no cover - a segment crosses at most a few thousand cells
            raise RuntimeError("configuration walk did not terminate")
        self.x = x
        self.cell_index = (i, j)
        self.t2, self.t3 = t2n, t3n
        cell = self.grid.cell(i, j)
        self._s = cell.weights(t2n, t3n)
        self._set_model(cell.values(*self._s))

    # --- time stepping ---------------------------------------------------------------------
    def _u_of(self, u) -> np.ndarray:
        buf = self._u
        k = len(u)
        buf[:k] = u
        buf[k:] = 0.0
        return buf

    def advance(self, dt: float, u, alpha1_feedthrough: float | None = None) -> np.ndarray:
        """Advance the state exactly over ``dt`` [s] with the inputs held; return the outputs after it.

        Parameters
        ----------
        dt : float
            Step [s].
        u : sequence of float
            Inputs in ``modal.response.INPUT_NAMES`` order (tau1, tip_force, alpha1, coriolis2,
            coriolis3; trailing ones may be left out), held over the step.
        alpha1_feedthrough : float, optional
            The joint-1 acceleration used in the outputs' feedthrough ``D u`` (the static
            correction) when it differs from the one that loads the modes over the step: with
            sampled theta1 the modes receive the acceleration as velocity impulses
            (:meth:`impulse`) while the quasi-static part of the truncated modes follows the
            acceleration's local mean.

        Returns
        -------
        numpy.ndarray
            The outputs (``modal.response.OUTPUT_NAMES`` order); their feedthrough ``D u`` uses the
            inputs of the step.
        """
        M = self._M
        if M is None or abs(dt - self._dt) > 1e-9 * self._dt:
            if self._moved:  # the model changed for this step only (a moving arm): no matrix to build
                self._moved = False
                uu = self._u_of(u)
                self._advance_once(dt, uu)
                return self._feed(alpha1_feedthrough, uu[ALPHA1])
            self._build_step(dt)
        z = self._z
        n2 = 2 * self.n
        z[:n2] = self.x
        if len(u) == self._ni:
            z[n2:] = u
        else:
            z[n2:] = self._u_of(u)
        r = self._M @ z
        self.x = r[:n2]
        self.y = r[n2:]
        return self._feed(alpha1_feedthrough, z[n2 + ALPHA1])

    def _feed(self, alpha_ft, alpha_force) -> np.ndarray:
        if alpha_ft is not None and alpha_ft != alpha_force:
            self.y = self.y + self.D[:, ALPHA1] * (alpha_ft - alpha_force)
        return self.y

    def _advance_once(self, dt: float, uu: np.ndarray) -> None:
        n = self.n
        p00, p01, p10, p11, g0, g1 = _coefficients(self.omega, self.zeta, dt, self._positive)
        Q = self.B @ uu
        q, v = self.x[:n], self.x[n:]
        qn = p00 * q + p01 * v + g0 * Q
        x = np.empty(2 * n)
        x[:n] = qn
        x[n:] = p10 * q + p11 * v + g1 * Q
        self.x = x
        self.y = self.C @ qn + self.D @ uu

    def impulse(self, delta_omega1: float, elapsed: float = 0.0) -> None:
        """A jump ``delta_omega1`` [rad/s] of the joint-1 (reference) rate, ``elapsed`` [s] ago.

        The rigid-rotation load of an acceleration impulse ``delta_omega1 delta(t)`` makes the modal
        velocities jump by ``B[:, alpha1] delta_omega1``; its free response over ``elapsed`` (at
        the current modes) is added, so that a jump learned one step late is applied exactly.
        """
        if delta_omega1 == 0.0:
            return
        self._propagate_velocity_jump(self.B[:, ALPHA1] * delta_omega1, elapsed)

    def _propagate_velocity_jump(self, b: np.ndarray, elapsed: float) -> None:
        """Add a modal velocity jump ``b`` that happened ``elapsed`` [s] ago, with its free response since."""
        n = self.n
        if elapsed == 0.0:
            self.x[n:] += b
            return
        if self._M is not None and abs(elapsed - self._dt) <= 1e-9 * self._dt:
            p01, p11 = self._p01, self._p11
        else:
            _, p01, _, p11, _, _ = _coefficients(self.omega, self.zeta, elapsed, self._positive)
        x = self.x.copy()
        x[:n] += p01 * b
        x[n:] += p11 * b
        self.x = x

    def outputs(self, u) -> np.ndarray:
        """The modal outputs ``C q + D u`` at the current state for inputs ``u`` (up to 5)."""
        return self.C @ self.x[:self.n] + self.D @ self._u_of(u)

    def static_outputs(self, u) -> np.ndarray:
        """Outputs at static equilibrium under constant inputs ``u`` at the current configuration."""
        uu = self._u_of(u)
        q = (self.B @ uu) / self.omega**2
        return self.C @ q + self.D @ uu

    def joint_rate(self) -> float:
        """Rate of the elastic joint rotation d(theta1_elastic)/dt [rad/s] (0 when clamped)."""
        if not self._pinned:
            return 0.0
        return float(self.C[1] @ self.x[self.n:])

    def tip_rates(self, u) -> tuple[float, float]:
        """Tip velocity ``c q'`` and acceleration ``c q''`` [m/s, m/s^2] of the modal state, ``c = C[tip_deflection]``.

        ``q'' = B u - 2 zeta w q' - w^2 q`` is the modal equation's at the current state with the inputs
        ``u`` (up to 5, ``modal.response.INPUT_NAMES`` order; those held over the step just taken). As
        ``modal.linear.state_space``'s tip_velocity and tip_acceleration: the static correction ``D u`` is
        constant while the inputs are held, so it contributes to neither.
        """
        n = self.n
        q, v = self.x[:n], self.x[n:]
        c = self.C[0]
        w = self.omega
        acc = self.B @ self._u_of(u) - (2.0 * self.zeta) * w * v - w * w * q
        return float(c @ v), float(c @ acc)

    def energy(self) -> float:
        """Mechanical energy of the modal state ``sum(q'^2 + w^2 q^2)/2`` [J]."""
        q, v = self.x[:self.n], self.x[self.n:]
        return 0.5 * float(v @ v + (self.omega * self.omega * q) @ q)

    # --- state -----------------------------------------------------------------------------
    # --- a change of the modes themselves (K1 tuned during a run) -----------------------------
    def retuned(self, spec: ModelSpec) -> "ModalEngine":
        """A new engine for ``spec`` (same n_modes; e.g. another K1: other modes), anchored at the current
        configuration, with the modal state carried by the Eq. (37) projection onto the new modes.

        ``q_new = P S q`` and the same for q', where ``P[j, i] = <new_j, old_i>`` at the current (theta2, theta3),
        ``old`` the exact modes of this engine's spec there, ``S`` their signs relative to this engine's basis
        (the overlap with the nearest corner of the current cell, in the cell's sign convention). The mass
        inner product does not depend on K1, so for a K1 change the displacement and velocity fields in the
        span of the modes are kept exactly. ``fmu/native`` does the same (``fa_engine_retune``).
        """
        if spec.n_modes != self.n:
            raise ValueError(f"n_modes = {spec.n_modes} differs from the engine's {self.n}")
        old_spec = self.spec
        t2, t3 = self.t2, self.t3
        cell = self.grid.cell(*self.cell_index)
        k = (2 if self._s[0] > 0.5 else 0) + (1 if self._s[1] > 0.5 else 0)
        corner = self.grid.node(*cell._keys[k]).modes
        old = old_spec.solve(t2, t3)
        d = np.diag(old.inner_product(corner)) * cell.sigma(k)
        signs = np.where(d < 0.0, -1.0, 1.0)
        new = ModalEngine(spec, t2, t3, damping_ratio=self.zeta, grid_step=self.grid_step)
        P = new.grid.node(0, 0).modes.inner_product(old) * signs[None, :]
        Y = self.x.reshape(2, self.n)
        new.x = (Y @ P.T).ravel()
        new.y = self.y.copy()
        return new

    def get_state(self) -> dict:
        """The whole mutable state, as plain Python values (JSON-able; floats round-trip exactly)."""
        return {"x": self.x.tolist(), "y": self.y.tolist(), "t2": self.t2, "t3": self.t3,
                "cell": list(self.cell_index), "dt": self._dt if self._M is not None else None,
                "moved": self._moved}

    def set_state(self, state: dict) -> None:
        """Restore :meth:`get_state`'s dict (same spec and origin)."""
        self.x = np.array(state["x"], dtype=float)
        self.y = np.array(state["y"], dtype=float)
        self.t2, self.t3 = float(state["t2"]), float(state["t3"])
        self.cell_index = (int(state["cell"][0]), int(state["cell"][1]))
        cell = self.grid.cell(*self.cell_index)
        self._s = cell.weights(self.t2, self.t3)
        self._set_model(cell.values(*self._s))
        self._dt = None
        if state["dt"] is not None:
            self._build_step(float(state["dt"]))
        self._moved = bool(state["moved"])


def _transport(x: np.ndarray, X: np.ndarray, n: int) -> np.ndarray:
    """Apply ``T = I - X + X^2/2`` to q and q' of ``x = [q, q']``."""
    Y = x.reshape(2, n)
    XY = Y @ X.T
    return (Y - XY + 0.5 * (XY @ X.T)).ravel()


class Joint1Motion:
    """Bookkeeping of the joint-1 reference motion (see "Joint motion" in the module docstring).

    Call :meth:`samples`, :meth:`derivatives` or :meth:`rates` once per step, before moving the
    configuration and advancing; it returns the loads for :class:`ModalEngine`. Afterwards
    ``theta_end`` and ``rate_end`` are the reference angle and rate at the end of the step.

    Parameters
    ----------
    theta1, theta2, theta3 : float
        The initial reference angle and configuration [rad].

    Examples
    --------
    >>> m = Joint1Motion(0.0, 1.5, 0.5)
    >>> m.samples(0.0, 1.5, 0.5, 0.01).impulse, m.samples(0.001, 1.5, 0.5, 0.01).impulse   # first slope: 0.1 rad/s
    (0.0, 0.1)
    """

    __slots__ = ("theta", "rate", "h", "t2", "t3", "theta_end", "rate_end")

    def __init__(self, theta1: float, theta2: float, theta3: float):
        self.theta = float(theta1)  # the reference angle at the start of the last step (its sample)
        self.rate = 0.0  # the reference rate at the end of the last step
        self.h = 0.0  # the last step's length (0: no step yet)
        self.t2, self.t3 = float(theta2), float(theta3)
        self.theta_end, self.rate_end = float(theta1), 0.0

    def _config_rates(self, theta2: float, theta3: float) -> tuple[float, float]:
        if self.h > 0.0:
            return (theta2 - self.t2) / self.h, (theta3 - self.t3) / self.h
        return 0.0, 0.0

    def _finish(self, theta1, theta2, theta3, dt, rate_start, alpha) -> None:
        self.theta, self.h, self.t2, self.t3 = theta1, dt, theta2, theta3
        self.rate = rate_start + alpha * dt
        self.theta_end = theta1 + (rate_start + 0.5 * alpha * dt) * dt
        self.rate_end = self.rate

    def samples(self, theta1: float, theta2: float, theta3: float, dt: float) -> "StepLoads":
        """Loads of step ``[t, t + dt]`` from the samples: theta1 (and theta2, theta3) at t."""
        if theta1 == self.theta and self.rate == 0.0 and theta2 == self.t2 and theta3 == self.t3:
            self.h = dt  # at rest (the common case): nothing moves
            return NO_MOTION
        r2, r3 = self._config_rates(theta2, theta3)
        if self.h > 0.0:
            slope = (theta1 - self.theta) / self.h
            jump = slope - self.rate
            loads = StepLoads(jump, self.h, 0.0, jump / self.h, slope * r2, slope * r3)
        else:
            slope = self.rate
            loads = StepLoads(0.0, 0.0, 0.0, 0.0, slope * r2, slope * r3)
        self._finish(theta1, theta2, theta3, dt, slope, 0.0)
        return loads

    def derivatives(self, theta1: float, theta2: float, theta3: float, dt: float, rate: float,
                    alpha: float = 0.0) -> "StepLoads":
        """Loads of the step from theta1 with its rate (and acceleration) at t given by the host."""
        r2, r3 = self._config_rates(theta2, theta3)
        jump = rate - self.rate
        self._finish(theta1, theta2, theta3, dt, rate, alpha)
        w_mid = rate + 0.5 * alpha * dt
        return StepLoads(jump, 0.0, alpha, alpha, w_mid * r2, w_mid * r3)

    def rates(self, theta1: float, theta2: float, theta3: float, dt: float, omega1: float,
              alpha1: float) -> "StepLoads":
        """Loads of the step from the inputs omega1 and alpha1 (theta1 only places the arm)."""
        return self.derivatives(theta1, theta2, theta3, dt, omega1, alpha1)

    def get_state(self) -> list:
        """The state as a list of floats."""
        return [self.theta, self.rate, self.h, self.t2, self.t3, self.theta_end, self.rate_end]

    def set_state(self, state) -> None:
        """Restore :meth:`get_state`'s list."""
        (self.theta, self.rate, self.h, self.t2, self.t3, self.theta_end, self.rate_end) = (float(x) for x in state)


class StepLoads(typing.NamedTuple):
    """What :class:`Joint1Motion` gives for one step.

    Attributes
    ----------
    impulse : float
        Jump of the reference rate [rad/s] to apply first (:meth:`ModalEngine.impulse`).
    elapsed : float
        How long ago the jump happened [s] (0: now).
    alpha1 : float
        Reference acceleration held over the step [rad/s^2].
    alpha1_feedthrough : float
        Acceleration for the static correction's feedthrough [rad/s^2].
    coriolis2, coriolis3 : float
        ``omega1 theta2'`` and ``omega1 theta3'`` over the step [rad^2/s^2].
    """

    impulse: float
    elapsed: float
    alpha1: float
    alpha1_feedthrough: float
    coriolis2: float
    coriolis3: float


#: The loads of a step without joint motion.
NO_MOTION = StepLoads(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
