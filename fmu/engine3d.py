"""The 3-D FMU's numerical core: both subsystems on one configuration grid, coupled by joint 1's rate.

:class:`Spec3D` packs, at every node of the (theta2, theta3) grid of :class:`fmu.engine.ModeGrid`,
the horizontal modes (``modal.solve_modes``) and the vertical ones (``modal.solve_vertical_modes``,
which depend on theta3 only and are solved once per theta3), their models (inputs: the horizontal
``modal.response.INPUT_NAMES`` then ``modal.arm3d.VERTICAL_INPUTS``; outputs: ``OUTPUT_NAMES`` then
``VERTICAL_OUTPUT_NAMES``) and the inter-plane coupling matrix Gamma (``modal.interplane``). The grid's
sign alignment, interpolation and state transfer then work on the joint mode set unchanged: its
cross inner products are block diagonal (the planes are orthogonal), so are the transfers.

:class:`Engine3D` is :class:`fmu.engine.ModalEngine` with that spec, plus the coupling: with joint 1
turning, the forces ``Q_h = -Gamma (alpha1 q_v + 2 omega1 q_v')`` and
``Q_v = Gamma^T (alpha1 q_h + 2 omega1 q_h')`` are held over each step at the mean of the state at
its start and end (an implicit trapezoid around the exact modal step: second order in the step,
and, the coupling being skew, free of artificial energy at constant omega1); a rate jump of joint
1 (sampled theta1) adds the impulse of the alpha1 part. The same step carries the in-plane Coriolis and
Euler terms of joints 2 and 3 (``modal.interplane.inplane_gyroscopic``), the link frames' turn in the
inter-plane Coriolis force (``modal.interplane.interplane_frame_coupling``) and joint 1's centrifugal
softening and tension (``modal.interplane.centrifugal_stiffness``). Without joint motion the two
planes step exactly and independently.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import typing

import numpy as np

from ._modal import (
    ArmParameters,
    Clamped,
    Gauges,
    ModalModel,
    SpringHinge,
    VERTICAL_INPUTS,
    SaggedState,
    VerticalLoadModel,
    centrifugal_stiffness,
    foreshortening_matrices,
    inplane_gyroscopic,
    interplane_coupling,
    interplane_frame_coupling,
    tip_in_base_frame,
    tip_in_plane,
    vertical_input_values,
    solve_modes,
    solve_vertical_modes,
)
from .engine import N_INPUTS, N_OUTPUTS, ModalEngine, _coefficients, _Layout


__all__ = ["Spec3D", "Engine3D", "InPlaneMotion", "InPlaneLoads", "N_INPUTS_3D", "N_OUTPUTS_3D", "VERTICAL_OFFSET_IN",
           "VERTICAL_OFFSET_OUT", "OUTPUTS_3D", "Arm3DStepper"]

#: Number of vertical outputs (``modal.vertical.VERTICAL_OUTPUT_NAMES``).
N_VERTICAL_OUTPUTS = 8
#: Inputs and outputs of the joint model: horizontal first, then vertical.
N_INPUTS_3D = N_INPUTS + len(VERTICAL_INPUTS)
N_OUTPUTS_3D = N_OUTPUTS + N_VERTICAL_OUTPUTS
#: Where the vertical inputs and outputs start.
VERTICAL_OFFSET_IN = N_INPUTS
VERTICAL_OFFSET_OUT = N_OUTPUTS


class _Layout3D(_Layout):
    """:class:`fmu.engine._Layout` plus, at the end of the vector: Gamma (n_h x n_v), the in-plane gyroscopic
    G2, G3 (n_v x n_v each), the foreshortening H2, H3 (n_h x n_h), V2, V3 (n_v x n_v) and the centrifugal
    stiffness C_h (n_h x n_h), C_v (n_v x n_v)."""

    def __init__(self, n_h: int, n_v: int):
        super().__init__(n_h + n_v, N_INPUTS_3D, N_OUTPUTS_3D)
        self.n_h, self.n_v = n_h, n_v
        k = self.size
        self.Gamma = slice(k, k + n_h * n_v)
        k += n_h * n_v
        self.G2 = slice(k, k + n_v * n_v)
        k += n_v * n_v
        self.G3 = slice(k, k + n_v * n_v)
        k += n_v * n_v
        self.H2 = slice(k, k + n_h * n_h)
        k += n_h * n_h
        self.H3 = slice(k, k + n_h * n_h)
        k += n_h * n_h
        self.V2 = slice(k, k + n_v * n_v)
        k += n_v * n_v
        self.V3 = slice(k, k + n_v * n_v)
        k += n_v * n_v
        self.Ch = slice(k, k + n_h * n_h)
        k += n_h * n_h
        self.Cv = slice(k, k + n_v * n_v)
        k += n_v * n_v
        self.F2 = slice(k, k + n_h * n_v)
        k += n_h * n_v
        self.F3 = slice(k, k + n_h * n_v)
        k += n_h * n_v
        #: the exact (nonlinear) static tip sag in the arm's plane, (outward, up) [m] (zeros without gravity's
        #: stiffness): the elastica of modal.gravity.SaggedState
        self.sag = slice(k, k + 2)
        self.size = k + 2

    def sign_multiplier(self, sigma: np.ndarray) -> np.ndarray:
        m = np.ones(self.size)
        m[:self.Gamma.start] = super().sign_multiplier(sigma)[:self.Gamma.start]
        m[self.Gamma] = m[self.F2] = m[self.F3] = np.outer(sigma[:self.n_h], sigma[self.n_h:]).ravel()
        sv = sigma[self.n_h:]
        m[self.G2] = m[self.G3] = m[self.V2] = m[self.V3] = m[self.Cv] = np.outer(sv, sv).ravel()
        sh = sigma[:self.n_h]
        m[self.H2] = m[self.H3] = m[self.Ch] = np.outer(sh, sh).ravel()
        return m


class _PairModes:
    """The horizontal and vertical modes of one node as one mode set (block-diagonal cross products)."""

    __slots__ = ("horizontal", "vertical")

    def __init__(self, horizontal, vertical):
        self.horizontal, self.vertical = horizontal, vertical

    def inner_product(self, other: "_PairModes") -> np.ndarray:
        ph = self.horizontal.inner_product(other.horizontal)
        pv = self.vertical.inner_product(other.vertical)
        nh, nv = ph.shape[0], pv.shape[0]
        P = np.zeros((nh + nv, ph.shape[1] + pv.shape[1]))
        P[:nh, :ph.shape[1]] = ph
        P[nh:, ph.shape[1]:] = pv
        return P


@functools.lru_cache(maxsize=512)
def _vertical_node(params: ArmParameters, theta3: float, shoulder, elbow, n_v: int, gauges: Gauges,
                   static_correction: bool, gravity: float = 0.0, theta2: float | None = None):
    """The vertical modes and model of one node: of theta3 alone without gravity's stiffness (theta2 None),
    else the preloaded modes (``solve_vertical_modes(..., gravity=, theta2=)``), whose exact static correction
    ``modal.vertical_loads.vertical_forced_fields`` gives with the preload."""
    if gravity:
        modes = solve_vertical_modes(params, theta3=theta3, shoulder=shoulder, elbow=elbow, n_modes=n_v,
                                     gravity=gravity, theta2=theta2)
    else:
        modes = solve_vertical_modes(params, theta3=theta3, shoulder=shoulder, elbow=elbow, n_modes=n_v)
    G2, G3 = inplane_gyroscopic(modes)
    return modes, VerticalLoadModel(modes, gauges=gauges, static_correction=static_correction), G2, G3


@dataclasses.dataclass(frozen=True)
class Spec3D:
    """Everything the 3-D mode tables depend on (hashable: it keys the grid cache).

    Parameters
    ----------
    params : ArmParameters
    joint : Clamped or PinnedSpring
        Joint 1 (named ``joint`` as in :class:`fmu.engine.ModelSpec`, whose grid code reads it).
    shoulder, elbow : Clamped or SpringHinge
        Joints 2 and 3.
    n_horizontal, n_vertical : int
        Modes kept per subsystem.
    torsion : bool
    gauges : Gauges
    static_correction : bool
    gravity : float, optional
        Gravitational acceleration [m/s^2] of the modes' gravity stiffness. 0 (default): the modes about the
        unloaded arm (gravity, if any, only loads them: the linear sag). Above 0: the modes about the weights'
        static state, the vertical plane with the links' axial preload (``solve_vertical_modes(...,
        gravity=g, theta2=theta2)``, now of theta2 and theta3) and the horizontal one with the preload, the
        bending-torsion coupling and the sag's geometry (``solve_modes(..., gravity=g, sag=True)``), both
        with their exact static correction. The stepper's ``g`` must then be the same.
    """

    params: ArmParameters
    joint: object
    shoulder: object = Clamped()
    elbow: object = Clamped()
    n_horizontal: int = 4
    n_vertical: int = 4
    torsion: bool = True
    gauges: Gauges = dataclasses.field(default_factory=Gauges)
    static_correction: bool = True
    gravity: float = 0.0

    n_inputs: typing.ClassVar[int] = N_INPUTS_3D
    n_outputs: typing.ClassVar[int] = N_OUTPUTS_3D

    @property
    def n_modes(self) -> int:
        """Modes of both subsystems."""
        return self.n_horizontal + self.n_vertical

    def make_layout(self) -> _Layout3D:
        return _Layout3D(self.n_horizontal, self.n_vertical)

    def solve_node(self, theta2: float, theta3: float) -> tuple[_PairModes, np.ndarray]:
        """Both subsystems' modes at (theta2, theta3) and the packed joint model with Gamma."""
        if self.gravity:
            h = solve_modes(self.params, theta2=theta2, theta3=theta3, joint=self.joint, n_modes=self.n_horizontal,
                            torsion=self.torsion, gravity=self.gravity, sag=True)
            v, vm, G2, G3 = _vertical_node(self.params, float(theta3), self.shoulder, self.elbow, self.n_vertical,
                                           self.gauges, self.static_correction, float(self.gravity), float(theta2))
        else:
            h = solve_modes(self.params, theta2=theta2, theta3=theta3, joint=self.joint, n_modes=self.n_horizontal,
                            torsion=self.torsion)
            v, vm, G2, G3 = _vertical_node(self.params, float(theta3), self.shoulder, self.elbow, self.n_vertical,
                                           self.gauges, self.static_correction)
        hm = ModalModel(h, gauges=self.gauges, static_correction=self.static_correction)
        nh, nv = self.n_horizontal, self.n_vertical
        n = nh + nv
        B = np.zeros((n, N_INPUTS_3D))
        B[:nh, :N_INPUTS] = hm.B
        B[nh:, N_INPUTS:] = vm.B
        C = np.zeros((N_OUTPUTS_3D, n))
        C[:N_OUTPUTS, :nh] = hm.C
        C[N_OUTPUTS:, nh:] = vm.C
        D = np.zeros((N_OUTPUTS_3D, N_INPUTS_3D))
        D[:N_OUTPUTS, :N_INPUTS] = hm.D
        D[N_OUTPUTS:, N_INPUTS:] = vm.D
        eta = np.concatenate([h.eta([self.params.L2])[:, 0], np.zeros(nv)])
        G = interplane_coupling(h, v, theta2=theta2)
        short = foreshortening_matrices(h, v)
        cent = centrifugal_stiffness(h, v, theta2=theta2)
        frame = interplane_frame_coupling(h, v, theta2=theta2)
        sag = np.zeros(2)
        if self.gravity:   # the exact static sag (the elastica with the servo joints' turns)
            state = SaggedState(self.params, theta2, theta3, self.gravity, shoulder=self.shoulder, elbow=self.elbow)
            sag[:] = state.tip_displacement
        vec = np.concatenate([h.omega, v.omega, B.ravel(), C.ravel(), D.ravel(), eta, G.ravel(), G2.ravel(), G3.ravel()]
                             + [m.ravel() for m in short] + [m.ravel() for m in cent] + [m.ravel() for m in frame]
                             + [sag])
        return _PairModes(h, v), vec


