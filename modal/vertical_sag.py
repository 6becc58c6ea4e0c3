"""The vertical (in-plane) system modes about the arm's exact static sag: curved, prestressed links, exact.

:func:`solve_vertical_sag_modes` (reached as ``modal.solve_vertical_modes(..., gravity=g, theta2=, sag=True)``)
linearizes the in-plane subsystem (docs/model.md section 10) about the static equilibrium under the
weights that :class:`modal.gravity.SaggedState` solves (the elastica, with the servo joints' static
turns), docs/model.md 12.6. On each sagged link (arc length x, tangent t0, in-plane normal n0,
curvature k0 = M/EIv, axial force N on the sagged geometry) the displacement is ``u t0 + w n0`` and
the second-order energy and the kinetic energy are

    U = 1/2 int [EA eps^2 + EIv psi'^2 + N psi^2],   T = 1/2 int rho (u_t^2 + w_t^2),
    eps = u' - k0 w (stretch),   psi = w' + k0 u (rotation),

(terms of order N/EA, about 1e-6 here, left out). Its harmonic state-space form, state
``s = (u, w, psi, F_t, Q, M_b)``::

    u' = F_t/EA + k0 w,  w' = psi - k0 u,  psi' = M_b/EIv,
    F_t' = k0 Q - rho w^2 u,  Q' = -k0 F_t - rho w^2 w,  M_b' = N psi - Q,

has polynomial coefficients, so each short segment's transfer matrix is an entire power series summed
to round-off. The segments' exact dynamic stiffnesses (on (u, w, psi) at their ends) are assembled
with the joints (springs K2, K3 and hub inertias J2, J3), the elbow's and tip's bodies (Mc, Icv,
Mtip, Itipv) into the frame's exact dynamic stiffness K(omega). The segments are short enough
(``lambda h <= 1``, the rod's ``kappa h <= 1``) to have no clamped-clamped frequency below omega, so
the Wittrick-Williams count is the number of negative eigenvalues of K(omega) (J0 = 0) and no root
can be missed; each root is bracketed by the count and polished on the eigenvalue of K that
crosses zero there.
"""

from __future__ import annotations

import math

import numpy as np

from ._validation import check_in_range, check_int_in_range
from .gravity import SaggedState
from .frequency import chandrupatla
from .joints import Clamped, SpringHinge
from .modes import MAX_MODES, gauss_legendre, lowest_roots
from .parameters import ArmParameters
from .preloaded import poly_shift

__all__ = ["SaggedVerticalEquation", "SaggedVerticalModeSet", "solve_vertical_sag_modes"]

_N_TERMS = 32          # terms of a segment's series (entries of h A below ~1.3: last term < 1e-30)
_MIN_SEGMENTS = 4      # per link, whatever omega (the coefficients' variation)


