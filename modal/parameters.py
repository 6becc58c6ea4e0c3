"""The arm's physical parameters (SI), their validation, and the named presets."""

from __future__ import annotations

import dataclasses
import functools
import json
import math
from importlib import resources
from typing import Any

from ._validation import check_finite, check_nonnegative, check_positive

__all__ = [
    "ArmParameters",
    "HORIZONTAL_FIELDS",
    "VERTICAL_FIELDS",
    "STEEL_DENSITY",
    "STEEL_SHEAR_MODULUS",
    "load_paper_tables",
    "table1_parameters",
]

#: Density of steel [kg/m^3], used only to estimate b2 (the paper's links are steel rods).
STEEL_DENSITY = 7850.0
#: Shear modulus of steel [Pa], used only to estimate b2 from GJ2.
STEEL_SHEAR_MODULUS = 80.0e9

_POSITIVE = ("L2", "L3", "rho2", "rho3", "EI2", "EI3", "GJ2")
_NONNEGATIVE = ("Mc", "Mtip", "Ic", "Itip", "J1", "b2", "Jc0")
#: The horizontal model's fields, in declaration order: what the FMUs, the presets file and
#: :meth:`ArmParameters.as_dict` carry.
HORIZONTAL_FIELDS = ("L2", "L3", "rho2", "rho3", "Mc", "Mtip", "Ic", "Itip", "J1", "EI2", "EI3", "GJ2", "b2",
                     "Jc0", "Jc_sin2")
#: The vertical (in-plane) subsystem's own fields, all with documented defaults (docs/model.md,
#: "Vertical (in-plane) subsystem"); ``EI2v``/``EI3v`` default to ``None``: equal to EI2/EI3.
VERTICAL_FIELDS = ("EI2v", "EI3v", "EA2", "EA3", "Icv", "Itipv", "J2", "J3")
_VERTICAL_POSITIVE = ("EA2", "EA3")
_VERTICAL_NONNEGATIVE = ("Icv", "Itipv", "J2", "J3")


