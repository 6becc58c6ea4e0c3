"""The paper's Tables 2-4 recomputed with the model, side by side with the published values."""

from __future__ import annotations

import dataclasses
import math
from typing import Callable, Iterator

import numpy as np

from .joints import Clamped, Joint, PinnedSpring
from .modes import solve_modes
from .parameters import ArmParameters, load_paper_tables

__all__ = ["PaperTable", "paper_table_cases", "reproduce_tables"]


@dataclasses.dataclass(frozen=True)
class PaperTable:
    """One published table and the model's values at the same configurations.

    Attributes
    ----------
    key : str
        ``"table2"``, ``"table3"`` or ``"table4_K1=50"`` etc.
    title : str
    theta3_deg : numpy.ndarray, shape (N,)
    paper_hz, model_hz : numpy.ndarray, shape (N, 3)
        f1..f3 as printed and as computed.
    """

    key: str
    title: str
    theta3_deg: np.ndarray
    paper_hz: np.ndarray
    model_hz: np.ndarray

    @property
    def error_pct(self) -> np.ndarray:
        """Model minus paper, in percent of the paper's value, shape (N, 3)."""
        return 100.0 * (self.model_hz / self.paper_hz - 1.0)

    def as_dict(self) -> dict:
        """JSON-ready dict of the table."""
        return {"key": self.key, "title": self.title, "theta3_deg": self.theta3_deg.tolist(),
                "paper_hz": self.paper_hz.tolist(), "model_hz": self.model_hz.tolist(),
                "error_pct": self.error_pct.tolist()}


def paper_table_cases() -> Iterator[tuple[str, str, Joint, bool, np.ndarray, np.ndarray]]:
    """The published tables as ``(key, title, joint, torsion, theta3_deg, paper_hz)``.

    theta2 is 90 deg throughout (Table 4 says so; the clamped tables do not depend on it).

    Examples
    --------
    >>> [case[0] for case in paper_table_cases()]
    ['table2', 'table3', 'table4_K1=50', 'table4_K1=100', 'table4_K1=300']
    """
    t = load_paper_tables()
    yield "table2", t["table2"]["title"], Clamped(), True, np.array(t["table2"]["theta3_deg"], float), np.array(t["table2"]["rows"])
    yield "table3", t["table3"]["title"], Clamped(), False, np.array(t["table3"]["theta3_deg"], float), np.array(t["table3"]["rows"])
    for k1, rows in t["table4"]["K1"].items():
        yield (f"table4_K1={k1}", f"{t['table4']['title']}, K1 = {k1}", PinnedSpring(K1=float(k1)), True,
               np.array(t["table4"]["theta3_deg"], float), np.array(rows))


def reproduce_tables(params: ArmParameters | None = None, *,
                     progress: Callable[[int, int], None] | None = None) -> list[PaperTable]:
    """Recompute f1..f3 of Tables 2, 3 and 4 with the model.

    Parameters
    ----------
    params : ArmParameters, optional
        Default: the ``"paper"`` preset.
    progress : callable, optional
        Called as ``progress(done, total)`` after each configuration.

    Returns
    -------
    list of PaperTable

    Examples
    --------
    >>> tabs = reproduce_tables()
    >>> bool(max(float(np.abs(t.error_pct).max()) for t in tabs) < 4.0)
    True
    """
    p = ArmParameters.preset("paper") if params is None else params
    cases = list(paper_table_cases())
    total = sum(len(c[4]) for c in cases)
    done = 0
    out = []
    for key, title, joint, torsion, th3, paper in cases:
        model = np.empty_like(paper)
        guess = None
        for i, deg in enumerate(th3):
            m = solve_modes(p, theta2=math.pi / 2, theta3=math.radians(deg), joint=joint, n_modes=3,
                            torsion=torsion, guess=guess)
            model[i] = m.frequencies_hz
            guess = m.omega
            done += 1
            if progress is not None:
                progress(done, total)
        out.append(PaperTable(key, title, th3, paper, model))
    return out
