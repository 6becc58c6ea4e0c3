"""The 3-D arm as the paper decomposes it: the vertical subsystem's inputs from joint motion and gravity, and 3-D outputs.

The horizontal subsystem (``modal.response.ModalModel``) keeps its inputs (tau1, the horizontal tip
force, alpha1, the Coriolis products). The vertical one gets, besides the joint torques and the
in-plane tip force, the loads of the arm's rigid motion and of gravity, all as columns of one
input matrix (:class:`VerticalLoadModel`, inputs :data:`VERTICAL_INPUTS`) with the exact static
correction. The inputs are in the vertical subsystem's own convention (in-plane rotations
counter-clockwise about e_z, docs/model.md 10.1); :func:`vertical_inputs` converts from the
project's joint angles, in which theta2 (from the upward vertical) grows clockwise about e_z:

    rotation2   = -theta2''             (the in-plane angular acceleration of the whole arm)
    rotation3   = +theta3''
    centripetal2 = theta2'^2,  centripetal3 = 2 w2 w3 + w3^2  with w2 = -theta2', w3 = theta3'
    uniform_e2, uniform_n2 = -g cos theta2, -g sin theta2      (gravity, "up" = cos e2 + sin n2)
    centrifugal_ee, _en, _nn = omega1^2 (sin^2, -sin cos, cos^2)(theta2)   (joint 1 turning)
    tau2 (vertical) = -tau2 (project: in the sense of theta2),  tau3 = +tau3

(``modal.vertical_loads.inplane_unit_loads`` defines each unit load). The inter-plane Coriolis
coupling is ``modal.interplane``.
"""

from __future__ import annotations

import math

import numpy as np

from ._validation import check_finite, check_in_range
from .interplane import _pair_quadrature
from .modes import FieldSet
from .response import Gauges
from .vertical import VERTICAL_OUTPUT_NAMES, VerticalModeSet
from .vertical_loads import VerticalLoad, inplane_unit_loads, vertical_forced_fields, vertical_generalized_force

__all__ = ["VERTICAL_INPUTS", "VerticalLoadModel", "vertical_inputs", "vertical_input_values", "tip_in_plane",
           "tip_in_base_frame",
           "foreshortening_matrices"]

#: Inputs of :class:`VerticalLoadModel`, in column order (vertical-subsystem signs; module docstring).
VERTICAL_INPUTS = ("tau2", "tau3", "tip_force_axial", "tip_force_normal", "rotation2", "rotation3",
                   "centripetal2", "centripetal3", "uniform_e2", "uniform_n2", "centrifugal_ee", "centrifugal_en",
                   "centrifugal_nn")


def _input_loads(modes: VerticalModeSet) -> list[VerticalLoad]:
    eq = modes.equation
    unit = inplane_unit_loads(modes.params, theta3=modes.theta3, shoulder=eq.shoulder, elbow=eq.elbow)
    point = [VerticalLoad(tau2=1.0), VerticalLoad(tau3=1.0), VerticalLoad(tip_force=(1.0, 0.0)),
             VerticalLoad(tip_force=(0.0, 1.0))]
    return point + [unit[name] for name in VERTICAL_INPUTS[4:]]