class SaggedVerticalEquation:
    """The exact dynamic stiffness of the in-plane frame about the sag, its count and roots (module docstring).

    Parameters
    ----------
    params : ArmParameters
    theta2, theta3 : float
        Commanded angles [rad] (theta2 from the upward vertical, theta3 the elbow's).
    shoulder, elbow : Clamped or SpringHinge
        Joints 2 and 3 (a spring turns statically by the weights' moment over K: K > 0).
    gravity : float
        [m/s^2], > 0.

    Raises
    ------
    ValueError, TypeError
        For a bad argument, a free hinge, or a sag the static solution cannot reach.

    Examples
    --------
    >>> import math
    >>> from modal import ArmParameters, Clamped
    >>> eq = SaggedVerticalEquation(ArmParameters.preset(), math.pi / 2, 0.0, Clamped(), Clamped(), gravity=9.81)
    >>> eq.count(np.array([2 * np.pi * 1.0, 2 * np.pi * 2.0])).tolist()
    [0, 1]
    """

    def __init__(self, params: ArmParameters, theta2: float, theta3: float, shoulder, elbow, *, gravity: float):
        if not isinstance(params, ArmParameters):
            raise TypeError(f"params must be an ArmParameters, got {type(params).__name__}")
        for name, j in (("shoulder", shoulder), ("elbow", elbow)):
            if not isinstance(j, (Clamped, SpringHinge)):
                raise TypeError(f"{name} must be Clamped() or SpringHinge(K), got {j!r}")
        check_in_range("gravity", gravity, 0.0, 100.0, unit="m/s^2")
        if not gravity > 0.0:
            raise ValueError(f"gravity = {gravity!r} m/s^2 must be > 0 here (without gravity use solve_vertical_modes)")
        p = params
        self.params, self.shoulder, self.elbow, self.gravity = p, shoulder, elbow, float(gravity)
        st = self.sagged = SaggedState(p, theta2, theta3, gravity, shoulder=shoulder, elbow=elbow)
        self.theta2, self.theta3 = float(theta2), float(theta3)
        EI2v, EI3v = p.in_plane_rigidities()
        g = self.gravity
        W = g * (p.rho2 * p.L2 + p.Mc + p.rho3 * p.L3 + p.Mtip)
        self.links = []
        for link, L, rho, EI, EA in ((2, p.L2, p.rho2, EI2v, p.EA2), (3, p.L3, p.rho3, EI3v, p.EA3)):
            k0 = st.polynomial(link, lambda x, th, M, EI=EI: M / EI, scale=W * (p.L2 + p.L3) / EI)
            N = st.polynomial(link, lambda x, th, M, lk=link: -g * st.mass_beyond(lk, x) * np.cos(th), scale=W)
            self.links.append(dict(L=L, rho=rho, EI=EI, EA=EA, k0=k0, N=N))
        # the frames at the elbow: link 2's end and link 3's start tangent angles (from the upward vertical)
        a2 = float(st.state(2, [p.L2])[0][0])
        a3 = float(st.state(3, [0.0])[0][0])
        t2, n2 = np.array([math.sin(a2), math.cos(a2)]), np.array([math.cos(a2), -math.sin(a2)])
        t3, n3 = np.array([math.sin(a3), math.cos(a3)]), np.array([math.cos(a3), -math.sin(a3)])
        #: (u3, w3) at link 3's start = elbow_map @ (u2, w2) at link 2's end
        self.elbow_map = np.array([[t2 @ t3, n2 @ t3], [t2 @ n3, n2 @ n3]])
        self._k2 = None if isinstance(shoulder, Clamped) else float(shoulder.K)
        self._k3 = None if isinstance(elbow, Clamped) else float(elbow.K)
        if (self._k2 is not None and self._k2 == 0.0) or (self._k3 is not None and self._k3 == 0.0):
            raise ValueError("a free hinge (K = 0) has no static equilibrium under the weights")

    # ------------------------------------------------------------------ segments
    def _n_segments(self, omega: float, lk: dict) -> int:
        lam = (lk["rho"] * omega**2 / lk["EI"]) ** 0.25
        kap = omega * math.sqrt(lk["rho"] / lk["EA"])
        r = max(lam * lk["L"], kap * lk["L"], 1.0)
        return max(_MIN_SEGMENTS, int(2 ** math.ceil(math.log2(r) - 1e-12)))

    def _segment_series(self, omega: float, lk: dict, x0: np.ndarray, h: float) -> np.ndarray:
        """Series coefficients S_k (nseg, K, 6, 6) of each segment's scaled transfer matrix in z in [0, 1]."""
        EI, EA, rho = lk["EI"], lk["EA"], lk["rho"]
        nseg = x0.size
        c = poly_shift(lk["k0"], x0, h) * h                      # k0 h, in z, per segment
        n = poly_shift(lk["N"], x0, h) * (h * h / EI)            # N h^2 / EI
        q = rho * omega**2 * h**4 / EI
        a = EI / (EA * h * h)
        J = max(c.shape[1], n.shape[1])
        A = np.zeros((nseg, J, 6, 6))
        A[:, : c.shape[1], 0, 1] = c; A[:, : c.shape[1], 1, 0] = -c
        A[:, : c.shape[1], 3, 4] = c; A[:, : c.shape[1], 4, 3] = -c
        A[:, : n.shape[1], 5, 2] = n
        A[:, 0, 0, 3] = a; A[:, 0, 1, 2] = 1.0; A[:, 0, 2, 5] = 1.0
        A[:, 0, 3, 0] = -q; A[:, 0, 4, 1] = -q; A[:, 0, 5, 4] = -1.0
        S = np.zeros((nseg, _N_TERMS, 6, 6))
        S[:, 0] = np.eye(6)
        for k in range(_N_TERMS - 1):   # (k+1) S_(k+1) = sum_j A_j S_(k-j), one contraction over j
            m = min(J, k + 1)
            S[:, k + 1] = np.einsum("sjab,sjbc->sac", A[:, :m], S[:, k::-1][:, :m]) / (k + 1)
        return S

    def _segments(self, omega: float, lk: dict, M: int | None = None):
        M = self._n_segments(omega, lk) if M is None else M
        h = lk["L"] / M
        x0 = h * np.arange(M)
        S = self._segment_series(omega, lk, x0, h)
        Phi = S.sum(axis=1)                                        # z = 1
        P, Qm, R, Sm = Phi[:, :3, :3], Phi[:, :3, 3:], Phi[:, 3:, :3], Phi[:, 3:, 3:]
        Qi = np.linalg.inv(Qm)
        Kt = np.empty((M, 6, 6))
        Kt[:, :3, :3] = Qi @ P
        Kt[:, :3, 3:] = -Qi
        Kt[:, 3:, :3] = R - Sm @ Qi @ P
        Kt[:, 3:, 3:] = Sm @ Qi
        Dd = np.array([h, h, 1.0])
        Df = lk["EI"] * np.array([1.0 / h**2, 1.0 / h**2, 1.0 / h])
        Dd6, Df6 = np.r_[Dd, Dd], np.r_[Df, Df]
        K = Df6[None, :, None] * Kt / Dd6[None, None, :]
        return dict(M=M, h=h, x0=x0, S=S, K=0.5 * (K + K.transpose(0, 2, 1)), Kraw=K, Dd=Dd, Df=Df)

    # ------------------------------------------------------------------ assembly
    def _layout(self, M2: int, M3: int):
        """Global dofs and each link node's map (3, ndof) to them."""
        idx = 0
        names = []
        if self._k2 is not None:
            names.append("gamma2")
        # link 2 nodes 1..M2: u, w, psi
        names += [f"l2n{k}{c}" for k in range(1, M2 + 1) for c in "uwp"]
        if self._k3 is not None:
            names.append("gamma3")
        names += [f"l3n{k}{c}" for k in range(1, M3 + 1) for c in "uwp"]
        ix = {nm: i for i, nm in enumerate(names)}
        nd = len(names)
        maps2, maps3 = [], []
        for k in range(M2 + 1):
            G = np.zeros((3, nd))
            if k == 0:
                if self._k2 is not None:
                    G[2, ix["gamma2"]] = 1.0
            else:
                for r, c in enumerate("uwp"):
                    G[r, ix[f"l2n{k}{c}"]] = 1.0
            maps2.append(G)
        for k in range(M3 + 1):
            G = np.zeros((3, nd))
            if k == 0:
                E = maps2[-1]
                G[:2] = self.elbow_map @ E[:2]
                G[2] = E[2]
                if self._k3 is not None:
                    G[2, ix["gamma3"]] += 1.0
            else:
                for r, c in enumerate("uwp"):
                    G[r, ix[f"l3n{k}{c}"]] = 1.0
            maps3.append(G)
        return nd, maps2, maps3, ix

    def _assemble(self, omega: float, segments: tuple[int, int] | None = None):
        """K(omega) on the frame's dofs; ``segments`` (M2, M3) fixes the meshes (default: those omega needs)."""
        p = self.params
        m2, m3 = (None, None) if segments is None else segments
        s2, s3 = self._segments(omega, self.links[0], m2), self._segments(omega, self.links[1], m3)
        nd, maps2, maps3, ix = self._layout(s2["M"], s3["M"])
        K = np.zeros((nd, nd))
        for seg, maps in ((s2, maps2), (s3, maps3)):
            for j in range(seg["M"]):
                G = np.vstack([maps[j], maps[j + 1]])
                K += G.T @ seg["K"][j] @ G
        w2 = omega * omega
        e2, e3, tip = maps2[-1], maps3[0], maps3[-1]
        lump = np.zeros((nd, nd))
        lump += p.Mc * (e2[:2].T @ e2[:2]) + p.Icv * np.outer(e2[2], e2[2])
        lump += p.Mtip * (tip[:2].T @ tip[:2]) + p.Itipv * np.outer(tip[2], tip[2])
        if self._k2 is not None:
            i = ix["gamma2"]
            K[i, i] += self._k2
            lump[i, i] += p.J2
        if self._k3 is not None:
            i = ix["gamma3"]
            K[i, i] += self._k3
            lump += p.J3 * np.outer(e3[2], e3[2])   # the rotor turns with link 3's root
        K -= w2 * lump
        return K, (s2, s3, maps2, maps3, lump + 0.0)

    def _scaled(self, omega: float) -> np.ndarray:
        K = self._assemble(omega)[0]
        d = 1.0 / np.sqrt(np.maximum(np.abs(np.diag(K)), 1e-300))
        return d[:, None] * K * d[None, :]

    def count(self, omega) -> np.ndarray:
        """Natural frequencies strictly below each omega (Wittrick-Williams, J0 = 0), int array."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        return np.array([int(np.count_nonzero(np.linalg.eigvalsh(self._scaled(float(w))) < 0.0)) for w in omega])

    def static_response(self, *, tau2: float = 0.0, tau3: float = 0.0, tip_force=(0.0, 0.0)) -> dict:
        """The exact static response about the sag to joint torques and an in-plane tip force (K(0)^-1 f).

        Parameters
        ----------
        tau2 : float, optional
            Joint-2 torque [N m] in the sense of theta2 (spring shoulder only; a clamp reacts it).
        tau3 : float, optional
            Joint-3 torque [N m] in the sense of theta3 (link 3 turning up; spring elbow only).
        tip_force : (float, float), optional
            Extra tip force (outward, up) [N] in the arm's plane.

        Returns
        -------
        dict
            ``tip`` (outward, up) displacement of the tip [m], ``turn2``, ``turn3`` the joints' turns [rad]
            (in the senses of theta2, theta3; 0 for a clamp).

        Raises
        ------
        ValueError
            For a non-finite load.

        Examples
        --------
        >>> import math
        >>> from modal import ArmParameters, Clamped, SpringHinge
        >>> eq = SaggedVerticalEquation(ArmParameters.preset(), math.pi / 2, 0.0, SpringHinge(K=100.0), Clamped(),
        ...                             gravity=9.81)
        >>> r = eq.static_response(tau2=1.0)
        >>> bool(0.0095 < r["turn2"] < 0.0105)     # about tau2 / K2, less the weights' own softening
        True
        """
        for name, v in (("tau2", tau2), ("tau3", tau3), ("tip_force", np.asarray(tip_force, dtype=float).ravel())):
            if not np.all(np.isfinite(v)):
                raise ValueError(f"{name} = {v!r} must be finite")
        F = np.asarray(tip_force, dtype=float).ravel()
        if F.shape != (2,):
            raise ValueError(f"tip_force = {tip_force!r} must be (outward, up)")
        K, (s2, s3, maps2, maps3, _) = self._assemble(0.0)
        nd, _, _, ix = self._layout(s2["M"], s3["M"])
        th = float(self.sagged.state(3, [self.params.L3])[0][0])
        t, n = np.array([math.sin(th), math.cos(th)]), np.array([math.cos(th), -math.sin(th)])
        f = maps3[-1].T @ np.array([F @ t, F @ n, 0.0])
        if self._k2 is not None:
            f[ix["gamma2"]] += tau2
        if self._k3 is not None:
            f[ix["gamma3"]] -= tau3   # gamma3 turns link 3 in the sense of its theta, theta3's opposite
        d = np.linalg.solve(K, f)
        u, w, _ = maps3[-1] @ d
        return {"tip": tuple((u * t + w * n).tolist()),
                "turn2": float(d[ix["gamma2"]]) if self._k2 is not None else 0.0,
                "turn3": -float(d[ix["gamma3"]]) if self._k3 is not None else 0.0}

    def frequency_scale(self) -> float:
        """A circular frequency of the order of the first mode's [rad/s]."""
        p = self.params
        EI2v, _ = p.in_plane_rigidities()
        m = p.rho2 * p.L2 + p.Mc + p.rho3 * p.L3 + p.Mtip
        return math.sqrt(3.0 * EI2v / ((p.L2 + p.L3) ** 3 * m))

    def roots(self, n_modes: int, *, guess=None, window: float = 0.08) -> np.ndarray:
        """The n_modes lowest circular frequencies [rad/s], bracketed by the count and polished (to a few 1e-11).

        ``guess`` (e.g. the gravity-free roots) seeds brackets of relative half-width ``window``; a seeded
        bracket is used only where the count confirms it holds root j alone (count j - 1 and j at its ends).
        """
        hi = self.frequency_scale()
        while self.count([hi])[0] < n_modes:
            hi *= 2.0
        out = np.empty(n_modes)
        c_hi = int(self.count([hi])[0])
        lo_all, c_lo = 0.0, 0
        g = None if guess is None else np.asarray(guess, dtype=float).ravel()
        for j in range(1, n_modes + 1):
            lo, up, cl, cu = lo_all, hi, c_lo, c_hi
            if g is not None and g.size >= j and g[j - 1] > 0.0:
                a_, b_ = max(lo_all, g[j - 1] * (1.0 - window)), g[j - 1] * (1.0 + window)
                ca, cb = (int(c) for c in self.count([a_, b_]))
                if ca == j - 1 and cb == j:
                    lo, up, cl, cu = a_, b_, ca, cb
            for _ in range(200):   # isolate root j: count(lo) = j - 1, count(up) = j
                if cl == j - 1 and cu == j:
                    break
                mid = 0.5 * (lo + up)
                c = int(self.count([mid])[0])
                if c >= j:
                    up, cu = mid, c
                else:
                    lo, cl = mid, c
            if not (cl == j - 1 and cu == j):
                raise RuntimeError(f"root {j} could not be isolated (a multiple root?) near {up!r} rad/s")
            mesh = (self._n_segments(up, self.links[0]), self._n_segments(up, self.links[1]))
            K = self._assemble(0.5 * (lo + up), mesh)[0]
            d = 1.0 / np.sqrt(np.maximum(np.abs(np.diag(K)), 1e-300))   # one mesh and scaling per bracket

            def f(w, j=j, d=d, mesh=mesh):
                return float(np.linalg.eigvalsh(d[:, None] * self._assemble(float(w), mesh)[0] * d[None, :])[j - 1])

            fv = lambda x, rows, f=f: np.array([f(v) for v in np.atleast_1d(x)])  # noqa: E731
            a_, b_ = np.array([lo]), np.array([up])
            out[j - 1] = float(chandrupatla(fv, a_, b_, fv(a_, None), fv(b_, None), xtol=1e-15, maxiter=200)[0])
            lo_all, c_lo = out[j - 1] * (1.0 + 1e-12), j
        return out


