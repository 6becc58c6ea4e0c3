"""Gravity in the horizontal subsystem: the shift of f1..f4 that the weights' axial preload gives (exact,
``solve_modes(..., gravity=9.81)``), and to first order the lateral-torsional coupling under the in-plane
bending moment and shear of the weights (docs/model.md section 12), against issue 14's FE shifts.

Run:  .venv/bin/python benchmarks/horizontal_gravity.py  [--g 9.81]

Columns: theta3 [deg] (positive: link 3 turned up), then the shifts in % of f1..f4: the preload alone
(exact); preload + coupling to first order (the coupling's energy on the exact preloaded modes); preload +
coupling by Rayleigh-Ritz on the 60 lowest preloaded modes (the coupling mixes bending and torsion modes,
which first order misses); and the Ritz estimate's change from 30 to 60 modes. Pinned rows use the complete root kinematics (root_twist=True), as the
3-D FE has it.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from modal import ArmParameters, Clamped, PinnedSpring, solve_modes


def static_resultants(p: ArmParameters, theta2: float, theta3: float, g: float):
    """The weights' static stress resultants along each link, as functions of x: N (axial, tension +), V (shear
    along the in-plane normal n = t x e_y) and M (in-plane bending moment about e_y), with M' = V.

    The part beyond a section weighs m_b g; its force on the inner part is F = -g m_b e_z, so N = F.t,
    V = F.n, and M = g * (sum of the outer masses times their horizontal offset beyond the section).
    """
    s2, c2 = math.sin(theta2), math.cos(theta2)
    s23, c23 = math.sin(theta2 - theta3), math.cos(theta2 - theta3)
    m3 = p.rho3 * p.L3 + p.Mtip
    mb2 = lambda x: p.rho2 * (p.L2 - x) + p.Mc + m3  # noqa: E731
    mb3 = lambda x: p.rho3 * (p.L3 - x) + p.Mtip  # noqa: E731
    moment3_root = g * s23 * (p.rho3 * p.L3**2 / 2 + p.Mtip * p.L3)
    link2 = (lambda x: -g * c2 * mb2(x), lambda x: -g * s2 * mb2(x),
             lambda x: g * s2 * (p.rho2 * (p.L2 - x) ** 2 / 2 + (p.Mc + m3) * (p.L2 - x)) + moment3_root)
    link3 = (lambda x: -g * c23 * mb3(x), lambda x: -g * s23 * mb3(x),
             lambda x: g * s23 * (p.rho3 * (p.L3 - x) ** 2 / 2 + p.Mtip * (p.L3 - x)))
    return link2, link3


def coupling_matrix(modes, g: float, n_quad: int = 160) -> np.ndarray:
    """The coupling's symmetric stiffness form on the modes [rad^2/s^2 on mass-normalized modes]:

        a(u, u) = sum over the links of  int [ -V y' T + M (T y'' - y' T') ] dx,

    with link 2's twist T2(x) and link 3's rigid twist T3 = cos(theta3) T2(L2) + sin(theta3) y2'(L2) (link 3's
    own torsion is not modelled); a(u, v) its polarization. Its diagonal is the first-order d(w_j^2).
    """
    p = modes.params
    (_, V2, M2), (_, V3, M3) = static_resultants(p, modes.theta2, modes.theta3, g)
    t, wq = np.polynomial.legendre.leggauss(n_quad)
    u = 0.5 * (t + 1.0)
    x2, x3 = u * p.L2, u * p.L3
    y1, y2d, T, Tx = (modes.phi(x2, derivative=1), modes.phi(x2, derivative=2), modes.eta(x2),
                      modes.eta(x2, derivative=1))
    w2, w3 = wq * 0.5 * p.L2, wq * 0.5 * p.L3
    A = ((y1 * (-V2(x2) * w2)) @ T.T + (y2d * (M2(x2) * w2)) @ T.T - (y1 * (M2(x2) * w2)) @ Tx.T)
    c, s = math.cos(modes.theta3), math.sin(modes.theta3)
    T3 = c * modes.eta([p.L2])[:, 0] + s * modes.phi([p.L2], derivative=1)[:, 0]
    z1, z2 = modes.psi(x3, derivative=1), modes.psi(x3, derivative=2)
    A += np.outer((-V3(x3) * w3) @ z1.T + (M3(x3) * w3) @ z2.T, T3)
    return 0.5 * (A + A.T)


def shifts(p, theta2, theta3, joint, g, n=4, n_ritz=60):
    """Shifts [%] of f1..fn: the preload (exact), preload + coupling to first order, and preload + coupling by
    Rayleigh-Ritz on the n_ritz lowest preloaded modes (and on half as many, to show its convergence)."""
    off = solve_modes(p, theta2=theta2, theta3=theta3, joint=joint, n_modes=n).omega
    pre = solve_modes(p, theta2=theta2, theta3=theta3, joint=joint, n_modes=n_ritz, gravity=g)
    w = pre.omega
    A = coupling_matrix(pre, g)
    first = np.sqrt(w[:n] ** 2 + np.diag(A)[:n])
    ritz = []
    for k in (n_ritz // 2, n_ritz):
        ev = np.linalg.eigvalsh(np.diag(w[:k] ** 2) + A[:k, :k])
        ritz.append(np.sqrt(ev[:n]))
    pct = lambda x: 100 * (x / off - 1)  # noqa: E731
    return pct(w[:n]), pct(first), pct(ritz[1]), pct(ritz[1]) - pct(ritz[0])


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--g", type=float, default=9.81, help="gravity [m/s^2]")
    a = ap.parse_args(argv)
    p = ArmParameters.preset()
    fmt = lambda v: " ".join(f"{x:+6.2f}" for x in v)  # noqa: E731
    print(f"gravity {a.g} m/s^2, preset arm; shifts of f1..f4 in %: preload exact | preload + coupling, first "
          "order | preload + coupling, Ritz on 60 preloaded modes | Ritz 60 - Ritz 30 (convergence)")
    for th2, name in ((0.0, "standing"), (math.pi, "hanging")):
        r = shifts(p, th2, 0.0, Clamped(), a.g)
        print(f"vertical column {name:8s} clamped: " + " | ".join(fmt(v) for v in r[:3]))
    for jname, joint in (("clamped", Clamped()), ("pinned K1 = 100 (root twist)", PinnedSpring(K1=100.0, root_twist=True))):
        print(f"\ntheta2 = 90 deg, {jname}")
        print("theta3 |       preload (exact)       |     + coupling, 1st order   |     + coupling, Ritz 60     | Ritz 60-30")
        for th3 in list(range(0, 91, 10)) + list(range(-10, -91, -10)):
            r = shifts(p, math.pi / 2, math.radians(th3), joint, a.g)
            print(f"{th3:+5d}  | " + " | ".join(fmt(v) for v in r[:3]) + f" | {np.abs(r[3]).max():.0e}")


if __name__ == "__main__":
    main()