class VerticalLoadModel:
    """The in-plane modal model with every load of the 3-D arm as an input, with the exact static correction.

    ``q_j'' + 2 zeta w_j q_j' + w_j^2 q_j = (B u)_j``, ``y = C q + D u``, inputs
    :data:`VERTICAL_INPUTS`, outputs ``modal.vertical.VERTICAL_OUTPUT_NAMES``;
    ``D = G - C diag(1/w^2) B`` with G one exact static solve per input.

    Parameters
    ----------
    modes : VerticalModeSet
    gauges : modal.response.Gauges, optional
    static_correction : bool, optional
        Default True; not available with a free hinge (K = 0), where D is zero.

    Examples
    --------
    >>> from modal import ArmParameters, Clamped, solve_vertical_modes
    >>> p = ArmParameters.preset()
    >>> m = VerticalLoadModel(solve_vertical_modes(p, theta3=0.0, shoulder=Clamped(), elbow=Clamped(), n_modes=4))
    >>> u = vertical_inputs(theta2=math.pi / 2, g=9.81)
    >>> sag = m.static_outputs(u)[1]   # the tip's normal (upward) displacement under gravity [m]
    >>> bool(-0.2 < sag < -0.05)
    True
    """

    def __init__(self, modes: VerticalModeSet, *, gauges: Gauges | None = None, static_correction: bool = True):
        if not isinstance(modes, VerticalModeSet):
            raise TypeError(f"modes must be a VerticalModeSet, got {type(modes).__name__}")
        if gauges is not None and not isinstance(gauges, Gauges):
            raise TypeError(f"gauges must be a modal.response.Gauges, got {type(gauges).__name__}")
        self.modes = modes
        self.gauges = Gauges() if gauges is None else gauges
        self.omega = modes.omega
        loads = _input_loads(modes)
        self.B = np.stack([vertical_generalized_force(modes, ld) for ld in loads], axis=1)
        self.C = modes.outputs(self.gauges)
        self.static_correction = bool(static_correction) and not np.any(self.omega == 0.0)
        if self.static_correction:
            self.G = vertical_forced_fields(modes.equation, 0.0, loads).outputs(self.gauges)
            self.D = self.G - self.C @ (self.B / self.omega[:, None] ** 2)
        else:
            self.G = None
            self.D = np.zeros((len(VERTICAL_OUTPUT_NAMES), len(VERTICAL_INPUTS)))

    def static_outputs(self, u) -> np.ndarray:
        """Outputs at static equilibrium under constant inputs ``u`` (13,).

        Raises
        ------
        ValueError
            With a free hinge (K = 0), or for inputs of the wrong shape.
        """
        u = np.asarray(u, dtype=float)
        if u.shape != (len(VERTICAL_INPUTS),):
            raise ValueError(f"u has shape {u.shape}: it must be ({len(VERTICAL_INPUTS)},) ({', '.join(VERTICAL_INPUTS)})")
        if np.any(self.omega == 0.0):
            raise ValueError("K = 0.0 is not allowed for static outputs: a free hinge has no static equilibrium")
        return self.C @ ((self.B @ u) / self.omega**2) + self.D @ u


def vertical_inputs(*, theta2: float, tau2: float = 0.0, tau3: float = 0.0, tip_force_axial: float = 0.0,
                    tip_force_normal: float = 0.0, alpha2: float = 0.0, alpha3: float = 0.0, omega2: float = 0.0,
                    omega3: float = 0.0, omega1: float = 0.0, g: float = 0.0) -> np.ndarray:
    """The :data:`VERTICAL_INPUTS` vector from the project's joint quantities (module docstring).

    Parameters
    ----------
    theta2 : float
        Shoulder angle from the upward vertical [rad].
    tau2, tau3 : float, optional
        Joint torques in the sense of theta2 and theta3 [N m].
    tip_force_axial, tip_force_normal : float, optional
        In-plane tip force along e3 and n3 [N].
    alpha2, alpha3 : float, optional
        theta2'' and theta3'' (of the prescribed angles or the servo references) [rad/s^2].
    omega2, omega3 : float, optional
        theta2' and theta3' [rad/s].
    omega1 : float, optional
        Joint-1 rate [rad/s] (its centrifugal load).
    g : float, optional
        Gravitational acceleration [m/s^2] (0: no gravity).

    Returns
    -------
    numpy.ndarray, shape (13,)

    Examples
    --------
    >>> vertical_inputs(theta2=0.0, g=9.81)[8:10].tolist()   # link 2 upright: its axis e2 is "up"
    [-9.81, -0.0]
    """
    for name, x in (("theta2", theta2), ("tau2", tau2), ("tau3", tau3), ("tip_force_axial", tip_force_axial),
                    ("tip_force_normal", tip_force_normal), ("alpha2", alpha2), ("alpha3", alpha3),
                    ("omega2", omega2), ("omega3", omega3), ("omega1", omega1), ("g", g)):
        check_finite(name, x)
    return np.array(vertical_input_values(theta2, tau2, tau3, tip_force_axial, tip_force_normal, alpha2, alpha3,
                                          omega2, omega3, omega1, g))