class SaggedVerticalModeSet:
    """In-plane modes about the sag: ``omega``, ``frequencies_hz`` and the fields u, w (local sagged frames).

    Mass-normalized: ``int rho (u_i u_j + w_i w_j)`` plus the bodies and hubs is the identity.

    Parameters
    ----------
    eq : SaggedVerticalEquation
    omega : array_like
        Its roots [rad/s] (:meth:`SaggedVerticalEquation.roots`).

    Examples
    --------
    >>> import math
    >>> from modal import ArmParameters, Clamped, SpringHinge
    >>> m = solve_vertical_sag_modes(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.5,
    ...                              shoulder=SpringHinge(K=100.0), elbow=Clamped(), gravity=9.81, n_modes=3)
    >>> bool(np.allclose(m.mass_matrix, np.eye(3), atol=1e-9))
    True
    >>> m.fields(3, [0.52]).shape          # (u, w, psi) of each mode at link 3's tip
    (3, 3, 1)
    """

    def __init__(self, eq: SaggedVerticalEquation, omega: np.ndarray):
        self.equation, self.omega = eq, np.asarray(omega, dtype=float)
        self.params = eq.params
        self._fields = []
        for w in self.omega:
            K, (s2, s3, maps2, maps3, lump) = eq._assemble(float(w))
            d = 1.0 / np.sqrt(np.abs(np.diag(K)))
            ev, V = np.linalg.eigh(d[:, None] * K * d[None, :])
            v = d * V[:, int(np.argmin(np.abs(ev)))]
            segs = []
            for seg, maps in ((s2, maps2), (s3, maps3)):
                st = []
                for j in range(seg["M"]):
                    G = np.vstack([maps[j], maps[j + 1]])
                    de = G @ v
                    fl = -(seg["Kraw"][j] @ de)[:3]          # f(x0) = -(left end force)
                    s0 = np.r_[de[:3] / seg["Dd"], fl / seg["Df"]]
                    st.append(s0)
                segs.append(np.array(st))
            mass = v @ lump @ v
            for k, seg in enumerate((s2, s3)):
                t, wq = gauss_legendre(16)
                z = 0.5 * (t + 1.0)
                vals = self._eval(seg, segs[k], z)              # (M, nz, 6) scaled
                uw = vals[:, :, :2] * seg["h"]
                mass += eq.links[k]["rho"] * seg["h"] * 0.5 * float(np.sum(wq[None, :, None] * uw**2))
            scale = 1.0 / math.sqrt(mass)
            self._fields.append((s2, s3, [sg * scale for sg in segs], v * scale))

    @staticmethod
    def _eval(seg, s0, z, rows=None):
        """Scaled states (len(rows), nz, 6) of segments ``rows`` (default all) from their left states s0."""
        S = seg["S"] if rows is None else seg["S"][rows]
        zk = np.asarray(z, dtype=float)[:, None] ** np.arange(_N_TERMS)[None, :]   # (nz, K)
        Phi = np.einsum("zk,mkab->mzab", zk, S)                                      # (M, nz, 6, 6)
        return np.einsum("mzab,mb->mza", Phi, s0)

    @property
    def frequencies_hz(self) -> np.ndarray:
        """Natural frequencies [Hz]."""
        return self.omega / (2.0 * math.pi)

    @property
    def n_modes(self) -> int:
        """Number of modes."""
        return int(self.omega.size)

    @property
    def mass_matrix(self) -> np.ndarray:
        """The kinetic-energy inner products of the modes (identity to round-off), from the fields alone:
        ``int rho (u_i u_j + w_i w_j)`` on both links (Gauss, 24 points per segment of 16 equal ones) plus
        Mc, Icv at link 2's end, the hubs J2 (shoulder turn) and J3 (link 3's root), Mtip and Itipv."""
        p, eq = self.params, self.equation
        t, wq = gauss_legendre(24)
        out = np.zeros((self.n_modes, self.n_modes))
        for link, L, rho in ((2, p.L2, p.rho2), (3, p.L3, p.rho3)):
            x = (np.arange(16)[:, None] + 0.5 * (t[None, :] + 1.0)).ravel() * (L / 16)
            f = self.fields(link, x)
            wt = np.tile(wq, 16) * (L / 32)
            out += rho * (np.einsum("iq,jq->ij", f[:, 0] * wt, f[:, 0]) + np.einsum("iq,jq->ij", f[:, 1] * wt, f[:, 1]))
        e2 = self.fields(2, [0.0, p.L2]); e3 = self.fields(3, [0.0, p.L3])
        d = lambda a, b: np.outer(a, b)  # noqa: E731
        out += p.Mc * (d(e2[:, 0, 1], e2[:, 0, 1]) + d(e2[:, 1, 1], e2[:, 1, 1])) + p.Icv * d(e2[:, 2, 1], e2[:, 2, 1])
        out += p.Mtip * (d(e3[:, 0, 1], e3[:, 0, 1]) + d(e3[:, 1, 1], e3[:, 1, 1])) + p.Itipv * d(e3[:, 2, 1], e3[:, 2, 1])
        if eq._k2 is not None:
            out += p.J2 * d(e2[:, 2, 0], e2[:, 2, 0])
        if eq._k3 is not None:
            out += p.J3 * d(e3[:, 2, 0], e3[:, 2, 0])
        return out

    def fields(self, link: int, x) -> np.ndarray:
        """``(u, w, psi)`` of every mode at arc lengths x on link 2 or 3, shape (n_modes, 3, len(x))."""
        x = np.atleast_1d(np.asarray(x, dtype=float))
        out = np.empty((self.omega.size, 3, x.size))
        for i, (s2, s3, segs, _) in enumerate(self._fields):
            seg, s0 = ((s2, segs[0]) if link == 2 else (s3, segs[1]))
            j = np.minimum((x / seg["h"]).astype(int), seg["M"] - 1)
            z = x / seg["h"] - j
            val = np.einsum("qk,qkab,qb->qa", z[:, None] ** np.arange(_N_TERMS)[None, :], seg["S"][j], s0[j])
            out[i, 0], out[i, 1], out[i, 2] = val[:, 0] * seg["h"], val[:, 1] * seg["h"], val[:, 2]
        return out