class Engine3D(ModalEngine):
    """Modal state of both subsystems, configuration following, exact steps, and the inter-plane coupling.

    The state is ``x = [q_h, q_v, q_h', q_v']``. :meth:`advance` takes joint 1's rate and
    acceleration over the step (the coupling's); everything else is :class:`fmu.engine.ModalEngine`.

    Parameters
    ----------
    spec : Spec3D
    theta2, theta3 : float
        Initial configuration [rad] (the grid's origin).
    damping_ratio, grid_step, shared
        As :class:`fmu.engine.ModalEngine`.

    Examples
    --------
    >>> from modal import ArmParameters, Clamped
    >>> eng = Engine3D(Spec3D(ArmParameters.preset(), Clamped()), math.pi / 2, 0.0, shared=False)
    >>> eng.n, len(eng.B[0])
    (8, 18)
    """

    def __init__(self, spec: Spec3D, theta2: float, theta3: float, *, damping_ratio: float = 0.0,
                 grid_step: float = math.radians(1.0), shared: bool = True):
        self.n_h, self.n_v = spec.n_horizontal, spec.n_vertical
        super().__init__(spec, theta2, theta3, damping_ratio=damping_ratio, grid_step=grid_step, shared=shared)

    def _set_model(self, vec: np.ndarray) -> None:
        super()._set_model(vec)
        L = self._layout
        self.Gamma = vec[L.Gamma].reshape(self.n_h, self.n_v)
        self.G2 = vec[L.G2].reshape(self.n_v, self.n_v)
        self.G3 = vec[L.G3].reshape(self.n_v, self.n_v)
        nh, nv = self.n_h, self.n_v
        self.shortening = (vec[L.H2].reshape(nh, nh), vec[L.H3].reshape(nh, nh), vec[L.V2].reshape(nv, nv),
                           vec[L.V3].reshape(nv, nv))
        self.centrifugal = (vec[L.Ch].reshape(nh, nh), vec[L.Cv].reshape(nv, nv))
        self.frame = (vec[L.F2].reshape(nh, nv), vec[L.F3].reshape(nh, nv))
        self.exact_sag = (float(vec[L.sag][0]), float(vec[L.sag][1]))
        self._skew = None
        self._coef_key = None
        self._sag_key = None
        self._short_full = None
        self._positive = bool(self.omega.min() > 0.0)  # both planes' modes: not ascending as a whole

    @property
    def skew(self) -> np.ndarray:
        """``S`` of the coupling forces ``Q_c = S (alpha1 q + 2 omega1 q')``, shape (n, n)."""
        S = self._skew
        if S is None:
            nh = self.n_h
            S = np.zeros((self.n, self.n))
            S[:nh, nh:] = -self.Gamma
            S[nh:, :nh] = self.Gamma.T
            self._skew = S
        return S

    def advance(self, dt: float, u, u_feed=None, *, omega1: float = 0.0, alpha1: float = 0.0, w2: float = 0.0,
                w3: float = 0.0, a2: float = 0.0, a3: float = 0.0) -> np.ndarray:
        """Advance over ``dt`` [s] with the inputs ``u`` (:data:`N_INPUTS_3D`) held; return the outputs.

        Parameters
        ----------
        dt : float
            Step [s].
        u : sequence of float
            Inputs held over the step (horizontal, then vertical).
        u_feed : sequence of float, optional
            Inputs for the outputs' feedthrough ``D u`` when they differ from the loads of the step
            (sampled joint motion loads the modes by impulses while the static correction follows the
            local mean accelerations; :meth:`fmu.engine.ModalEngine.advance`).
        omega1, alpha1 : float, optional
            Joint 1's rate and acceleration over the step [rad/s, rad/s^2], for the inter-plane
            coupling (``u`` carries alpha1 separately, as the horizontal rigid-rotation load).
        w2, w3, a2, a3 : float, optional
            Joints 2 and 3's rates and accelerations over the step in the vertical subsystem's sense
            (``w2 = -theta2'``, ``w3 = theta3'``), for the in-plane Coriolis and Euler terms
            (``modal.interplane.inplane_gyroscopic``).
        """
        if omega1 == 0.0 and alpha1 == 0.0 and w2 == 0.0 and w3 == 0.0 and a2 == 0.0 and a3 == 0.0:
            y = super().advance(dt, u)
        else:
            y = self._advance_coupled(dt, u, omega1, alpha1, w2, w3, a2, a3)
        if u_feed is not None:
            y = self.y = y + self.D @ (np.asarray(u_feed, dtype=float) - self._u_of(u))
        return y

    def _advance_coupled(self, dt: float, u, omega1: float, alpha1: float, w2: float, w3: float, a2: float,
                         a3: float) -> np.ndarray:
        n, nh = self.n, self.n_h
        uu = np.array(self._u_of(u))
        key = (dt, self.zeta)
        if self._coef_key != key:
            self._coef = _coefficients(self.omega, self.zeta, dt, self._positive)
            self._coef_key = key
        p00, p01, p10, p11, g0, g1 = self._coef
        S = self.skew
        # x+ = Phi x + Gam (B u + F (x + x+)/2),  F = [alpha1 S + E_a, 2 omega1 S + E_w] (E: in-plane Coriolis/Euler),
        # Phi and Gam diagonal per block: applied elementwise
        F = np.empty((n, 2 * n))
        np.multiply(S, alpha1, out=F[:, :n])
        np.multiply(S, 2.0 * omega1, out=F[:, n:])
        if omega1 != 0.0:  # centrifugal softening and tension, +omega1^2 C q
            w1s = omega1 * omega1
            Ch, Cv = self.centrifugal
            F[:nh, :nh] += w1s * Ch
            F[nh:, nh:n] += w1s * Cv
        if w2 != 0.0 or w3 != 0.0 or a2 != 0.0 or a3 != 0.0:
            F[nh:, nh:n] -= a2 * self.G2 + (a2 + a3) * self.G3
            F[nh:, n + nh:] -= 2.0 * (w2 * self.G2 + (w2 + w3) * self.G3)
            if omega1 != 0.0:  # the link frames' turn in the outward velocity of the inter-plane Coriolis force
                F2, F3 = self.frame
                F[:nh, nh:n] -= 2.0 * omega1 * (w2 * F2 + (w2 + w3) * F3)
        x = self.x
        q, v = x[:n], x[n:]
        Q = self.B @ uu
        base = np.concatenate([p00 * q + p01 * v + g0 * Q, p10 * q + p11 * v + g1 * Q])
        g = np.concatenate([g0, g1])
        # the trapezoid's fixed point, iterated from the explicit step: each iteration gains a factor ~ dt |F| / 2
        f = F @ x
        xn = base + g * np.concatenate([f, f])
        for _ in range(2):
            f = 0.5 * (F @ (x + xn))
            xn = base + g * np.concatenate([f, f])
        self.x = xn
        self.y = self.C @ self.x[:n] + self.D @ uu
        return self.y

    def impulse(self, delta_omega1: float, elapsed: float = 0.0) -> None:
        """A joint-1 rate jump ``delta_omega1`` [rad/s], ``elapsed`` [s] ago: the alpha1 load's and the coupling's impulse."""
        if delta_omega1 == 0.0:
            return
        n = self.n
        b = self.B[:, 2] * delta_omega1 + delta_omega1 * (self.skew @ self.x[:n])
        self._propagate_velocity_jump(b, elapsed)

    def inplane_impulse(self, delta_w2: float, delta_w3: float, elapsed: float = 0.0) -> None:
        """Rate jumps of joints 2 and 3 (vertical subsystem's sense: ``-Δtheta2'``, ``+Δtheta3'``), ``elapsed`` [s] ago:
        the impulses of the rotation2/rotation3 loads and of the in-plane Euler force."""
        if delta_w2 == 0.0 and delta_w3 == 0.0:
            return
        n, nh = self.n, self.n_h
        o = VERTICAL_OFFSET_IN
        b = self.B[:, o + 4] * delta_w2 + self.B[:, o + 5] * delta_w3
        qv = self.x[nh:n]
        b[nh:] -= (delta_w2 * self.G2 + (delta_w2 + delta_w3) * self.G3) @ qv
        self._propagate_velocity_jump(b, elapsed)

    def equilibrium(self, u) -> None:
        """Set the state to the static equilibrium under constant inputs ``u`` (e.g. gravity at rest).

        Raises
        ------
        ValueError
            With a rigid mode (a free joint has no equilibrium under load).
        """
        if not self._positive:
            raise ValueError("a free joint (K = 0) has no static equilibrium under load")
        n = self.n
        self.x = np.concatenate([(self.B @ self._u_of(u)) / self.omega**2, np.zeros(n)])
        self.y = self.outputs(u)

    def retuned(self, spec):  # pragma: no cover - the 3-D FMU does not tune joint stiffnesses during a run
        raise NotImplementedError("retuning the 3-D engine is not supported")