def vertical_input_values(theta2, tau2, tau3, tip_force_axial, tip_force_normal, alpha2, alpha3, omega2, omega3,
                          omega1, g) -> list[float]:
    """:func:`vertical_inputs` without the checks, positional, as a list (the FMU's per-step path, whose inputs
    are checked when they are set)."""
    s2, c2 = math.sin(theta2), math.cos(theta2)
    w2, w3 = -omega2, omega3
    w1s = omega1 * omega1
    return [-tau2, tau3, tip_force_axial, tip_force_normal, -alpha2, alpha3, w2 * w2, 2.0 * w2 * w3 + w3 * w3,
            -g * c2, -g * s2, w1s * s2 * s2, -w1s * s2 * c2, w1s * c2 * c2]


def tip_in_plane(theta2: float, theta3: float, tip_axial: float, tip_normal: float) -> tuple[float, float]:
    """An in-plane tip displacement (along e3, n3) as (outward horizontal, upward) components [m].

    Examples
    --------
    >>> [round(v, 12) + 0.0 for v in tip_in_plane(math.pi / 2, 0.0, 0.0, 1.0)]   # horizontal arm: n3 is up
    [0.0, 1.0]
    """
    b3 = theta2 - theta3
    sb, cb = math.sin(b3), math.cos(b3)
    return tip_axial * sb - tip_normal * cb, tip_axial * cb + tip_normal * sb


def tip_in_base_frame(theta1: float, horizontal: float, outward: float, up: float) -> tuple[float, float, float]:
    """A tip displacement given in the arm's frame (horizontal normal n, outward r, up z) in the base frame [m].

    ``n = (-sin theta1, cos theta1, 0)``, ``r = (cos theta1, sin theta1, 0)``, ``z = (0, 0, 1)``.

    Examples
    --------
    >>> [round(v, 12) + 0.0 for v in tip_in_base_frame(math.pi / 2, 1.0, 2.0, 3.0)]
    [-1.0, 2.0, 3.0]
    """
    c1, s1 = math.cos(theta1), math.sin(theta1)
    return outward * c1 - horizontal * s1, outward * s1 + horizontal * c1, up


def foreshortening_matrices(horizontal: FieldSet, vertical) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The second-order shortening of each link in modal coordinates: ``(H2, H3, V2, V3)``.

    A bent link's end comes closer to its root by ``1/2 int (y'^2 + w'^2) dx`` along the link's
    undeformed axis (to second order; the fields' slopes are measured in the undeformed link frame,
    so link 3's include the rotation of the elbow). The linear model's tip displacement misses it;
    at a tip deflection d of an arm of length L it is of relative size about d/L along the links,
    the first-order part of the geometrically exact arm's difference (``fmu.engine3d`` adds it
    to the 3-D tip outputs). With modal coordinates q_h, q_v the shortenings are

        s2 = (q_h^T H2 q_h + q_v^T V2 q_v) / 2,   s3 = (q_h^T H3 q_h + q_v^T V3 q_v) / 2,
        H2[j, k] = int y2_j' y2_k' dx2,  V2[j, k] = int w2_j' w2_k' dx2  (and H3, V3 on link 3),

    and the tip moves by ``-s2 e2 - s3 e3``.

    Parameters
    ----------
    horizontal : modal.modes.FieldSet
    vertical : modal.vertical.VerticalFieldSet

    Returns
    -------
    H2, H3 : numpy.ndarray, shape (n_h, n_h)
    V2, V3 : numpy.ndarray, shape (n_v, n_v)

    Examples
    --------
    >>> from modal import ArmParameters, Clamped, solve_modes, solve_vertical_modes
    >>> p = ArmParameters.preset()
    >>> h = solve_modes(p, theta2=math.pi / 2, theta3=0.0, joint=Clamped(), n_modes=2)
    >>> v = solve_vertical_modes(p, theta3=0.0, shoulder=Clamped(), elbow=Clamped(), n_modes=2)
    >>> H2, H3, V2, V3 = foreshortening_matrices(h, v)
    >>> bool(np.allclose(V2, H2, rtol=1e-6, atol=1e-12) and np.all(np.linalg.eigvalsh(V3) >= 0))   # same bending at theta3 = 0
    True
    """
    p = horizontal.params
    x2, x3, wq, _, _ = _pair_quadrature(horizontal, vertical, None)

    def gram(a, L):
        return (0.5 * L) * (a * wq) @ a.T

    return (gram(horizontal.phi(x2, derivative=1), p.L2), gram(horizontal.psi(x3, derivative=1), p.L3),
            gram(vertical.w2(x2, derivative=1), p.L2), gram(vertical.w3(x3, derivative=1), p.L3))