@dataclasses.dataclass(frozen=True)
class ArmParameters:
    """Physical parameters of the two-link arm, SI units throughout.

    Parameters
    ----------
    L2, L3 : float
        Lengths of links 2 and 3 [m].
    rho2, rho3 : float
        Mass per length of links 2 and 3 [kg/m].
    Mc, Mtip : float
        Elbow ("center") mass and tip mass [kg].
    Ic, Itip : float
        Rotary inertia of the elbow mass about link 2's in-plane normal and of the tip
        mass about link 3's in-plane normal (the bending rotations) [kg m^2].
    J1 : float
        Inertia of joint 1 about the vertical axis [kg m^2] (pinned-spring joint only).
    EI2, EI3 : float
        Flexural rigidities [N m^2].
    GJ2 : float
        Torsional rigidity of link 2 [N m^2].
    b2 : float
        Polar mass moment of inertia per length of link 2 [kg m].
    Jc0, Jc_sin2 : float
        Elbow inertia about link 2's axis, ``Jc(theta3) = Jc0 + Jc_sin2 sin^2(theta3)``
        [kg m^2]; ``Jc0 >= 0`` and ``Jc0 + Jc_sin2 >= 0``.
    EI2v, EI3v : float or None, optional
        In-plane flexural rigidities for the vertical subsystem [N m^2], > 0; ``None`` (default):
        equal to EI2, EI3 (round sections, as Table 1's single values imply). Read them resolved
        with :meth:`in_plane_rigidities`.
    EA2, EA3 : float, optional
        Axial rigidities [N]; defaults 1.121e7 and 4.076e6 N: a steel section of the links' mass
        per length, ``EA = 200 GPa * rho / 7850 kg/m^3``.
    Icv, Itipv : float, optional
        Inertia of the elbow body and of the tip mass about the normal to the arm's plane (the
        in-plane rotation) [kg m^2]; defaults Table 1's Ic = 0.00365 and Itip = 2.93e-5 (assumed:
        Table 1 gives them only about the other axis).
    J2, J3 : float, optional
        Hub/rotor inertia of joint 2 (shoulder, on link 2's root) and of joint 3 (elbow rotor, on
        link 3's root) about the plane's normal [kg m^2]; defaults 0.0531 (the horizontal model's
        effective J1, rounded) and 0 (no data). Used by spring-hinged joints only.

    Raises
    ------
    ValueError
        If a field is not finite, a length, mass per length or rigidity is not > 0, an
        inertia or lumped mass is negative, or ``Jc(theta3)`` can become negative.

    Notes
    -----
    The vertical fields come last and all have defaults, so every call, preset and FMU that
    names only the 15 horizontal fields keeps working; :meth:`field_names` and :meth:`as_dict`
    list those 15 unless asked for ``vertical=True``.

    Examples
    --------
    >>> p = ArmParameters.preset("paper")
    >>> p.L2, p.EI2
    (0.52, 24.4)
    >>> import dataclasses
    >>> dataclasses.replace(p, EI2=-1.0)
    Traceback (most recent call last):
    ...
    ValueError: EI2 = -1.0 is not allowed: it must be finite and > 0
    """

    L2: float
    L3: float
    rho2: float
    rho3: float
    Mc: float
    Mtip: float
    Ic: float
    Itip: float
    J1: float
    EI2: float
    EI3: float
    GJ2: float
    b2: float
    Jc0: float
    Jc_sin2: float
    EI2v: float | None = None
    EI3v: float | None = None
    EA2: float = 1.121e7
    EA3: float = 4.076e6
    Icv: float = 0.00365
    Itipv: float = 2.93e-5
    J2: float = 0.0531
    J3: float = 0.0

    def __post_init__(self) -> None:
        for name in _POSITIVE + _VERTICAL_POSITIVE:
            check_positive(name, getattr(self, name))
        for name in _NONNEGATIVE + _VERTICAL_NONNEGATIVE:
            check_nonnegative(name, getattr(self, name))
        for name in ("EI2v", "EI3v"):
            if getattr(self, name) is not None:
                check_positive(name, getattr(self, name))
        check_finite("Jc_sin2", self.Jc_sin2)
        if self.Jc0 + self.Jc_sin2 < 0.0:
            raise ValueError(
                f"Jc_sin2 = {float(self.Jc_sin2)!r} is not allowed with Jc0 = {float(self.Jc0)!r}: "
                "Jc0 + Jc_sin2 must be >= 0 so that Jc(theta3) >= 0 at every elbow angle"
            )
        # store plain floats so that equality and hashing behave
        for f in dataclasses.fields(self):
            if getattr(self, f.name) is not None:
                object.__setattr__(self, f.name, float(getattr(self, f.name)))

    def Jc(self, theta3: float) -> float:
        """Elbow inertia about link 2's axis at elbow angle ``theta3`` [rad], in kg m^2.

        >>> p = ArmParameters.preset("paper")
        >>> p.Jc(0.0) == p.Jc0
        True
        """
        return self.Jc0 + self.Jc_sin2 * math.sin(theta3) ** 2

    def in_plane_rigidities(self) -> tuple[float, float]:
        """The in-plane flexural rigidities ``(EI2v, EI3v)`` [N m^2], ``None`` resolved to EI2, EI3.

        >>> ArmParameters.preset("paper").in_plane_rigidities()
        (24.4, 6.35)
        """
        return (self.EI2 if self.EI2v is None else self.EI2v, self.EI3 if self.EI3v is None else self.EI3v)

    def as_dict(self, *, vertical: bool = False) -> dict[str, Any]:
        """The fields as a plain ``{name: value}`` dict (SI units).

        Parameters
        ----------
        vertical : bool, optional
            Also the vertical subsystem's fields (:data:`VERTICAL_FIELDS`; ``EI2v``/``EI3v`` may be
            None). Default: the 15 horizontal fields only, as the FMUs and the presets file have them.

        Examples
        --------
        >>> sorted(ArmParameters.preset("paper").as_dict())[:3]
        ['EI2', 'EI3', 'GJ2']
        >>> len(ArmParameters.preset("paper").as_dict(vertical=True))
        23
        """
        return {name: getattr(self, name) for name in self.field_names(vertical=vertical)}

    @classmethod
    def field_names(cls, *, vertical: bool = False) -> tuple[str, ...]:
        """Names of the fields, in declaration order.

        Parameters
        ----------
        vertical : bool, optional
            Include the vertical subsystem's fields (default: the 15 horizontal ones).

        Examples
        --------
        >>> ArmParameters.field_names()[:4]
        ('L2', 'L3', 'rho2', 'rho3')
        >>> ArmParameters.field_names(vertical=True)[15:]
        ('EI2v', 'EI3v', 'EA2', 'EA3', 'Icv', 'Itipv', 'J2', 'J3')
        """
        return HORIZONTAL_FIELDS + VERTICAL_FIELDS if vertical else HORIZONTAL_FIELDS

    @classmethod
    def preset_names(cls) -> tuple[str, ...]:
        """Names accepted by :meth:`preset`.

        >>> ArmParameters.preset_names()
        ('paper', 'table1')
        """
        return tuple(sorted(_load_presets()["presets"]))

    @classmethod
    def preset(cls, name: str = "paper") -> "ArmParameters":
        """A named, documented parameter set.

        Parameters
        ----------
        name : {"paper", "table1"}
            ``"paper"``: Table 1 of the paper, links read as mass per length, b2 from a
            steel section, Jc0, Jc_sin2 and an effective J1 calibrated on Tables 2 and 4
            (see :mod:`modal.calibrate`). ``"table1"``: the same with Table 1's literal J1.

        Returns
        -------
        ArmParameters

        Raises
        ------
        ValueError
            For an unknown name.

        Examples
        --------
        >>> ArmParameters.preset("table1").J1
        0.00932
        """
        presets = _load_presets()["presets"]
        if name not in presets:
            raise ValueError(f"preset = {name!r} is unknown: it must be one of {sorted(presets)}")
        return cls(**presets[name])


