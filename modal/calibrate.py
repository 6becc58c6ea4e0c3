"""Calibration of the "paper" preset's Jc0, Jc_sin2 and J1 on the published tables (docs/model.md)."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Callable

import numpy as np

from .joints import Clamped, PinnedSpring
from .modes import solve_modes
from .parameters import ArmParameters, load_paper_tables, table1_parameters

__all__ = ["CALIBRATION_RTOL", "Calibration", "calibrate", "jc0_from_torsion_frequency", "presets_document", "write_presets"]


def jc0_from_torsion_frequency(params: ArmParameters, f_hz: float) -> float:
    """Elbow inertia about link 2's axis that puts link 2's clamped torsion mode at ``f_hz``.

    At theta3 = 0 torsion decouples: ``GJ2 eta'(L2) = w^2 Jc eta(L2)`` with ``eta(0) = 0``
    gives ``Jc0 = GJ2 kappa cot(kappa L2) / w^2``, ``kappa = w sqrt(b2 / GJ2)``.

    Examples
    --------
    >>> p = table1_parameters()
    >>> round(jc0_from_torsion_frequency(p, 16.9262) * 1e3, 4)   # kg m^2 * 1e3
    2.9293
    """
    w = 2.0 * math.pi * f_hz
    kappa = w * math.sqrt(params.b2 / params.GJ2)
    kL = kappa * params.L2
    # kappa cot(kappa L) = 1/L at kappa -> 0 (b2 -> 0)
    kcot = 1.0 / params.L2 if kL < 1e-8 else kappa / math.tan(kL)
    return params.GJ2 * kcot / w**2


#: Relative precision to which :func:`calibrate` fixes its fitted values on any machine: the fits'
#: stationary points are determined to about 1e-10 (see :func:`_stationary_point`), and this keeps a
#: margin of ten over that.
CALIBRATION_RTOL = 1e-9


@dataclasses.dataclass(frozen=True)
class Calibration:
    """Result of :func:`calibrate`: the fitted values, the presets and the fit residuals."""

    Jc0: float
    Jc_sin2: float
    J1: float
    paper: ArmParameters
    table1: ArmParameters
    table2_f3_residual_hz: np.ndarray
    table4_f3_residual_hz: np.ndarray

    def agrees_with_presets(self, rtol: float = CALIBRATION_RTOL) -> bool:
        """Whether the shipped "paper" and "table1" presets equal this calibration to ``rtol`` (every field)."""
        for name, fitted in (("paper", self.paper), ("table1", self.table1)):
            shipped = ArmParameters.preset(name).as_dict()
            for k, v in fitted.as_dict().items():
                if not abs(shipped[k] - v) <= rtol * abs(v):
                    return False
        return True

    def report(self) -> str:
        """A human-readable account of the fit."""
        r2, r4 = self.table2_f3_residual_hz, self.table4_f3_residual_hz
        lines = [
            "Calibration of the 'paper' preset (docs/model.md):",
            f"  Jc0     = {self.Jc0:.6e} kg m^2   closed form from Table 2 f3 at theta3 = 0 (pure link-2 torsion)",
            f"  Jc_sin2 = {self.Jc_sin2:.6e} kg m^2   least squares on Table 2's f3 column (10 rows)",
            f"  J1      = {self.J1:.6e} kg m^2   least squares on Table 4's f3 columns (30 rows); Table 1 says 0.00932",
            f"  Table 2 f3 residuals (model - paper) [Hz]: rms {np.sqrt(np.mean(r2**2)):.4f}, max |.| {np.abs(r2).max():.4f}",
            "    " + " ".join(f"{v:+.3f}" for v in r2),
            f"  Table 4 f3 residuals (model - paper) [Hz]: rms {np.sqrt(np.mean(r4**2)):.4f}, max |.| {np.abs(r4).max():.4f}",
        ]
        for k, chunk in zip(("K1=50 ", "K1=100", "K1=300"), r4.reshape(3, -1)):
            lines.append(f"    {k} " + " ".join(f"{v:+.3f}" for v in chunk))
        return "\n".join(lines)


def _f3(params, joint, theta3_deg, tick=None):
    out, guess = [], None
    for deg in theta3_deg:
        m = solve_modes(params, theta2=math.pi / 2, theta3=math.radians(deg), joint=joint, n_modes=3, guess=guess)
        out.append(m.frequencies_hz[2])
        guess = m.omega
        if tick is not None:
            tick()
    return np.array(out)


def _stationary_point(res: Callable, x0: float, *, rel_step: float = 1e-4, iterations: int = 8) -> float:
    """Gauss-Newton on the normal equation ``J(x)^T r(x) = 0`` of a one-parameter fit, from ``x0``.

    scipy's ``least_squares`` stops on its step tolerance where its 2-point Jacobian, at a nonzero
    residual, still leaves the gradient at a few 1e-9 of ``x`` (measured: 4e-9 for J1, and a
    different point under each BLAS kernel). Here ``J`` is a central difference at ``rel_step``: the
    roots' rounding (up to 3e-13 of f3, measured) puts ~3e-9 into J and its truncation ~1e-8 (the
    same in every row to first order), which moves the zero of ``J^T r`` by about 1e-10 of ``x``.
    """
    x = float(x0)
    for _ in range(iterations):
        h = rel_step * abs(x)
        r, rp, rm = res([x]), res([x + h]), res([x - h])
        J = (rp - rm) / (2.0 * h)
        dx = -float(J @ r) / float(J @ J)
        x += dx
        if abs(dx) <= 1e-13 * abs(x):
            break
    return x


def calibrate(*, progress: Callable[[int, int | None], None] | None = None) -> Calibration:
    """Derive Jc0, Jc_sin2 and J1 from the published tables exactly as docs/model.md describes.

    1. Table 1 read as mass per length, b2 from a steel section (``table1_parameters``).
    2. Jc0 in closed form from Table 2's f3 at theta3 = 0.
    3. Jc_sin2 by least squares (in Hz) on Table 2's f3 column, clamped joint.
    4. J1 by least squares (in Hz) on Table 4's f3 columns, pinned-spring, theta2 = 90 deg.

    Each least-squares fit is finished by Gauss-Newton on its normal equation with central
    differences, which fixes the minimum to about 1e-10 relative on any machine (the roots' rounding
    is up to 3e-13 of f3).

    Parameters
    ----------
    progress : callable, optional
        Called as ``progress(solves_done, None)`` after each modal solve (the number of
        least-squares iterations, hence the total, is not known in advance).

    Returns
    -------
    Calibration

    Examples
    --------
    >>> c = calibrate()                      # doctest: +SKIP
    >>> c.paper == ArmParameters.preset("paper")   # doctest: +SKIP
    True
    """
    from scipy.optimize import least_squares

    solves = [0]

    def tick():
        solves[0] += 1
        if progress is not None:
            progress(solves[0], None)

    t = load_paper_tables()
    base = table1_parameters()
    th2 = np.array(t["table2"]["theta3_deg"], float)
    f3_2 = np.array(t["table2"]["rows"])[:, 2]
    Jc0 = jc0_from_torsion_frequency(base, f3_2[0])

    def res2(x):
        p = dataclasses.replace(base, Jc0=Jc0, Jc_sin2=float(x[0]))
        return _f3(p, Clamped(), th2, tick) - f3_2

    fit2 = least_squares(res2, x0=[Jc0], bounds=([-Jc0], [np.inf]), x_scale=[Jc0], xtol=1e-14, ftol=None, gtol=None)
    Jc_sin2 = _stationary_point(res2, float(fit2.x[0]))
    clamped = dataclasses.replace(base, Jc0=Jc0, Jc_sin2=Jc_sin2)

    th4 = np.array(t["table4"]["theta3_deg"], float)
    cols = [(float(k1), np.array(rows)[:, 2]) for k1, rows in t["table4"]["K1"].items()]
    target4 = np.concatenate([c[1] for c in cols])

    def res4(x):
        p = dataclasses.replace(clamped, J1=float(x[0]))
        return np.concatenate([_f3(p, PinnedSpring(K1=k1), th4, tick) for k1, _ in cols]) - target4

    J1_0 = base.J1 / 2.0
    fit4 = least_squares(res4, x0=[J1_0], bounds=([0.0], [np.inf]), x_scale=[J1_0], xtol=1e-14, ftol=None, gtol=None)
    J1 = _stationary_point(res4, float(fit4.x[0]))
    paper = dataclasses.replace(clamped, J1=J1)
    table1 = dataclasses.replace(clamped, J1=base.J1)
    return Calibration(Jc0, Jc_sin2, J1, paper, table1, res2([Jc_sin2]), res4([J1]))


def presets_document(cal: Calibration) -> dict:
    """The content of ``modal/data/presets.json`` for a calibration."""
    return {
        "about": ("Written by `flexarm calibrate --write PATH` (modal.calibrate); do not edit by hand. "
                  "'paper': Table 1 read as mass per length, b2 = 7850 kg/m^3 * GJ2 / 80 GPa, "
                  "Jc0 and Jc_sin2 fitted on Table 2 f3, J1 fitted on Table 4 f3. "
                  "'table1': the same with Table 1's J1 = 0.00932 kg m^2."),
        "presets": {"paper": cal.paper.as_dict(), "table1": cal.table1.as_dict()},
    }


def write_presets(cal: Calibration, path: str | Path) -> Path:
    """Write :func:`presets_document` to ``path`` (a JSON file; its folder must exist).

    Nothing is ever written into the installed package: to update the shipped presets from a
    source checkout, give its ``modal/data/presets.json`` explicitly.

    Parameters
    ----------
    cal : Calibration
    path : str or Path
        The file to write.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ValueError
        If ``path`` is a folder or its parent folder does not exist.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:                    # doctest: +SKIP
    ...     write_presets(calibrate(), Path(d) / "presets.json").name
    'presets.json'
    """
    target = Path(path)
    if target.is_dir():
        raise ValueError(f"path = {str(target)!r} is a folder: give the JSON file to write, e.g. {str(target / 'presets.json')!r}")
    if not target.parent.is_dir():
        raise ValueError(f"path = {str(target)!r} is not allowed: its folder {str(target.parent)!r} does not exist")
    target.write_text(json.dumps(presets_document(cal), indent=1) + "\n", encoding="utf-8")
    return target
