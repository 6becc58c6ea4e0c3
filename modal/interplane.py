"""The coupling of the horizontal and vertical subsystems while joint 1 turns: the inter-plane Coriolis terms.

The two subsystems are independent linear systems (docs/model.md, sections 1 and 10) until joint 1
turns. In the frame turning with joint 1 at rate ``omega1`` (acceleration ``alpha1``) a point of
the arm at horizontal distance X from the axis, deflected by y out of the plane, has the kinetic
energy ``1/2 m [(X' - omega1 y)^2 + (y' + omega1 X)^2 + Z'^2]``. Its terms linear in the product of
``omega1`` and the deflections are ``m omega1 (X y' - X' y)``. With X = X_rigid + X_e, X_e the
horizontal (outward) part of the in-plane elastic displacement, Lagrange's equations give

- on the horizontal deflection y: ``-m (alpha1 X_e + 2 omega1 X_e')`` (beside the rigid parts
  ``-m (alpha1 X_rigid + 2 omega1 X_rigid')``, the alpha1 and Coriolis loads of ``modal.loads``);
- on the in-plane displacement, along the outward horizontal r: ``+m (alpha1 y + 2 omega1 y')``.

In modal coordinates (horizontal q_h, vertical q_v) with the coupling matrix

    Gamma[j, k] = int rho2 y2_j (v2_k . r) dx2 + int rho3 y3_j (v3_k . r) dx3
                  + Mc y2_j(L2) (U_c,k . r) + Mtip y3_j(L3) (r_tip,k . r)

(:func:`interplane_coupling`; v_i = u_i e_i + w_i n_i the in-plane displacement of link i, r the
outward horizontal in the arm's plane) the forces are

    Q_h = -Gamma (alpha1 q_v + 2 omega1 q_v'),        Q_v = Gamma^T (alpha1 q_h + 2 omega1 q_h')

a gyroscopic (skew) pair: it does no work at constant omega1. Neglected, as in the horizontal model
(docs/model.md 9.5): the centrifugal softening ``m omega1^2 y`` and ``m omega1^2 X_e``, the
centrifugal tension, and the gyroscopic couples of the bodies' rotary inertias between the planes.

:class:`CoupledModalModel` is the exact reference of both subsystems of one configuration with
this coupling: a zero-order-hold step of the joint state space, exact for inputs, omega1 and alpha1
held over each step (a matrix exponential per step; the FMU's engine steps it differently and is
held to this).
"""

from __future__ import annotations

import math

import numpy as np

from ._validation import check_finite, check_in_range
from .modes import FieldSet, gauss_legendre
from .vertical import VerticalFieldSet

__all__ = ["outward_components", "interplane_coupling", "interplane_frame_coupling", "inplane_gyroscopic",
           "centrifugal_stiffness", "CoupledModalModel"]