def solve_vertical_sag_modes(params: ArmParameters, *, theta2: float, theta3: float, shoulder, elbow,
                             gravity: float, n_modes: int = 4) -> SaggedVerticalModeSet:
    """The ``n_modes`` lowest in-plane modes about the exact static sag (module docstring).

    Parameters
    ----------
    params : ArmParameters
    theta2, theta3 : float
        Commanded angles [rad].
    shoulder, elbow : Clamped or SpringHinge
    gravity : float
        [m/s^2], > 0.
    n_modes : int, optional
        1..60.

    Returns
    -------
    SaggedVerticalModeSet

    Raises
    ------
    ValueError, TypeError
        For a bad argument (named).

    Examples
    --------
    >>> import math
    >>> from modal import ArmParameters, Clamped
    >>> m = solve_vertical_sag_modes(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.0, shoulder=Clamped(),
    ...                              elbow=Clamped(), gravity=9.81, n_modes=2)
    >>> [round(float(f), 3) for f in m.frequencies_hz]
    [1.703, 5.01]
    """
    check_int_in_range("n_modes", n_modes, 1, MAX_MODES)
    eq = SaggedVerticalEquation(params, theta2, theta3, shoulder, elbow, gravity=gravity)
    st = eq.sagged
    from .vertical import VerticalFrequencyEquation   # the gravity-free roots at the static angles seed the brackets

    free = VerticalFrequencyEquation(params, st.theta3_static, shoulder, elbow)
    seed = lowest_roots(free, int(n_modes), free.n_rigid, None)   # the roots only: no shapes are needed
    unstable = int(eq.count([1e-6 * eq.frequency_scale()])[0])
    if unstable:
        raise ValueError(f"gravity = {float(gravity)!r} m/s^2 at theta2 = {float(theta2)!r} rad, theta3 = "
                         f"{float(theta3)!r} rad with shoulder={shoulder!r}, elbow={elbow!r} is statically unstable "
                         f"about its sag: {unstable} mode(s) with omega^2 <= 0 (a spring hinge too soft for what it "
                         "holds up)")
    return SaggedVerticalModeSet(eq, eq.roots(int(n_modes), guess=seed))