class InPlaneLoads(typing.NamedTuple):
    """What :class:`InPlaneMotion` gives for one step (project signs: theta2, theta3 as the joints count them).

    Attributes
    ----------
    jump2, jump3 : float
        Rate jumps of theta2 and theta3 [rad/s] to apply first (as impulses of rotation2 = -theta2'',
        rotation3 = +theta3'').
    elapsed : float
        How long ago the jumps happened [s] (0: now).
    alpha2, alpha3 : float
        Accelerations held over the step [rad/s^2].
    alpha2_feedthrough, alpha3_feedthrough : float
        Accelerations for the static correction's feedthrough [rad/s^2].
    omega2, omega3 : float
        Rates over the step [rad/s] (the centripetal loads).
    """

    jump2: float
    jump3: float
    elapsed: float
    alpha2: float
    alpha3: float
    alpha2_feedthrough: float
    alpha3_feedthrough: float
    omega2: float
    omega3: float


#: The in-plane loads of a step without joint-2 or joint-3 motion.
NO_INPLANE_MOTION = InPlaneLoads(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


class InPlaneMotion:
    """Bookkeeping of the joint-2 and joint-3 reference motion, as :class:`fmu.engine.Joint1Motion` for joint 1.

    From samples: theta2 and theta3 are taken as linear between the samples; each slope change
    is a rate jump, learned at the next sample and applied then, propagated exactly over the step it
    was late. From rates: the host's omega and alpha of each joint, alpha held over the step.

    Examples
    --------
    >>> m = InPlaneMotion(0.0, 0.0)
    >>> m.samples(0.0, 0.0, 0.01).jump2, m.samples(0.001, 0.0, 0.01).jump2   # first slope: 0.1 rad/s
    (0.0, 0.1)
    """

    __slots__ = ("t2", "t3", "rate2", "rate3", "h")

    def __init__(self, theta2: float, theta3: float):
        self.t2, self.t3 = float(theta2), float(theta3)
        self.rate2 = self.rate3 = 0.0
        self.h = 0.0

    def samples(self, theta2: float, theta3: float, dt: float) -> InPlaneLoads:
        """Loads of step ``[t, t + dt]`` from the samples theta2, theta3 at t."""
        if theta2 == self.t2 and theta3 == self.t3 and self.rate2 == 0.0 and self.rate3 == 0.0:
            self.h = dt
            return NO_INPLANE_MOTION
        if self.h > 0.0:
            s2, s3 = (theta2 - self.t2) / self.h, (theta3 - self.t3) / self.h
            j2, j3 = s2 - self.rate2, s3 - self.rate3
            loads = InPlaneLoads(j2, j3, self.h, 0.0, 0.0, j2 / self.h, j3 / self.h, s2, s3)
        else:
            s2, s3 = self.rate2, self.rate3
            loads = InPlaneLoads(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, s2, s3)
        self.t2, self.t3, self.rate2, self.rate3, self.h = theta2, theta3, s2, s3, dt
        return loads

    def rates(self, theta2: float, theta3: float, dt: float, omega2: float, alpha2: float, omega3: float,
              alpha3: float) -> InPlaneLoads:
        """Loads of the step from the host's rates and accelerations at t (the angles only place the arm)."""
        j2, j3 = omega2 - self.rate2, omega3 - self.rate3
        self.t2, self.t3, self.h = theta2, theta3, dt
        self.rate2, self.rate3 = omega2 + alpha2 * dt, omega3 + alpha3 * dt
        return InPlaneLoads(j2, j3, 0.0, alpha2, alpha3, alpha2, alpha3, omega2 + 0.5 * alpha2 * dt,
                            omega3 + 0.5 * alpha3 * dt)

    def get_state(self) -> list:
        """The state as a list of floats."""
        return [self.t2, self.t3, self.rate2, self.rate3, self.h]

    def set_state(self, state) -> None:
        """Restore :meth:`get_state`'s list."""
        self.t2, self.t3, self.rate2, self.rate3, self.h = (float(x) for x in state)


#: Outputs of :meth:`Arm3DStepper.outputs`, in order (SI; base frame x, y, z with z up; the arm's frame:
#: horizontal normal n = (-sin theta1, cos theta1, 0), outward r = (cos theta1, sin theta1, 0), up z).
OUTPUTS_3D = ("tip_x", "tip_y", "tip_z", "tip_horizontal", "tip_outward", "tip_vertical",
              "tip_velocity_x", "tip_velocity_y", "tip_velocity_z", "tip_acceleration_x", "tip_acceleration_y",
              "tip_acceleration_z", "strain_link2_h", "strain_link3_h", "shear_strain_link2", "strain_link2_v",
              "strain_link3_v", "joint1_reaction_torque", "joint2_reaction_torque", "joint3_reaction_torque",
              "theta1_joint", "theta2_joint", "theta3_joint", "sag_x", "sag_y", "sag_z")


class Arm3DStepper:
    """The 3-D arm per communication step, without FMI: joint motion of all three joints, loads, coupling, outputs.

    Joint 1 as :class:`fmu.engine.Joint1Motion` (samples or rates); joints 2 and 3 as
    :class:`InPlaneMotion`. The tip deflection is relative to the rigid arm at the reference
    angles (the prescribed angles of clamped joints, the servo references of spring joints); the
    rates are the elastic ones in the arm's (turning) frame, expressed in the base axes.

    Parameters
    ----------
    spec : Spec3D
    theta1, theta2, theta3 : float
        Initial joint angles [rad] (theta2, theta3: the grid's origin).
    damping_ratio : float, optional
    grid_step : float, optional
        Configuration grid spacing [rad].
    g : float, optional
        Gravitational acceleration [m/s^2] along -z (0: none). The arm starts at rest in its sagged
        equilibrium (not available with a free joint).
    joint_motion : {0, 1}, optional
        0: the joint angles are samples (linear between them); 1: the rates and accelerations are given.
    second_order : bool, optional
        Add the links' second-order shortening under bending to the tip displacement (default True;
        ``modal.arm3d.foreshortening_matrices``): the tip of a bent arm comes closer to the shoulder by
        a relative amount of order d/L, the leading difference from the geometrically exact arm in
        the plane. From the modal coordinates (the static correction's share is left out).
    shared : bool, optional
        Use the process-wide grid cache.

    Examples
    --------
    >>> from modal import ArmParameters, Clamped
    >>> s = Arm3DStepper(Spec3D(ArmParameters.preset(), Clamped()), 0.0, math.pi / 2, 0.0, g=9.81, shared=False)
    >>> y = s.outputs()
    >>> bool(y["tip_z"] < -0.05 and abs(y["tip_z"] - y["sag_z"]) < 1e-12)   # at rest in the sag
    True
    """

    def __init__(self, spec: Spec3D, theta1: float, theta2: float, theta3: float, *, damping_ratio: float = 0.0,
                 grid_step: float = math.radians(1.0), g: float = 0.0, joint_motion: int = 0, second_order: bool = True,
                 shared: bool = True):
        from .engine import Joint1Motion

        if spec.gravity and spec.gravity != g:
            raise ValueError(f"g = {g!r} m/s^2 is not allowed with spec.gravity = {spec.gravity!r} m/s^2: the modes' "
                             "gravity stiffness and the weights' load must have the same g")
        self.spec = spec
        self.second_order = bool(second_order)
        self.g = float(g)
        self.joint_motion = int(joint_motion)
        self.engine = Engine3D(spec, theta2, theta3, damping_ratio=damping_ratio, grid_step=grid_step, shared=shared)
        self.motion1 = Joint1Motion(theta1, theta2, theta3)
        self.motion23 = InPlaneMotion(theta2, theta3)
        self._last_u = self._inputs(0.0, 0.0, 0.0, (0.0, 0.0, 0.0), theta1, theta2, theta3, 0.0, 0.0, 0.0)
        if self.g != 0.0:
            self.engine.equilibrium(self._last_u)
        self._w1 = 0.0
        self._rates23 = (0.0, 0.0)
        self._refs = (float(theta1), float(theta2), float(theta3))
        self.y = self.engine.outputs(self._last_u)

    def _inputs(self, tau1, tau2, tau3, force, theta1, theta2, theta3, omega1, omega2, omega3,
                alpha2=0.0, alpha3=0.0, h_loads=(0.0, 0.0, 0.0)):
        """The engine's input vector at a configuration (the 3-D tip force split into the planes)."""
        c1, s1 = math.cos(theta1), math.sin(theta1)
        fx, fy, fz = force
        f_h = -s1 * fx + c1 * fy
        f_r = c1 * fx + s1 * fy
        b3 = theta2 - theta3
        sb, cb = math.sin(b3), math.cos(b3)
        f_ax, f_no = f_r * sb + fz * cb, -f_r * cb + fz * sb
        v = vertical_input_values(theta2, tau2, tau3, f_ax, f_no, alpha2, alpha3, omega2, omega3, omega1, self.g)
        return np.array([tau1, f_h, h_loads[0], h_loads[1], h_loads[2]] + v)

    def step(self, dt: float, *, theta1: float, theta2: float, theta3: float, tau1: float = 0.0, tau2: float = 0.0,
             tau3: float = 0.0, force=(0.0, 0.0, 0.0), omega1: float = 0.0, alpha1: float = 0.0,
             omega2: float = 0.0, alpha2: float = 0.0, omega3: float = 0.0, alpha3: float = 0.0) -> dict:
        """Advance over ``[t, t + dt]`` with the joint angles (and, with joint_motion = 1, rates) at t and the
        loads held; return :meth:`outputs` at t + dt."""
        eng = self.engine
        if self.joint_motion == 0:
            l1 = self.motion1.samples(theta1, theta2, theta3, dt)
            l23 = self.motion23.samples(theta2, theta3, dt)
        else:
            l1 = self.motion1.rates(theta1, theta2, theta3, dt, omega1, alpha1)
            l23 = self.motion23.rates(theta2, theta3, dt, omega2, alpha2, omega3, alpha3)
        # rate jumps happened in the model of the last step: apply them before moving
        if l1.impulse != 0.0:
            eng.impulse(l1.impulse, l1.elapsed)
        if l23.jump2 != 0.0 or l23.jump3 != 0.0:
            eng.inplane_impulse(-l23.jump2, l23.jump3, l23.elapsed)
        if theta2 != eng.t2 or theta3 != eng.t3:
            eng.set_configuration(theta2, theta3)
        w1 = self.motion1.rate  # joint 1's rate over the step
        u = self._inputs(tau1, tau2, tau3, force, theta1, theta2, theta3, w1, l23.omega2, l23.omega3,
                            l23.alpha2, l23.alpha3, (l1.alpha1, l1.coriolis2, l1.coriolis3))
        uf = u.copy()
        uf[2] = l1.alpha1_feedthrough
        uf[VERTICAL_OFFSET_IN + 4] = -l23.alpha2_feedthrough
        uf[VERTICAL_OFFSET_IN + 5] = l23.alpha3_feedthrough
        same = uf[2] == u[2] and uf[VERTICAL_OFFSET_IN + 4] == u[VERTICAL_OFFSET_IN + 4] \
            and uf[VERTICAL_OFFSET_IN + 5] == u[VERTICAL_OFFSET_IN + 5]
        self.y = eng.advance(dt, u, None if same else uf, omega1=w1, alpha1=l1.alpha1, w2=-l23.omega2, w3=l23.omega3,
                             a2=-l23.alpha2, a3=l23.alpha3)
        self._rates23 = (-l23.omega2, l23.omega3)
        self._last_u = u
        self._w1 = w1
        self._refs = (self.motion1.theta_end, theta2 + self.motion23.rate2 * dt, theta3 + self.motion23.rate3 * dt)
        return self.outputs()

    def _in_plane(self, q: np.ndarray, tip_axial: float, tip_normal: float) -> tuple[float, float]:
        """The in-plane tip displacement (outward, up) [m], with the links' shortening of modal state q if asked."""
        eng = self.engine
        t2, t3 = eng.t2, eng.t3
        out_r, up = tip_in_plane(t2, t3, tip_axial, tip_normal)
        if self.second_order:  # the links' shortening under bending, -s2 e2 - s3 e3 (modal.arm3d.foreshortening_matrices)
            S = eng._short_full
            if S is None:  # block-diagonal forms of both planes, once per model
                nh, n = eng.n_h, eng.n
                H2, H3, V2, V3 = eng.shortening
                S = np.zeros((2, n, n))
                S[0, :nh, :nh], S[0, nh:, nh:], S[1, :nh, :nh], S[1, nh:, nh:] = H2, V2, H3, V3
                eng._short_full = S
            s2, s3 = (0.5 * ((S @ q) @ q)).tolist()
            b3 = t2 - t3
            out_r -= s2 * math.sin(t2) + s3 * math.sin(b3)
            up -= s2 * math.cos(t2) + s3 * math.cos(b3)
        return out_r, up

    def _sag_in_plane(self) -> tuple[float, float]:
        """The linear model's static tip sag in the arm's plane, (outward, up) [m], cached per configuration."""
        eng = self.engine
        t2, t3 = eng.t2, eng.t3
        key = (t2, t3)
        if eng._sag_key != key:  # the sag (in the arm's plane) changes only with the configuration and model
            o = VERTICAL_OFFSET_OUT
            ug = np.zeros(N_INPUTS_3D)
            ug[VERTICAL_OFFSET_IN + 8] = -self.g * math.cos(t2)
            ug[VERTICAL_OFFSET_IN + 9] = -self.g * math.sin(t2)
            ys = eng.static_outputs(ug)
            eng._sag = self._in_plane((eng.B @ ug) / eng.omega**2, float(ys[o]), float(ys[o + 1]))
            eng._sag_key = key
        return eng._sag

    def outputs(self) -> dict:
        """The :data:`OUTPUTS_3D` at the current state, as a dict of floats."""
        eng = self.engine
        y = self.y
        t1, t2r, t3r = self._refs
        t2, t3 = eng.t2, eng.t3
        o = VERTICAL_OFFSET_OUT
        horiz = float(y[0])
        out_r, up = self._in_plane(eng.x[:eng.n], float(y[o]), float(y[o + 1]))
        if self.g != 0.0:
            sag_plane = self._sag_in_plane()
            if self.engine.spec.gravity:   # about the exact sag: its static part replaces the linear one
                out_r += eng.exact_sag[0] - sag_plane[0]
                up += eng.exact_sag[1] - sag_plane[1]
                sag_plane = eng.exact_sag
        tip = tip_in_base_frame(t1, horiz, out_r, up)
        # elastic rates: C q' and C q'' with q'' from the modal equations (the coupling forces included)
        n = eng.n
        q, v = eng.x[:n], eng.x[n:]
        w = eng.omega
        acc = eng.B @ self._last_u - (2.0 * eng.zeta) * w * v - w * w * q
        if self._w1 != 0.0:
            acc = acc + 2.0 * self._w1 * (eng.skew @ v)
            Ch, Cv = eng.centrifugal
            nh = eng.n_h
            acc[:nh] += self._w1**2 * (Ch @ q[:nh])
            acc[nh:] += self._w1**2 * (Cv @ q[nh:])
        w2, w3 = self._rates23
        if w2 != 0.0 or w3 != 0.0:
            nh = eng.n_h
            acc[nh:] -= 2.0 * (w2 * eng.G2 + (w2 + w3) * eng.G3) @ v[nh:]
            if self._w1 != 0.0:
                F2, F3 = eng.frame
                acc[:nh] -= 2.0 * self._w1 * (w2 * F2 + (w2 + w3) * F3) @ q[nh:]
        rows = eng.C[[0, o, o + 1]]
        vel_h, vel_a, vel_n = (rows @ v).tolist()
        acc_h, acc_a, acc_n = (rows @ acc).tolist()
        vel = tip_in_base_frame(t1, vel_h, *tip_in_plane(t2, t3, vel_a, vel_n))
        accel = tip_in_base_frame(t1, acc_h, *tip_in_plane(t2, t3, acc_a, acc_n))
        sag = tip_in_base_frame(t1, 0.0, *sag_plane) if self.g != 0.0 else (0.0, 0.0, 0.0)
        yl = y.tolist()
        vals = (*tip, horiz, out_r, up, *vel, *accel, yl[2], yl[3], yl[4], yl[o + 4], yl[o + 5], yl[5],
                -yl[o + 6], yl[o + 7], t1 + yl[1], t2r - yl[o + 2], t3r + yl[o + 3], *sag)
        return dict(zip(OUTPUTS_3D, vals))

    def get_state(self) -> dict:
        """The whole mutable state as plain Python values (JSON-able; floats round-trip exactly)."""
        return {"engine": self.engine.get_state(), "motion1": self.motion1.get_state(),
                "motion23": self.motion23.get_state(), "last_u": self._last_u.tolist(), "w1": self._w1,
                "rates23": list(self._rates23), "refs": list(self._refs), "y": self.y.tolist()}

    def set_state(self, state: dict) -> None:
        """Restore :meth:`get_state`'s dict (same spec, origin, g and joint_motion)."""
        self.engine.set_state(state["engine"])
        self.motion1.set_state(state["motion1"])
        self.motion23.set_state(state["motion23"])
        self._last_u = np.array(state["last_u"], dtype=float)
        self._w1 = float(state["w1"])
        self._rates23 = tuple(float(r) for r in state["rates23"])
        self._refs = tuple(float(r) for r in state["refs"])
        self.y = np.array(state["y"], dtype=float)