def outward_components(theta2: float, theta3: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """The outward horizontal r of the arm's plane in each link's axes: ``((r.e2, r.n2), (r.e3, r.n3))``.

    With theta2 from the upward vertical to link 2 and link 3 at theta2 - theta3 from it, a link at
    angle beta from the vertical has ``r.e = sin(beta)`` and ``r.n = -cos(beta)`` (n = e_z x e, the
    normal towards the upward side of a horizontal link).

    Examples
    --------
    >>> [tuple(round(v, 12) + 0.0 for v in c) for c in outward_components(math.pi / 2, 0.0)]
    [(1.0, 0.0), (1.0, 0.0)]
    """
    b3 = theta2 - theta3
    return (math.sin(theta2), -math.cos(theta2)), (math.sin(b3), -math.cos(b3))


def _pair_quadrature(horizontal, vertical, theta2) -> tuple:
    """Both subsystems' fields sampled at one Gauss-Legendre order: ``(x2, x3, wq, h, v)`` (nodes [m], weights on
    [-1, 1], the two sets' ``_samples``), after checking that they belong to one arm at one theta3."""
    if not isinstance(horizontal, FieldSet):
        raise TypeError(f"horizontal must be a modal FieldSet, got {type(horizontal).__name__}")
    if not isinstance(vertical, VerticalFieldSet):
        raise TypeError(f"vertical must be a VerticalFieldSet, got {type(vertical).__name__}")
    if theta2 is not None:
        check_finite("theta2", theta2)
    if vertical.params != horizontal.params:
        raise ValueError("horizontal and vertical belong to different arms (their ArmParameters differ)")
    if vertical.theta3 != horizontal.theta3:
        raise ValueError(f"vertical.theta3 = {vertical.theta3!r} rad differs from horizontal.theta3 = "
                         f"{horizontal.theta3!r} rad: the coupling needs both subsystems at one configuration")
    p = horizontal.params
    nq = max(horizontal._n_quad(), vertical._n_quad())
    t, wq = gauss_legendre(nq)
    u = 0.5 * (t + 1.0)
    return u * p.L2, u * p.L3, wq, horizontal._samples(nq), vertical._samples(nq)


def interplane_coupling(horizontal: FieldSet, vertical: VerticalFieldSet, *, theta2: float) -> np.ndarray:
    """The coupling matrix Gamma of the inter-plane Coriolis terms (module docstring), shape (n_h, n_v).

    Parameters
    ----------
    horizontal : modal.modes.FieldSet
        Horizontal fields (modes) of the configuration (theta2, theta3).
    vertical : modal.vertical.VerticalFieldSet
        In-plane fields (modes) of the same arm at the same theta3.
    theta2 : float
        Shoulder angle from the upward vertical [rad] (sets the outward horizontal in the plane).

    Returns
    -------
    numpy.ndarray, shape (len(horizontal), len(vertical))
        ``Gamma[j, k] = int m y_j (v_k . r)`` over the links and the elbow and tip masses [kg] per
        unit modal coordinates.

    Raises
    ------
    ValueError
        If the two sets belong to different arms or elbow angles, or theta2 is not finite.

    Examples
    --------
    >>> from modal import ArmParameters, Clamped, solve_modes, solve_vertical_modes
    >>> p = ArmParameters.preset()
    >>> h = solve_modes(p, theta2=math.pi / 2, theta3=0.0, joint=Clamped(), n_modes=3)
    >>> v = solve_vertical_modes(p, theta3=0.0, shoulder=Clamped(), elbow=Clamped(), n_modes=3)
    >>> G = interplane_coupling(h, v, theta2=math.pi / 2)
    >>> G.shape, bool(np.abs(G[:, :2]).max() < 1e-12)   # straight horizontal arm: bending w is vertical
    ((3, 3), True)
    """
    _, _, wq, h, v = _pair_quadrature(horizontal, vertical, theta2)
    p = horizontal.params
    (r2e, r2n), (r3e, r3n) = outward_components(float(theta2), horizontal.theta3)
    out2 = r2e * v["u2"] + r2n * v["w2"]  # (n_v, nq): v2 . r at the nodes
    out3 = r3e * v["u3"] + r3n * v["w3"]
    G = (0.5 * p.L2 * p.rho2) * (h["y2"] * wq) @ out2.T + (0.5 * p.L3 * p.rho3) * (h["y3"] * wq) @ out3.T
    hp, vp = h["points"], v["points"]  # horizontal: y2(L2) row 0, y3(L3) row 2; vertical: w3, u3, w2, u2 at the ends
    G += p.Mc * np.outer(hp[0], r2e * vp[3] + r2n * vp[2])
    G += p.Mtip * np.outer(hp[2], r3e * vp[1] + r3n * vp[0])
    return G


def interplane_frame_coupling(horizontal: FieldSet, vertical: VerticalFieldSet, *,
                              theta2: float) -> tuple[np.ndarray, np.ndarray]:
    """The inter-plane Coriolis term of the link frames' in-plane rotation: ``(Gamma2', Gamma3')``, each (n_h, n_v).

    The in-plane fields are measured in link frames that turn in the plane (link 2 and the elbow at the
    joint-2 rate w2, link 3 and the tip at w2 + w3, counter-clockwise about e_z), so the outward
    velocity in :func:`interplane_coupling`'s Coriolis force ``-2 m omega1 X_e'`` has, beside the
    fields' own rate, the part ``w r . (e_z x v)`` of the frame's turn. On the horizontal modes that is

        Q_h = -2 omega1 (w2 Gamma2' + (w2 + w3) Gamma3') q_v,
        Gamma_i'[j, k] = int rho_i y_j (u_k (r.n_i) - w_k (r.e_i)) dx_i  (+ Mc at the elbow for link 2, Mtip for link 3),

    (``e_z x (u e + w n) = u n - w e``). Lagrange's equations give no counterpart on the vertical modes
    (the frame's turn cancels between the two terms of ``m omega1 (X y' - X' y)``). It is as large as
    the Coriolis term itself when the elbow turns about as fast as the in-plane vibration's amplitude
    times its frequency (joint 1 at 1 rad/s with theta3 moving 60 deg in 1 s).

    Parameters
    ----------
    horizontal : modal.modes.FieldSet
    vertical : modal.vertical.VerticalFieldSet
        At the same theta3.
    theta2 : float
        Shoulder angle from the upward vertical [rad].

    Returns
    -------
    Gamma2, Gamma3 : numpy.ndarray, shape (n_h, n_v)

    Examples
    --------
    >>> from modal import ArmParameters, Clamped, solve_modes, solve_vertical_modes
    >>> p = ArmParameters.preset()
    >>> h = solve_modes(p, theta2=math.pi / 2, theta3=0.0, joint=Clamped(), n_modes=2)
    >>> v = solve_vertical_modes(p, theta3=0.0, shoulder=Clamped(), elbow=Clamped(), n_modes=2)
    >>> g2, g3 = interplane_frame_coupling(h, v, theta2=math.pi / 2)
    >>> bool(np.abs(g2).max() > 1e-3)   # a horizontal link: the turning frame moves its bending w outwards
    True
    """
    _, _, wq, h, v = _pair_quadrature(horizontal, vertical, theta2)
    p = horizontal.params
    (r2e, r2n), (r3e, r3n) = outward_components(float(theta2), horizontal.theta3)
    t2 = r2n * v["u2"] - r2e * v["w2"]  # r . (e_z x v2)
    t3 = r3n * v["u3"] - r3e * v["w3"]
    hp, vp = h["points"], v["points"]
    G2 = (0.5 * p.L2 * p.rho2) * (h["y2"] * wq) @ t2.T + p.Mc * np.outer(hp[0], r2n * vp[3] - r2e * vp[2])
    G3 = (0.5 * p.L3 * p.rho3) * (h["y3"] * wq) @ t3.T + p.Mtip * np.outer(hp[2], r3n * vp[1] - r3e * vp[0])
    return G2, G3


def inplane_gyroscopic(vertical: VerticalFieldSet) -> tuple[np.ndarray, np.ndarray]:
    """The in-plane Coriolis matrices of the vertical subsystem while joints 2 and 3 turn: ``(G2, G3)``, each (n_v, n_v).

    The in-plane fields are carried by link frames that turn in the plane: link 2 and the elbow body
    at the joint-2 rate w2, link 3 and the tip at w2 + w3 (counter-clockwise about e_z, the vertical
    subsystem's sense). In a frame turning at ``w e_z`` the relative motion feels the Coriolis force
    ``-2 m w e_z x v`` and the Euler force ``-m w' e_z x r``; with ``e_z x (u e + w n) = u n - w e``
    their modal forces are ``-2 (w2 G2 + (w2 + w3) G3) q' - (a2 G2 + (a2 + a3) G3) q`` with the skew

        G2[j, k] = int rho2 (w2_j u2_k - u2_j w2_k) dx2 + Mc (w2_j u2_k - u2_j w2_k)(L2)
        G3[j, k] = int rho3 (w3_j u3_k - u3_j w3_k) dx3 + Mtip (w3_j u3_k - u3_j w3_k)(L3)

    (the bodies' rotations are about e_z itself: no gyroscopic couple). They are of order
    ``2 w / w_n`` of the response of a slewing arm (e.g. 4 % for a 0.05 rad joint-2 slew in 0.4 s),
    the in-plane counterpart of the inter-plane coupling; out of the plane the horizontal deflection
    lies along the joints' axis, so joints 2 and 3 have no such term there.

    Parameters
    ----------
    vertical : modal.vertical.VerticalFieldSet

    Returns
    -------
    G2, G3 : numpy.ndarray, shape (n_v, n_v)

    Examples
    --------
    >>> from modal import ArmParameters, Clamped, solve_vertical_modes
    >>> v = solve_vertical_modes(ArmParameters.preset(), theta3=0.7, shoulder=Clamped(), elbow=Clamped(), n_modes=4)
    >>> G2, G3 = inplane_gyroscopic(v)
    >>> bool(np.abs(G2 + G2.T).max() < 1e-15 and np.abs(G3).max() > 1e-3)   # skew; link 3's share couples the bending modes
    True
    """
    if not isinstance(vertical, VerticalFieldSet):
        raise TypeError(f"vertical must be a VerticalFieldSet, got {type(vertical).__name__}")
    p = vertical.params
    nq = vertical._n_quad()
    wq = gauss_legendre(nq)[1]
    v = vertical._samples(nq)
    pts = v["points"]  # w3(L3), u3(L3), w2(L2), u2(L2), ...
    A2 = (0.5 * p.L2 * p.rho2) * (v["w2"] * wq) @ v["u2"].T + p.Mc * np.outer(pts[2], pts[3])
    A3 = (0.5 * p.L3 * p.rho3) * (v["w3"] * wq) @ v["u3"].T + p.Mtip * np.outer(pts[0], pts[1])
    return A2 - A2.T, A3 - A3.T


def centrifugal_stiffness(horizontal: FieldSet, vertical: VerticalFieldSet, *, theta2: float) -> tuple[np.ndarray, np.ndarray]:
    """The centrifugal softening and tension of joint 1's rotation on both subsystems, per unit omega1^2: ``(C_h, C_v)``.

    Turning at omega1 about the vertical through the shoulder, every deflected point feels the
    centrifugal force ``m omega1^2 d_perp`` of its displacement's horizontal part (softening), and
    the links carry the tension of the rigid arm's centrifugal forces, ``N_i(x) omega1^2`` with
    ``N2(x) = sin(theta2) S2(x)``, ``N3(x) = sin(beta3) S3(x)`` (S the first moment about the axis of
    the masses outboard of x, beta3 = theta2 - theta3), which stiffens bending (geometric stiffness
    ``int N w_j' w_k'``). In modal coordinates the force is ``+omega1^2 C q`` with

        C_h = int m y_j y_k (+ Mc, Mtip at the ends) - int N (y_j' y_k'),
        C_v = int m (v_j . r)(v_k . r) (+ Mc, Mtip) - int N (w_j' w_k'),

    r the outward horizontal. Both are of relative size ``omega1^2 / w_n^2`` (about 1 % of the
    first modes at 1 rad/s on the default arm) and shift frequencies, which over a few periods shifts
    the phase of a vibration that a turning joint 1 sets off. Left out: the bodies' rotary
    inertias' centrifugal couples and the in-plane moment of the centrifugal loads acting on the
    out-of-plane bending and torsion.

    Parameters
    ----------
    horizontal : modal.modes.FieldSet
    vertical : modal.vertical.VerticalFieldSet
        At the same theta3 as ``horizontal``.
    theta2 : float
        Shoulder angle from the upward vertical [rad].

    Returns
    -------
    C_h : numpy.ndarray, shape (n_h, n_h)
    C_v : numpy.ndarray, shape (n_v, n_v)
        Symmetric [kg per unit modal coordinate squared].

    Examples
    --------
    >>> from modal import ArmParameters, Clamped, solve_modes, solve_vertical_modes
    >>> p = ArmParameters.preset()
    >>> h = solve_modes(p, theta2=math.pi / 2, theta3=0.0, joint=Clamped(), n_modes=2)
    >>> v = solve_vertical_modes(p, theta3=0.0, shoulder=Clamped(), elbow=Clamped(), n_modes=2)
    >>> Ch, Cv = centrifugal_stiffness(h, v, theta2=math.pi / 2)
    >>> bool(Cv[0, 0] < Ch[0, 0] < 0.0)   # horizontal arm: tension stiffens both; the sideways bending also softens
    True
    """
    x2, x3, wq, h, v = _pair_quadrature(horizontal, vertical, theta2)
    p = horizontal.params
    th2, b3 = float(theta2), float(theta2) - horizontal.theta3
    s2, sb = math.sin(th2), math.sin(b3)
    (r2e, r2n), (r3e, r3n) = outward_components(th2, horizontal.theta3)
    X_tip = p.L2 * s2 + p.L3 * sb
    S3 = p.rho3 * (p.L2 * s2 * (p.L3 - x3) + sb * (p.L3**2 - x3**2) / 2) + p.Mtip * X_tip
    S3_root = p.rho3 * (p.L2 * s2 * p.L3 + sb * p.L3**2 / 2) + p.Mtip * X_tip
    S2 = p.rho2 * s2 * (p.L2**2 - x2**2) / 2 + p.Mc * p.L2 * s2 + S3_root
    N2, N3 = s2 * S2, sb * S3
    w2 = 0.5 * p.L2 * wq
    w3 = 0.5 * p.L3 * wq

    def form(a, b, weight):
        return (a * weight) @ b.T

    y2d, y3d = horizontal.phi(x2, derivative=1), horizontal.psi(x3, derivative=1)
    hp = h["points"]
    Ch = p.rho2 * form(h["y2"], h["y2"], w2) + p.rho3 * form(h["y3"], h["y3"], w3)
    Ch += p.Mc * np.outer(hp[0], hp[0]) + p.Mtip * np.outer(hp[2], hp[2])
    Ch -= form(y2d, y2d, w2 * N2) + form(y3d, y3d, w3 * N3)
    o2 = r2e * v["u2"] + r2n * v["w2"]
    o3 = r3e * v["u3"] + r3n * v["w3"]
    vp = v["points"]
    oc = r2e * vp[3] + r2n * vp[2]
    ot = r3e * vp[1] + r3n * vp[0]
    w2d, w3d = vertical.w2(x2, derivative=1), vertical.w3(x3, derivative=1)
    Cv = p.rho2 * form(o2, o2, w2) + p.rho3 * form(o3, o3, w3) + p.Mc * np.outer(oc, oc) + p.Mtip * np.outer(ot, ot)
    Cv -= form(w2d, w2d, w2 * N2) + form(w3d, w3d, w3 * N3)
    return 0.5 * (Ch + Ch.T), 0.5 * (Cv + Cv.T)


class CoupledModalModel:
    """Both subsystems of one configuration, coupled by joint 1's rate: the exact reference.

    State ``x = [q_h, q_v, q_h', q_v']``; per mode ``q'' + 2 zeta w q' + w^2 q = B u + Q_c`` with
    ``Q_c`` the inter-plane forces of the module docstring, outputs ``y = C q + D u`` (both
    subsystems' rows stacked, inputs stacked likewise).

    Parameters
    ----------
    horizontal, vertical : object
        Modal models with ``omega`` (n,), ``B`` (n, m), ``C`` (p, n) and ``D`` (p, m):
        ``modal.response.ModalModel`` and ``modal.vertical.VerticalModalModel`` (or any pair).
    coupling : array_like, shape (n_h, n_v)
        Gamma (:func:`interplane_coupling`), in the same modes.
    inplane : tuple of array_like, optional
        ``(G2, G3)`` of :func:`inplane_gyroscopic` in the vertical modes, for joints 2 and 3 turning
        (default: none).
    centrifugal : tuple of array_like, optional
        ``(C_h, C_v)`` of :func:`centrifugal_stiffness` (default: none).
    frame : tuple of array_like, optional
        ``(Gamma2', Gamma3')`` of :func:`interplane_frame_coupling` (default: none).
    damping_ratio : float, optional
        Modal damping ratio of every mode, 0..10.

    Examples
    --------
    >>> from modal import ArmParameters, Clamped, solve_modes, solve_vertical_modes
    >>> from modal.response import ModalModel
    >>> from modal.vertical import VerticalModalModel
    >>> p = ArmParameters.preset()
    >>> h = solve_modes(p, theta2=1.2, theta3=0.5, joint=Clamped(), n_modes=3)
    >>> v = solve_vertical_modes(p, theta3=0.5, shoulder=Clamped(), elbow=Clamped(), n_modes=3)
    >>> m = CoupledModalModel(ModalModel(h), VerticalModalModel(v), interplane_coupling(h, v, theta2=1.2))
    >>> t = np.linspace(0.0, 0.5, 51)
    >>> y, x = m.simulate(t, np.zeros((51, m.n_inputs)), omega1=np.ones(51), q0=np.r_[1e-3, 0, 0, 0, 0, 0])
    >>> e = [m.energy(xk) for xk in x]
    >>> bool(abs(e[-1] - e[0]) < 1e-12 * e[0])   # gyroscopic: no work at constant omega1
    True
    """

    def __init__(self, horizontal, vertical, coupling, *, inplane=None, centrifugal=None, frame=None,
                 damping_ratio: float = 0.0):
        check_in_range("damping_ratio", damping_ratio, 0.0, 10.0)
        self.horizontal, self.vertical = horizontal, vertical
        self.n_h, self.n_v = len(horizontal.omega), len(vertical.omega)
        G = np.asarray(coupling, dtype=float)
        if G.shape != (self.n_h, self.n_v):
            raise ValueError(f"coupling has shape {G.shape}: it must be ({self.n_h}, {self.n_v})")
        self.coupling = G
        self.damping_ratio = float(damping_ratio)
        self.omega = np.concatenate([horizontal.omega, vertical.omega])
        n = self.n = self.n_h + self.n_v
        mh, mv = horizontal.B.shape[1], vertical.B.shape[1]
        self.B = np.zeros((n, mh + mv))
        self.B[:self.n_h, :mh] = horizontal.B
        self.B[self.n_h:, mh:] = vertical.B
        ph, pv = horizontal.C.shape[0], vertical.C.shape[0]
        self.C = np.zeros((ph + pv, n))
        self.C[:ph, :self.n_h] = horizontal.C
        self.C[ph:, self.n_h:] = vertical.C
        self.D = np.zeros((ph + pv, mh + mv))
        self.D[:ph, :mh] = horizontal.D
        self.D[ph:, mh:] = vertical.D
        # the skew map of the coupling forces: Q_c = S (alpha1 q + 2 omega1 q')
        S = np.zeros((n, n))
        S[:self.n_h, self.n_h:] = -G
        S[self.n_h:, :self.n_h] = G.T
        self.skew = S
        nv = self.n_v
        if inplane is None:
            self.G2 = self.G3 = np.zeros((nv, nv))
        else:
            self.G2, self.G3 = (np.asarray(g, dtype=float) for g in inplane)
            if self.G2.shape != (nv, nv) or self.G3.shape != (nv, nv):
                raise ValueError(f"inplane matrices must have shape ({nv}, {nv})")
        if frame is None:
            self.frame2 = self.frame3 = np.zeros((self.n_h, nv))
        else:
            self.frame2, self.frame3 = (np.asarray(g, dtype=float) for g in frame)
        self.centrifugal = np.zeros((n, n))
        if centrifugal is not None:
            Ch, Cv = (np.asarray(c, dtype=float) for c in centrifugal)
            if Ch.shape != (self.n_h, self.n_h) or Cv.shape != (nv, nv):
                raise ValueError(f"centrifugal matrices must have shapes ({self.n_h}, {self.n_h}) and ({nv}, {nv})")
            self.centrifugal[:self.n_h, :self.n_h] = Ch
            self.centrifugal[self.n_h:, self.n_h:] = Cv

    @property
    def n_inputs(self) -> int:
        """Number of stacked inputs (horizontal, then vertical)."""
        return self.B.shape[1]

    def state_matrix(self, omega1: float, alpha1: float, w2: float = 0.0, w3: float = 0.0, a2: float = 0.0,
                     a3: float = 0.0) -> np.ndarray:
        """``A`` of ``x' = A x + B_x u``, shape (2n, 2n), at joint-1 rate and acceleration (omega1, alpha1) and
        in-plane joint rates and accelerations (w2, w3, a2, a3; the vertical subsystem's counter-clockwise sense)."""
        n, w, nh = self.n, self.omega, self.n_h
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = -np.diag(w * w) + alpha1 * self.skew + (omega1 * omega1) * self.centrifugal
        A[n:, n:] = -np.diag(2.0 * self.damping_ratio * w) + 2.0 * omega1 * self.skew
        A[n + nh:, nh:n] -= a2 * self.G2 + (a2 + a3) * self.G3
        A[n:n + nh, nh:n] -= 2.0 * omega1 * (w2 * self.frame2 + (w2 + w3) * self.frame3)
        A[n + nh:, n + nh:] -= 2.0 * (w2 * self.G2 + (w2 + w3) * self.G3)
        return A

    def energy(self, x: np.ndarray) -> float:
        """Mechanical energy ``sum(q'^2 + w^2 q^2)/2`` of the state ``x = [q, q']`` [J]."""
        x = np.asarray(x, dtype=float)
        q, v = x[:self.n], x[self.n:]
        return 0.5 * float(v @ v + (self.omega**2 * q) @ q)

    def simulate(self, t, u, *, omega1=None, alpha1=None, w2=None, w3=None, a2=None, a3=None, q0=None,
                 qdot0=None) -> tuple[np.ndarray, np.ndarray]:
        """Exact response to inputs, omega1 and alpha1 held constant over each interval of a time grid.

        Parameters
        ----------
        t : array_like, shape (N,)
            Increasing times [s].
        u : array_like, shape (N, n_inputs)
            Stacked inputs; ``u[k]`` acts over ``[t[k], t[k+1]]``.
        omega1, alpha1 : array_like, shape (N,), optional
            Joint-1 rate [rad/s] and acceleration [rad/s^2] over each interval (default 0).
        w2, w3, a2, a3 : array_like, shape (N,), optional
            In-plane joint rates and accelerations over each interval, counter-clockwise about e_z
            (``w2 = -theta2'``, ``w3 = theta3'``; default 0).
        q0, qdot0 : array_like, shape (n,), optional
            Initial modal state.

        Returns
        -------
        y : numpy.ndarray, shape (N, n_outputs)
        x : numpy.ndarray, shape (N, 2 n)
            The state ``[q, q']`` at each time.
        """
        from scipy.linalg import expm

        t = np.asarray(t, dtype=float)
        N = t.shape[0]
        u = np.asarray(u, dtype=float)
        if t.ndim != 1 or N < 2 or np.any(np.diff(t) <= 0.0):
            raise ValueError("t must be an increasing 1-D array of at least 2 times")
        if u.shape != (N, self.n_inputs):
            raise ValueError(f"u has shape {u.shape}: it must have shape {(N, self.n_inputs)}")
        def series(a):
            return np.zeros(N) if a is None else np.broadcast_to(np.asarray(a, dtype=float), (N,))

        w1, a1, r2, r3, b2, b3 = (series(a) for a in (omega1, alpha1, w2, w3, a2, a3))
        for name, a in (("u", u), ("omega1", w1), ("alpha1", a1), ("w2", r2), ("w3", r3), ("a2", b2), ("a3", b3)):
            if not np.all(np.isfinite(a)):
                raise ValueError(f"{name} contains NaN or inf: every value must be finite")
        n, m = self.n, self.n_inputs
        x = np.zeros((N, 2 * n))
        if q0 is not None:
            x[0, :n] = q0
        if qdot0 is not None:
            x[0, n:] = qdot0
        Bx = np.zeros((2 * n, m))
        Bx[n:] = self.B
        aug = np.zeros((2 * n + m, 2 * n + m))
        for k in range(N - 1):
            aug[:2 * n, :2 * n] = self.state_matrix(w1[k], a1[k], r2[k], r3[k], b2[k], b3[k])
            aug[:2 * n, 2 * n:] = Bx
            E = expm(aug * (t[k + 1] - t[k]))
            x[k + 1] = E[:2 * n, :2 * n] @ x[k] + E[:2 * n, 2 * n:] @ u[k]
        y = x[:, :n] @ self.C.T + u @ self.D.T
        return y, x
