"""PNG figures of the model: mode shapes on the arm and frequency-versus-elbow-angle curves."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Sequence

import numpy as np

from modal import ModeSet
from modal.tables import PaperTable

__all__ = ["plot_mode_shapes", "plot_vertical_mode_shapes", "plot_vertical_sag_modes", "describe_vertical", "plot_table",
           "plot_frequency_sweep"]


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _describe(modes: ModeSet) -> str:
    j = modes.joint
    joint = "clamped" if j.name == "clamped" else f"pinned-spring K1 = {j.K1:g} N m/rad" + (", root twist" if j.root_twist else "")
    tors = "" if modes.torsion else ", no torsion"
    return (f"{joint}, theta2 = {math.degrees(modes.theta2):.4g} deg, theta3 = {math.degrees(modes.theta3):.4g} deg{tors}")


def _save(fig, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    _pyplot().close(fig)
    return path


def plot_mode_shapes(modes: ModeSet, path: str | Path, *, n_points: int = 101, note: str | None = None) -> Path:
    """Draw each mode on the arm, the links laid out along one line (the paper's Figs. 4-5).

    As in the paper, the two links are unfolded into the horizontal plane, so the system
    mode reads as one curve over the whole arm, x = x2 on link 2 and x = L2 + x3 on link 3
    (Eq. (27)); the horizontal deflection is drawn normal to it, scaled to 15% of the arm's
    length, and link 2's twist T2 as a dashed curve on its own scale.

    Parameters
    ----------
    modes : ModeSet
    path : str or Path
        PNG file to write.
    n_points : int, optional
        Points per link.
    note : str, optional
        Appended to the title (e.g. the gravity the modes are about).

    Returns
    -------
    Path
    """
    plt = _pyplot()
    p = modes.params
    x2 = np.linspace(0.0, p.L2, n_points)
    x3 = np.linspace(0.0, p.L3, n_points)
    y2, y3, t2 = modes.phi(x2), modes.psi(x3), modes.eta(x2)
    e3, n3 = np.array([1.0, 0.0]), np.array([0.0, 1.0])
    elbow = np.array([p.L2, 0.0])
    span = p.L2 + p.L3
    n = modes.n_modes
    cols = min(n, 2)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(6.0 * cols, 3.4 * rows), squeeze=False)
    for j in range(n):
        ax = axes[j // cols][j % cols]
        amp = max(np.abs(y2[j]).max(), np.abs(y3[j]).max(), 1e-300)
        k = 0.15 * span / amp
        ax.plot([0, p.L2, *(elbow + p.L3 * e3)[[0]]], [0, 0, (elbow + p.L3 * e3)[1]], color="0.6", lw=4,
                solid_capstyle="round", label="arm (undeformed)")
        link3 = elbow[None, :] + x3[:, None] * e3[None, :] + k * y3[j][:, None] * n3[None, :]
        ax.plot(x2, k * y2[j], color="C0", lw=2, label="bending y2, y3")
        ax.plot(link3[:, 0], link3[:, 1], color="C0", lw=2)
        if modes.torsion and np.abs(t2[j]).max() > 0:
            kt = 0.15 * span / np.abs(t2[j]).max()
            ax.plot(x2, kt * t2[j], "--", color="C3", lw=1.5, label="twist T2 (own scale)")
        ax.plot([0], [0], "ks", ms=8)
        ax.plot(*elbow, "ko", ms=9)
        ax.plot(*(elbow + p.L3 * e3 + k * y3[j, -1] * n3), "k^", ms=8)
        ax.set_title(f"mode {j + 1}: {modes.frequencies_hz[j]:.4f} Hz")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("m")
        ax.grid(alpha=0.3)
        if j == 0:
            ax.legend(fontsize=7, loc="best")
    for j in range(n, rows * cols):
        axes[j // cols][j % cols].axis("off")
    fig.suptitle("Horizontal system modes: " + _describe(modes) + (f", {note}" if note else ""), fontsize=10)
    return _save(fig, path)


def plot_table(table: PaperTable, path: str | Path, *, sweep_deg: np.ndarray | None = None,
               sweep_hz: np.ndarray | None = None) -> Path:
    """f1..f3 against theta3: the model as lines, the published values as markers.

    Parameters
    ----------
    table : PaperTable
    path : str or Path
    sweep_deg, sweep_hz : numpy.ndarray, optional
        A dense model sweep to draw as lines (default: the model at the table's rows).
    """
    plt = _pyplot()
    xd = table.theta3_deg if sweep_deg is None else sweep_deg
    yd = table.model_hz if sweep_hz is None else sweep_hz
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
    for k, ax in enumerate(axes):
        ax.plot(xd, yd[:, k], "-", color=f"C{k}", label="model")
        ax.plot(table.theta3_deg, table.paper_hz[:, k], "o", mfc="none", color="k", label="paper")
        err = np.abs(table.error_pct[:, k]).max()
        ax.set_title(f"f{k + 1} (max |error| {err:.2f}%)", fontsize=10)
        ax.set_xlabel("theta3 [deg]")
        ax.set_ylabel("Hz")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"{table.key}: {table.title}", fontsize=10)
    return _save(fig, path)


def _plain_log_ticks(axis) -> None:
    """Label a log axis with plain numbers (``2``, ``5``, ``20``), not ``2x10^1``.

    Decades get a label, and so do the minor ticks at 2 and 5 times a power of ten.
    """
    from matplotlib.ticker import FuncFormatter, LogLocator

    def plain(value, _pos=None, *, minor=False):
        if not (value > 0 and math.isfinite(value)):
            return ""
        mantissa = value / 10.0 ** math.floor(math.log10(value) + 1e-9)
        if minor and round(mantissa) not in (2, 5):
            return ""
        return f"{value:g}"

    axis.set_major_locator(LogLocator(base=10.0))
    axis.set_minor_locator(LogLocator(base=10.0, subs=tuple(range(2, 10))))
    axis.set_major_formatter(FuncFormatter(plain))
    axis.set_minor_formatter(FuncFormatter(lambda v, pos: plain(v, pos, minor=True)))


def plot_frequency_sweep(theta_deg: np.ndarray, frequencies_hz: np.ndarray, path: str | Path, *,
                         xlabel: str, title: str, labels: Sequence[str] | None = None) -> Path:
    """Natural frequencies against an angle, one line per mode."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for k in range(frequencies_hz.shape[1]):
        ax.plot(theta_deg, frequencies_hz[:, k], label=(labels[k] if labels else f"f{k + 1}"))
    ax.set_xlabel(xlabel)
    ax.set_ylabel("Hz")
    ax.set_yscale("log")
    _plain_log_ticks(ax.yaxis)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax.set_title(title, fontsize=10)
    return _save(fig, path)


def describe_vertical(modes) -> str:
    """One line describing a vertical configuration: both joints and theta3 (degrees).

    >>> from modal import ArmParameters, Clamped, SpringHinge, solve_vertical_modes
    >>> describe_vertical(solve_vertical_modes(ArmParameters.preset(), theta3=0.0, shoulder=Clamped(),
    ...                                        elbow=SpringHinge(K=50.0), n_modes=1))
    'shoulder clamped, elbow spring K3 = 50 N m/rad, theta3 = 0 deg'
    """
    def joint(j, k):
        return "clamped" if j.name == "clamped" else f"spring K{k} = {j.K:g} N m/rad"

    return (f"shoulder {joint(modes.shoulder, 2)}, elbow {joint(modes.elbow, 3)}, "
            f"theta3 = {math.degrees(modes.theta3):.4g} deg")


def plot_vertical_mode_shapes(modes, path: str | Path, *, theta2: float = math.pi / 2, n_points: int = 101) -> Path:
    """Draw each in-plane mode on the arm in its own plane: the two links at their angle, deformed.

    Link 2 leaves the shoulder at ``theta2`` from the upward vertical (the drawing only: without
    gravity theta2 does not enter the modes), link 3 is turned from it by theta3; each point moves
    by ``u e_i + w n_i`` (axial and bending), scaled so that the largest displacement is 15% of the
    arm's length. A 0 Hz rigid mode is drawn the same way.

    Parameters
    ----------
    modes : modal.VerticalModeSet
    path : str or Path
        PNG file to write.
    theta2 : float, optional
        Drawing angle of link 2 from the upward vertical [rad].
    n_points : int, optional
        Points per link.

    Returns
    -------
    Path
    """
    p = modes.params
    x2 = np.linspace(0.0, p.L2, n_points)
    x3 = np.linspace(0.0, p.L3, n_points)
    a2 = 0.5 * math.pi - theta2                 # angle of link 2 from the horizontal, in the plane
    a3 = a2 + modes.theta3
    e2, n2 = np.array([math.cos(a2), math.sin(a2)]), np.array([-math.sin(a2), math.cos(a2)])
    e3, n3 = np.array([math.cos(a3), math.sin(a3)]), np.array([-math.sin(a3), math.cos(a3)])
    elbow = p.L2 * e2
    r2 = x2[:, None] * e2
    r3 = elbow + x3[:, None] * e3
    w2, u2, w3, u3 = modes.w2(x2), modes.u2(x2), modes.w3(x3), modes.u3(x3)

    def arm(ax):
        ax.plot([0, elbow[0], r3[-1, 0]], [0, elbow[1], r3[-1, 1]], color="0.7", lw=4, solid_capstyle="round",
                label="arm (undeformed)")

    shapes = [(u2[j][:, None] * e2 + w2[j][:, None] * n2, u3[j][:, None] * e3 + w3[j][:, None] * n3)
              for j in range(modes.n_modes)]
    return _draw_inplane_modes(modes.frequencies_hz, r2, r3, shapes, path, arm=arm, mode_label="mode (u e + w n)",
                               axis_labels=("horizontal [m]", "vertical [m]"),
                               title=f"Vertical (in-plane) system modes: {describe_vertical(modes)}", title_size=10)


def _draw_inplane_modes(frequencies_hz, r2, r3, shapes, path, *, arm, mode_label: str, axis_labels, title: str,
                        title_size: float) -> Path:
    """The in-plane mode drawing both vertical plots share: one panel per mode, the reference arm drawn by
    ``arm(ax)``, the links r2, r3 (points (p, 2)) displaced by each mode's (d2, d3), scaled to 15% of the
    arm's length, with the elbow body, the tip mass and the shoulder."""
    plt = _pyplot()
    span = float(np.linalg.norm(r2[-1] - r2[0]) + np.linalg.norm(r3[-1] - r3[0]))
    n = len(shapes)
    cols = min(n, 2)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(5.0 * cols, 4.2 * rows), squeeze=False)
    for j, (d2, d3) in enumerate(shapes):
        ax = axes[j // cols][j % cols]
        amp = max(np.linalg.norm(d2, axis=1).max(), np.linalg.norm(d3, axis=1).max(), 1e-300)
        k = 0.15 * span / amp
        arm(ax)
        for r, d in ((r2, d2), (r3, d3)):
            q = r + k * d
            ax.plot(q[:, 0], q[:, 1], color="C0", lw=2, label=mode_label if r is r2 else None)
        ax.plot(*(r2[-1] + k * d2[-1]), "s", color="C1", ms=8, label="elbow body")
        ax.plot(*(r3[-1] + k * d3[-1]), "o", color="C3", ms=7, label="tip mass")
        ax.plot(0, 0, "k^", ms=10)
        ax.set_aspect("equal")
        ax.set_title(f"mode {j + 1}: {frequencies_hz[j]:.4f} Hz")
        ax.set_xlabel(axis_labels[0])
        ax.set_ylabel(axis_labels[1])
        ax.grid(alpha=0.3)
        if j == 0:
            ax.legend(fontsize=7, loc="best")
    for j in range(n, rows * cols):
        axes[j // cols][j % cols].axis("off")
    fig.suptitle(title, fontsize=title_size)
    return _save(fig, path)


def _sagged_line(st, link: int, x: np.ndarray, start: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points (len(x), 2) of a sagged link in (x outward, z up) from ``start``, and its tangent angles."""
    theta = st.state(link, x)[0]
    d = np.stack([np.sin(theta), np.cos(theta)], axis=1)
    steps = 0.5 * (d[1:] + d[:-1]) * np.diff(x)[:, None]          # trapezoid: fine for a drawing
    return start + np.vstack([np.zeros((1, 2)), np.cumsum(steps, axis=0)]), theta


def plot_vertical_sag_modes(modes, path: str | Path, *, title: str, n_points: int = 201) -> Path:
    """Draw each in-plane mode about the sag: the unloaded arm, the sagged arm and the mode ``u t0 + w n0``.

    The sagged links are integrated from their tangent angles (``SaggedState.state``: theta from the
    upward vertical, x outward and z up, so ``t0 = (sin theta, cos theta)``, ``n0 = (cos theta,
    -sin theta)``); each mode's displacement is scaled so that its largest is 15% of the arm's length.

    Parameters
    ----------
    modes : modal.vertical_sag.SaggedVerticalModeSet
    path : str or Path
        PNG file to write.
    title : str
    n_points : int, optional
        Points per link.

    Returns
    -------
    Path
    """
    st, p = modes.equation.sagged, modes.params
    x2, x3 = np.linspace(0.0, p.L2, n_points), np.linspace(0.0, p.L3, n_points)
    r2, th2 = _sagged_line(st, 2, x2, np.zeros(2))
    r3, th3 = _sagged_line(st, 3, x3, r2[-1])
    a2, a3 = st.theta2, st.theta2 - st.theta3                      # the commanded (unloaded) links
    elbow0 = p.L2 * np.array([math.sin(a2), math.cos(a2)])
    tip0 = elbow0 + p.L3 * np.array([math.sin(a3), math.cos(a3)])
    f2, f3 = modes.fields(2, x2), modes.fields(3, x3)

    def arm(ax):
        ax.plot([0, elbow0[0], tip0[0]], [0, elbow0[1], tip0[1]], color="0.85", lw=3, ls="--",
                label="arm without gravity")
        ax.plot(np.r_[r2[:, 0], r3[:, 0]], np.r_[r2[:, 1], r3[:, 1]], color="0.6", lw=4, solid_capstyle="round",
                label="sagged arm")

    def disp(f, th, j):
        t0 = np.stack([np.sin(th), np.cos(th)], axis=1)
        n0 = np.stack([np.cos(th), -np.sin(th)], axis=1)
        return f[j, 0][:, None] * t0 + f[j, 1][:, None] * n0

    shapes = [(disp(f2, th2, j), disp(f3, th3, j)) for j in range(modes.n_modes)]
    return _draw_inplane_modes(modes.frequencies_hz, r2, r3, shapes, path, arm=arm, mode_label="mode (u t0 + w n0)",
                               axis_labels=("horizontal x [m]", "vertical z [m]"), title=title, title_size=9)