@functools.lru_cache(maxsize=1)
def _load_presets() -> dict[str, Any]:
    text = resources.files(__package__).joinpath("data/presets.json").read_text(encoding="utf-8")
    return json.loads(text)


@functools.lru_cache(maxsize=1)
def _paper_tables_text() -> str:
    return resources.files(__package__).joinpath("data/paper_tables.json").read_text(encoding="utf-8")


def load_paper_tables() -> dict[str, Any]:
    """Table 1 and the published Tables 2-4 of the paper, as printed (a fresh dict).

    Returns
    -------
    dict
        Keys ``"table1"`` ... ``"table4"`` and ``"suspect_entries"``, read from the package's
        ``modal/data/paper_tables.json`` (the paper's Tables 1-4 transcribed as printed,
        misprints included; docs/model.md lists them).

    Examples
    --------
    >>> load_paper_tables()["table2"]["rows"][0]
    [1.7089, 5.0604, 16.9262]
    """
    return json.loads(_paper_tables_text())


def table1_parameters(*, Jc0: float = 0.0, Jc_sin2: float = 0.0, J1: float | None = None) -> ArmParameters:
    """Table 1 read as docs/model.md says, with the quantities it does not give supplied.

    Link "masses" are read as mass per length. b2 is that of a solid steel section with
    the given GJ2: ``b2 = STEEL_DENSITY * GJ2 / STEEL_SHEAR_MODULUS`` (about 1.69e-6 kg m).

    Parameters
    ----------
    Jc0, Jc_sin2 : float
        Elbow inertia about link 2's axis, ``Jc(theta3) = Jc0 + Jc_sin2 sin^2(theta3)``.
    J1 : float, optional
        Joint-1 inertia; Table 1's 0.00932 kg m^2 when omitted.

    Returns
    -------
    ArmParameters

    Examples
    --------
    >>> round(table1_parameters().b2, 9)
    1.691e-06
    """
    t1 = load_paper_tables()["table1"]
    v = {k: t1[k]["value"] for k in t1}
    return ArmParameters(
        L2=v["L2"], L3=v["L3"], rho2=v["m2"], rho3=v["m3"], Mc=v["Mc"], Mtip=v["Mtip"],
        Ic=v["Ic"], Itip=v["Itip"], J1=v["J1"] if J1 is None else J1,
        EI2=v["EI2"], EI3=v["EI3"], GJ2=v["GJ2"],
        b2=STEEL_DENSITY * v["GJ2"] / STEEL_SHEAR_MODULUS,
        Jc0=Jc0, Jc_sin2=Jc_sin2,
    )
