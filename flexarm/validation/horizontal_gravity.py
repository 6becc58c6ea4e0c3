"""Gravity in the horizontal subsystem: the shift of f1..f4 by the weights, analytic against the exudyn FE.

Run: ``python -m flexarm.validation.horizontal_gravity [--g 9.81] [--no-fe] [--meshes 32 64] [--out out]``

Part 1 (the mechanisms, analytic only; docs/model.md section 12): the preload alone, + coupling to first order,
+ coupling by Ritz on 60 preloaded modes (the check of the exact coupled solver), the exact coupled solver, and
linearized about the exact sag (``solve_modes(..., gravity=g, sag=True)``).
Part 2 (unless --no-fe, about 4 minutes): the full analytic shifts against the exudyn gravity-linearized FE
(``fe_reference.gravity.horizontal_shift_table``, Richardson 32/64): per joint 1 (clamped, K1 = 50, 100, 300)
and orientation of link 3, theta3 in 10 deg steps, the shift of f1..f4 in % for both and the difference in
percentage points, and the largest difference per joint. Writes ``OUT/gravity_shifts.txt`` and
``OUT/gravity_shifts.png`` (f1..f4 against theta3, gravity off and on, link 3 up and down: model lines, FE
markers).

Part 1's columns: theta3 [deg] (positive: link 3 turned up), then the shifts in % of f1..f4. Pinned rows use the
complete root kinematics (root_twist=True), as the 3-D FE has it.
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


def analytic_shifts(p, theta2, theta3, joint, g, n=4):
    """Exact shifts [%] of f1..fn: the preload, the preload + coupling, and preload + coupling + sag."""
    off = solve_modes(p, theta2=theta2, theta3=theta3, joint=joint, n_modes=n).omega
    out = []
    for kw in ({}, {"coupling": True}, {"sag": True}):
        w = solve_modes(p, theta2=theta2, theta3=theta3, joint=joint, n_modes=n, gravity=g, **kw).omega
        out.append(100 * (w / off - 1))
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--g", type=float, default=9.81, help="gravity [m/s^2]")
    ap.add_argument("--no-fe", action="store_true", help="skip the FE comparison (part 2)")
    ap.add_argument("--meshes", type=int, nargs=2, default=(32, 64), help="FE elements per link (coarse, fine)")
    ap.add_argument("--out", default="out", help="directory for gravity_shifts.{txt,png} (default out)")
    a = ap.parse_args(argv)
    p = ArmParameters.preset()
    fmt = lambda v: " ".join(f"{x:+6.2f}" for x in v)  # noqa: E731
    print(f"gravity {a.g} m/s^2, preset arm; shifts of f1..f4 in %")
    print("part 1, theta2 = 90 deg, clamped: preload | + coupling, 1st order | + coupling, Ritz 60 | + coupling, exact"
          " | + coupling + sag, exact")
    for th3 in (0, 30, 60, 90, -30, -60, -90):
        r = shifts(p, math.pi / 2, math.radians(th3), Clamped(), a.g)
        e = analytic_shifts(p, math.pi / 2, math.radians(th3), Clamped(), a.g)
        print(f"{th3:+5d}  | " + " | ".join(fmt(v) for v in (r[0], r[1], r[2], e[1], e[2])))
    if a.no_fe:
        return
    from fe_reference.gravity import horizontal_shift_table  # the FE witness (benchmarks may use it; modal/ never)

    t = horizontal_shift_table(meshes=tuple(a.meshes), g=a.g)
    joints = {"clamped": Clamped(), "K1=50": PinnedSpring(50.0), "K1=100": PinnedSpring(100.0),
              "K1=300": PinnedSpring(300.0)}
    print(f"\npart 2: analytic (preload + coupling + sag) vs FE (Richardson {a.meshes[0]}/{a.meshes[1]}), "
          "theta2 = 90 deg; shift of f1..f4 in %, and analytic - FE in percentage points")
    summary = []
    lines = []
    f_model = np.zeros(t.f_on_richardson.shape)
    for ji, name in enumerate(t.joints):
        worst = np.zeros(4); worst_c = np.zeros(4)
        for oi, sign in enumerate((1, -1)):
            print(f"\n{name}, link 3 {'up' if sign > 0 else 'down'}")
            print("theta3 |  FE f1..f4                  |  analytic f1..f4            |  analytic - FE [pp]        "
                  " |  coupling only - FE [pp]")
            for ti, th in enumerate(t.theta3_deg):
                if sign < 0 and th == 0:
                    continue
                fe = t.shift_richardson[ji, oi, ti]
                e = analytic_shifts(p, math.pi / 2, math.radians(sign * th), joints[name], a.g)
                f_model[ji, oi, ti] = t.f_off_richardson[ji, oi, ti] * (1.0 + e[2] / 100.0)
                d, dc = e[2] - fe, e[1] - fe
                worst = np.maximum(worst, np.abs(d)); worst_c = np.maximum(worst_c, np.abs(dc))
                row = f"{sign * th:+5.0f}  | {fmt(fe)} | {fmt(e[2])} | {fmt(d)} | {fmt(dc)}"
                print(row); lines.append(f"{name:8s} " + row)
        if 0.0 in t.theta3_deg:  # theta3 = 0 is one configuration: "down" repeats "up"
            k0 = list(t.theta3_deg).index(0.0)
            f_model[ji, 1, k0] = f_model[ji, 0, k0]
        summary.append((name, worst, worst_c))
    fmt4 = lambda v: " ".join(f"{x:7.4f}" for x in v)  # noqa: E731
    tail = ["", "largest |analytic - FE| over theta3 = -90..90 [pp], f1..f4: with the sag | coupling only"]
    tail += [f"{name:8s} {fmt4(w)} | {fmt(wc)}" for name, w, wc in summary]
    print("\n".join(tail))
    import os
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "gravity_shifts.txt"), "w") as fh:
        fh.write("joint    theta3 | FE shift f1..f4 [%] | analytic | analytic - FE [pp] | coupling only - FE [pp]\n")
        fh.write("\n".join(lines + tail) + "\n")
    png = os.path.join(a.out, "gravity_shifts.png")
    plot_shifts(t, f_model, png)
    print(f"wrote {png} and {os.path.join(a.out, 'gravity_shifts.txt')}")


def plot_shifts(t, f_model, path) -> None:
    """f1..f4 [Hz] against |theta3|: gravity off, and on with link 3 up and down; the analytic model as lines,
    the FE (Richardson) as markers; clamped and K1 = 100 columns."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = [0] + [t.joints.index(x) for x in t.joints if x == "K1=100"]
    fig, axes = plt.subplots(4, len(cols), figsize=(5.4 * len(cols), 8.6), sharex=True, squeeze=False)
    for c, j in enumerate(cols):
        for i in range(4):
            ax = axes[i, c]
            ax.plot(t.theta3_deg, t.f_off_richardson[j, 0, :, i], "k-", lw=1.1, label="gravity off (FE; the model within 0.01 %)")
            ax.plot(t.theta3_deg, f_model[j, 0, :, i], "C3-", lw=1.3, label="model, g on, link 3 up (+theta3)")
            ax.plot(t.theta3_deg, f_model[j, 1, :, i], "C0--", lw=1.3, label="model, g on, link 3 down (-theta3)")
            ax.plot(t.theta3_deg, t.f_on_richardson[j, 0, :, i], "C3o", ms=4, mfc="none", label="exudyn FE, up")
            ax.plot(t.theta3_deg, t.f_on_richardson[j, 1, :, i], "C0s", ms=4, mfc="none", label="exudyn FE, down")
            ax.set_ylabel(f"f{i + 1} [Hz]")
            ax.grid(alpha=0.3)
            if i == 0:
                ax.set_title(f"joint 1 {t.joints[j]}, theta2 = 90 deg, g = {t.g:g} m/s^2", fontsize=9)
                ax.legend(fontsize=6.5)
        axes[-1, c].set_xlabel("|theta3| [deg]")
    fig.suptitle("horizontal modes about the sag: exact linearization (lines) vs the exudyn FE (markers)",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    main()
