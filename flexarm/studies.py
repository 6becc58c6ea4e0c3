"""Design studies at cluster scale on Dask: Monte-Carlo over uncertain arm parameters, and chunked workspace maps.

A study is split into chunks (a block of Monte-Carlo samples, or a block of theta2 rows of a map),
each a pure function of the study's description and the chunk's index, a few seconds of work. The
chunks run on ``dask.distributed`` (a :class:`~distributed.LocalCluster` on this machine by default,
or any scheduler by its address) or serially in this process; the client writes each chunk's
result as it arrives (``chunks/NNNNN.npz`` under the output folder, atomically), so a rerun skips
the chunks already written, and a worker that dies has its tasks recomputed by the scheduler.

Monte-Carlo samples are drawn by inverse transform from one counter-based stream per parameter
(PCG64 keyed by the seed and the parameter's name, advanced to the sample's index; one 64-bit draw
per sample and parameter), so sample i is the same whatever the chunking, the worker count or the
order the chunks run in; the statistics are computed from the assembled arrays in sample order,
so a distributed run gives bit for bit what a serial run gives.

Outputs of a Monte-Carlo sample: the natural frequencies (:func:`modal.solve_modes`) and,
optionally, the peak tip deflections of a cycloidal joint-1 slew simulated by the
FlexArmHorizontal FMU through fmpy (:class:`Manoeuvre`).

``dask`` is imported only when a study runs on it; the sampling, the serial runner and the
assembly need numpy, scipy and :mod:`modal` only (the FMU outputs also :mod:`fmu` and fmpy).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import sys
import time
import uuid
from pathlib import Path

import numpy as np

__all__ = [
    "Normal",
    "Uniform",
    "LogNormal",
    "parse_distribution",
    "SAMPLED_PARAMETERS",
    "Manoeuvre",
    "MonteCarloStudy",
    "MapStudy",
    "sample_parameters",
    "statistics",
    "MonteCarloResult",
    "MapResult",
    "run_montecarlo",
    "run_map",
    "add_arguments",
    "run",
]

FORMAT = "flexarm-study-1"
#: Parameters a Monte-Carlo study can draw: the horizontal ArmParameters fields and the servo gain K1.
SAMPLED_PARAMETERS = ("L2", "L3", "rho2", "rho3", "Mc", "Mtip", "Ic", "Itip", "J1", "EI2", "EI3", "GJ2", "b2",
                      "Jc0", "Jc_sin2", "K1")
_POSITIVE = ("L2", "L3", "rho2", "rho3", "EI2", "EI3", "GJ2")
# the unit interval of the inverse transform: 52-bit midpoints, u in [2^-53, 1 - 2^-53]
_U_LO = 0.5 * 2.0**-52
_U_HI = 1.0 - 0.5 * 2.0**-52


def _finite(name: str, value: object) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise TypeError(f"{name} = {value!r} is not a number") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} = {v!r} is not allowed: it must be finite")
    return v


# ------------------------------------------------------------------ distributions
@dataclasses.dataclass(frozen=True)
class Normal:
    """Normal distribution N(mean, std^2); std > 0.

    Examples
    --------
    >>> d = Normal(24.4, 1.0)
    >>> float(d.ppf(np.array([0.5]))[0])
    24.4
    >>> Normal(1.0, 0.0)
    Traceback (most recent call last):
    ...
    ValueError: Normal std = 0.0 is out of range: it must be finite and > 0
    """

    mean: float
    std: float

    def __post_init__(self):
        object.__setattr__(self, "mean", _finite("Normal mean", self.mean))
        s = _finite("Normal std", self.std)
        if not s > 0.0:
            raise ValueError(f"Normal std = {s!r} is out of range: it must be finite and > 0")
        object.__setattr__(self, "std", s)

    def ppf(self, u: np.ndarray) -> np.ndarray:
        """Inverse cumulative distribution at ``u`` in (0, 1)."""
        from scipy.special import ndtri

        return self.mean + self.std * ndtri(u)

    def as_dict(self) -> dict:
        return {"kind": "normal", "mean": self.mean, "std": self.std}

    def __str__(self) -> str:
        return f"normal(mean {self.mean:g}, std {self.std:g})"


@dataclasses.dataclass(frozen=True)
class Uniform:
    """Uniform distribution on [low, high]; high > low.

    Examples
    --------
    >>> float(Uniform(1.0, 3.0).ppf(np.array([0.25]))[0])
    1.5
    """

    low: float
    high: float

    def __post_init__(self):
        lo, hi = _finite("Uniform low", self.low), _finite("Uniform high", self.high)
        if not hi > lo:
            raise ValueError(f"Uniform low = {lo!r}, high = {hi!r}: high must be greater than low")
        object.__setattr__(self, "low", lo)
        object.__setattr__(self, "high", hi)

    def ppf(self, u: np.ndarray) -> np.ndarray:
        """Inverse cumulative distribution at ``u`` in (0, 1)."""
        return self.low + (self.high - self.low) * u

    def as_dict(self) -> dict:
        return {"kind": "uniform", "low": self.low, "high": self.high}

    def __str__(self) -> str:
        return f"uniform({self.low:g} .. {self.high:g})"


@dataclasses.dataclass(frozen=True)
class LogNormal:
    """Log-normal distribution: ``median * exp(sigma * z)``, z standard normal; median > 0, sigma > 0.

    Examples
    --------
    >>> float(LogNormal(100.0, 0.1).ppf(np.array([0.5]))[0])
    100.0
    """

    median: float
    sigma: float

    def __post_init__(self):
        m, s = _finite("LogNormal median", self.median), _finite("LogNormal sigma", self.sigma)
        if not m > 0.0:
            raise ValueError(f"LogNormal median = {m!r} is out of range: it must be finite and > 0")
        if not s > 0.0:
            raise ValueError(f"LogNormal sigma = {s!r} is out of range: it must be finite and > 0")
        object.__setattr__(self, "median", m)
        object.__setattr__(self, "sigma", s)

    def ppf(self, u: np.ndarray) -> np.ndarray:
        """Inverse cumulative distribution at ``u`` in (0, 1)."""
        from scipy.special import ndtri

        return self.median * np.exp(self.sigma * ndtri(u))

    def as_dict(self) -> dict:
        return {"kind": "lognormal", "median": self.median, "sigma": self.sigma}

    def __str__(self) -> str:
        return f"lognormal(median {self.median:g}, sigma {self.sigma:g})"


_KINDS = {"normal": (Normal, ("mean", "std")), "uniform": (Uniform, ("low", "high")),
          "lognormal": (LogNormal, ("median", "sigma"))}


def _support(dist) -> tuple[float, float]:
    """The smallest and largest value the sampler can produce (u at its two extremes)."""
    v = dist.ppf(np.array([_U_LO, _U_HI]))
    return float(v[0]), float(v[1])


def _distribution_from_dict(d: dict):
    kind = d.get("kind")
    if kind not in _KINDS:
        raise ValueError(f"distribution kind = {kind!r} is not allowed: it must be one of {', '.join(_KINDS)}")
    cls, fields = _KINDS[kind]
    return cls(*(d[f] for f in fields))


def parse_distribution(text: str):
    """A distribution from ``KIND:A,B`` (``normal:MEAN,STD``, ``uniform:LOW,HIGH``, ``lognormal:MEDIAN,SIGMA``).

    Parameters
    ----------
    text : str

    Returns
    -------
    Normal or Uniform or LogNormal

    Raises
    ------
    ValueError
        For an unknown kind, a wrong number of values or values out of range.

    Examples
    --------
    >>> parse_distribution("normal:24.4,1.2")
    Normal(mean=24.4, std=1.2)
    >>> parse_distribution("gamma:1,2")
    Traceback (most recent call last):
    ...
    ValueError: distribution 'gamma:1,2' is not allowed: its kind must be one of normal, uniform, lognormal (as normal:MEAN,STD, uniform:LOW,HIGH, lognormal:MEDIAN,SIGMA)
    """
    forms = ", ".join(f"{k}:{','.join(f.upper() for f in v[1])}" for k, v in _KINDS.items())
    kind, _, rest = str(text).partition(":")
    kind = kind.strip().lower()
    if kind not in _KINDS:
        raise ValueError(f"distribution {text!r} is not allowed: its kind must be one of {', '.join(_KINDS)} "
                         f"(as {forms})")
    cls, fields = _KINDS[kind]
    parts = [p for p in rest.split(",") if p.strip()]
    if len(parts) != len(fields):
        raise ValueError(f"distribution {text!r} is not allowed: {kind} takes {len(fields)} values "
                         f"({kind}:{','.join(f.upper() for f in fields)})")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise ValueError(f"distribution {text!r} is not allowed: its values must be numbers") from None
    return cls(*values)


def _name_key(name: str) -> int:
    return int.from_bytes(hashlib.sha256(name.encode()).digest()[:4], "little")


def _uniforms(seed: int, name: str, start: int, stop: int) -> np.ndarray:
    """u of samples start..stop-1 of parameter ``name``: one PCG64 draw each, the stream advanced to ``start``."""
    bg = np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(_name_key(name),)))
    bg.advance(start)
    raw = bg.random_raw(stop - start)
    return ((raw >> np.uint64(12)).astype(np.float64) + 0.5) * 2.0**-52


# ------------------------------------------------------------------ study descriptions
@dataclasses.dataclass(frozen=True)
class Manoeuvre:
    """A cycloidal joint-1 slew simulated by the FlexArmHorizontal FMU for each sample.

    theta1 (the prescribed angle, or the servo's reference with the pinned joint) is given to the
    FMU as samples at every communication point (``joint1_motion = 0``); the run lasts
    ``duration + settle``; the outputs are the peaks of ``|tip_deflection|`` (relative to the
    rigid arm at theta1: the tracking error) and ``|tip_deflection_elastic|``.

    Parameters
    ----------
    amplitude : float
        Slew angle [rad], finite and nonzero.
    duration : float
        Slew time [s], > 0.
    settle : float
        Time simulated after the slew [s], >= 0.
    dt : float
        Communication step [s], in (0, duration / 10].
    damping_ratio : float
        Modal damping of the FMU, 0..10.
    n_modes : int
        Modes in the FMU, 3..30.

    Examples
    --------
    >>> Manoeuvre(amplitude=0.5, duration=0.5).n_steps
    1000
    >>> Manoeuvre(amplitude=0.5, duration=-1.0)
    Traceback (most recent call last):
    ...
    ValueError: Manoeuvre duration = -1.0 s is out of range: it must be finite and > 0
    """

    amplitude: float = 0.5
    duration: float = 0.5
    settle: float = 0.5
    dt: float = 1e-3
    damping_ratio: float = 0.02
    n_modes: int = 6

    def __post_init__(self):
        a = _finite("Manoeuvre amplitude", self.amplitude)
        if a == 0.0:
            raise ValueError("Manoeuvre amplitude = 0.0 rad is not allowed: it must be finite and nonzero")
        T = _finite("Manoeuvre duration", self.duration)
        if not T > 0.0:
            raise ValueError(f"Manoeuvre duration = {T!r} s is out of range: it must be finite and > 0")
        s = _finite("Manoeuvre settle", self.settle)
        if s < 0.0:
            raise ValueError(f"Manoeuvre settle = {s!r} s is out of range: it must be finite and >= 0")
        dt = _finite("Manoeuvre dt", self.dt)
        if not (0.0 < dt <= T / 10):
            raise ValueError(f"Manoeuvre dt = {dt!r} s is out of range: it must lie in (0, duration / 10 = {T / 10:g}]")
        z = _finite("Manoeuvre damping_ratio", self.damping_ratio)
        if not 0.0 <= z <= 10.0:
            raise ValueError(f"Manoeuvre damping_ratio = {z!r} is out of range: it must lie in [0, 10]")
        if isinstance(self.n_modes, bool) or int(self.n_modes) != self.n_modes or not 3 <= int(self.n_modes) <= 30:
            raise ValueError(f"Manoeuvre n_modes = {self.n_modes!r} is out of range: it must be an integer in [3, 30]")
        for k, v in (("amplitude", a), ("duration", T), ("settle", s), ("dt", dt), ("damping_ratio", z)):
            object.__setattr__(self, k, v)
        object.__setattr__(self, "n_modes", int(self.n_modes))

    @property
    def n_steps(self) -> int:
        """Communication steps of one run."""
        return int(round((self.duration + self.settle) / self.dt))


def _check_joint(joint: str, K1) -> None:
    if joint not in ("pinned", "clamped"):
        raise ValueError(f"joint = {joint!r} is not allowed: it must be 'pinned' or 'clamped'")
    if joint == "pinned":
        k = _finite("K1", K1)
        if k < 0.0:
            raise ValueError(f"K1 = {k!r} N m/rad is out of range: it must be finite and >= 0")


def _check_angles(theta2: float, theta3: float, joint: str) -> None:
    from modal import SIN_THETA2_MIN

    if not 0.0 <= theta2 <= math.pi:
        raise ValueError(f"theta2 = {theta2!r} rad is out of range: it must lie in [0, pi]")
    if not -math.pi <= theta3 <= math.pi:
        raise ValueError(f"theta3 = {theta3!r} rad is out of range: it must lie in [-pi, pi]")
    if joint == "pinned" and math.sin(theta2) < SIN_THETA2_MIN:
        raise ValueError(f"theta2 = {theta2!r} rad is not allowed with the pinned-spring joint: "
                         f"sin(theta2) must be >= {SIN_THETA2_MIN}")


@dataclasses.dataclass(frozen=True)
class MonteCarloStudy:
    """A Monte-Carlo study: arm parameters drawn from distributions, frequencies and FMU peaks per sample.

    Parameters
    ----------
    distributions : dict
        ``{name: Normal | Uniform | LogNormal}``, names from :data:`SAMPLED_PARAMETERS` (K1 with the
        pinned joint only). Every value the sampler can produce (u from 2^-53 to 1 - 2^-53, i.e.
        +-8.2 standard deviations of a normal) must lie in the parameter's admissible range.
    n_samples : int
        1..10^9.
    seed : int
        >= 0.
    preset : str
        The ArmParameters preset the other fields come from.
    joint : {"pinned", "clamped"}
    K1 : float
        Servo gain [N m/rad] when not drawn (pinned joint).
    root_twist, torsion : bool
    theta2, theta3 : float
        Configuration [rad].
    n_modes : int
        Frequencies per sample, 1..30.
    manoeuvre : Manoeuvre or None
        With a manoeuvre, each sample also runs the FMU.
    chunk_size : int or None
        Samples per chunk (default: 400 without a manoeuvre, 20 with one: about a second or two each).

    Raises
    ------
    ValueError, TypeError
        For an unknown parameter, a distribution reaching outside the parameter's range, or a bad option.

    Examples
    --------
    >>> s = MonteCarloStudy({"EI2": Normal(24.4, 1.0)}, n_samples=1000, seed=1)
    >>> s.n_chunks, s.parameter_names
    (3, ('EI2',))
    >>> MonteCarloStudy({"EI2": Normal(24.4, 5.0)}, n_samples=10)
    Traceback (most recent call last):
    ...
    ValueError: EI2 ~ normal(mean 24.4, std 5) is not allowed: the sampler reaches 24.4 - 8.21 std = -16.65 but EI2 must be > 0 (use a lognormal, a uniform or a smaller std)
    """

    distributions: dict
    n_samples: int
    seed: int = 0
    preset: str = "paper"
    joint: str = "pinned"
    K1: float = 100.0
    root_twist: bool = False
    torsion: bool = True
    theta2: float = math.pi / 2
    theta3: float = math.pi / 6
    n_modes: int = 3
    manoeuvre: Manoeuvre | None = None
    chunk_size: int | None = None

    def __post_init__(self):
        from modal import ArmParameters

        if not isinstance(self.distributions, dict) or not self.distributions:
            raise TypeError(f"distributions = {self.distributions!r} is not allowed: it must be a non-empty dict "
                            "{name: Normal | Uniform | LogNormal}")
        dists = {}
        for name in sorted(self.distributions):
            d = self.distributions[name]
            if name not in SAMPLED_PARAMETERS:
                raise ValueError(f"parameter {name!r} is not allowed: it must be one of {', '.join(SAMPLED_PARAMETERS)}")
            if isinstance(d, dict):
                d = _distribution_from_dict(d)
            elif isinstance(d, str):
                d = parse_distribution(d)
            if not isinstance(d, (Normal, Uniform, LogNormal)):
                raise TypeError(f"the distribution of {name} is {d!r}: it must be a Normal, Uniform or LogNormal")
            dists[name] = d
        object.__setattr__(self, "distributions", dists)
        for k, lo, hi in (("n_samples", 1, 10**9), ("seed", 0, 2**63 - 1), ("n_modes", 1, 30)):
            v = getattr(self, k)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not lo <= v <= hi:
                raise ValueError(f"{k} = {v!r} is out of range: it must be an integer in [{lo}, {hi}]")
            object.__setattr__(self, k, int(v))
        if self.preset not in ArmParameters.preset_names():
            raise ValueError(f"preset = {self.preset!r} is not allowed: it must be one of "
                             f"{', '.join(ArmParameters.preset_names())}")
        _check_joint(self.joint, self.K1)
        object.__setattr__(self, "K1", float(self.K1))
        for k in ("root_twist", "torsion"):
            if not isinstance(getattr(self, k), (bool, np.bool_)):
                raise TypeError(f"{k} = {getattr(self, k)!r} is not allowed: it must be True or False")
            object.__setattr__(self, k, bool(getattr(self, k)))
        if self.joint == "clamped" and ("K1" in dists or self.root_twist):
            raise ValueError("K1 and root_twist apply to the pinned-spring joint only: with joint = 'clamped' "
                             "do not draw K1 or set root_twist")
        t2, t3 = _finite("theta2", self.theta2), _finite("theta3", self.theta3)
        _check_angles(t2, t3, self.joint)
        object.__setattr__(self, "theta2", t2)
        object.__setattr__(self, "theta3", t3)
        if self.manoeuvre is not None and not isinstance(self.manoeuvre, Manoeuvre):
            m = self.manoeuvre
            if not isinstance(m, dict):
                raise TypeError(f"manoeuvre = {m!r} is not allowed: it must be a Manoeuvre or None")
            object.__setattr__(self, "manoeuvre", Manoeuvre(**m))
        cs = self.chunk_size
        if cs is None:
            cs = 20 if self.manoeuvre is not None else 400
        if isinstance(cs, bool) or not isinstance(cs, (int, np.integer)) or not 1 <= cs <= 10**7:
            raise ValueError(f"chunk_size = {cs!r} is out of range: it must be an integer in [1, 10000000]")
        object.__setattr__(self, "chunk_size", int(cs))
        self._check_supports()

    def _check_supports(self) -> None:
        nominal = self.nominal_parameters()
        lows = {}
        for name, d in self.distributions.items():
            lo, _ = _support(d)
            lows[name] = lo
            if name == "Jc_sin2":
                continue
            rule, bad = ("> 0", not lo > 0.0) if name in _POSITIVE else (">= 0", lo < 0.0)
            if bad:
                how = f"{d.mean:g} - 8.21 std = {lo:.4g}" if isinstance(d, Normal) else f"{lo:.4g}"
                raise ValueError(f"{name} ~ {d} is not allowed: the sampler reaches {how} but {name} must be {rule} "
                                 "(use a lognormal, a uniform or a smaller std)")
        if "Jc0" in lows or "Jc_sin2" in lows:
            jc0, js = lows.get("Jc0", nominal.Jc0), lows.get("Jc_sin2", nominal.Jc_sin2)
            if jc0 + js < 0.0:
                raise ValueError(f"Jc0 and Jc_sin2 as drawn are not allowed: the sampler reaches Jc0 = {jc0:.4g} with "
                                 f"Jc_sin2 = {js:.4g}, but Jc0 + Jc_sin2 must be >= 0 (Jc(theta3) >= 0)")

    # ---------------------------------------------------------------- derived
    @property
    def parameter_names(self) -> tuple:
        """The drawn parameters, sorted by name (the columns of the samples)."""
        return tuple(self.distributions)

    @property
    def n_chunks(self) -> int:
        return -(-self.n_samples // self.chunk_size)

    def chunk_range(self, k: int) -> tuple[int, int]:
        """Samples ``[start, stop)`` of chunk ``k``."""
        return k * self.chunk_size, min(self.n_samples, (k + 1) * self.chunk_size)

    def nominal_parameters(self):
        from modal import ArmParameters

        return ArmParameters.preset(self.preset)

    def as_dict(self) -> dict:
        """A JSON-able description (what the manifest records and the hash covers)."""
        return {"kind": "montecarlo", "distributions": {k: d.as_dict() for k, d in self.distributions.items()},
                "n_samples": self.n_samples, "seed": self.seed, "preset": self.preset, "joint": self.joint,
                "K1": self.K1, "root_twist": self.root_twist, "torsion": self.torsion, "theta2": self.theta2,
                "theta3": self.theta3, "n_modes": self.n_modes,
                "manoeuvre": None if self.manoeuvre is None else dataclasses.asdict(self.manoeuvre),
                "chunk_size": self.chunk_size}

    @classmethod
    def from_dict(cls, d: dict) -> "MonteCarloStudy":
        d = {k: v for k, v in d.items() if k != "kind"}
        d["distributions"] = {k: _distribution_from_dict(v) for k, v in d["distributions"].items()}
        return cls(**d)


@dataclasses.dataclass(frozen=True)
class MapStudy:
    """A theta2 x theta3 workspace map (:func:`modal.maps.workspace_map`) solved in blocks of theta2 rows.

    Each chunk solves and tracks ``rows_per_chunk`` full theta3 rows; the rows are tied together
    along theta2 at the first theta3 when the map is assembled, as :func:`~modal.maps.workspace_map`
    ties them, so the assembled map has the same roots (to the solver's polishing tolerance) and
    the same tracking as one call over the whole grid.

    Parameters
    ----------
    theta2, theta3 : array_like
        Grid angles [rad], each 1-D and strictly increasing.
    preset, joint, K1, root_twist, torsion
        As :class:`MonteCarloStudy`.
    n_modes, guard : int
        Tracked modes (1..40) and guard modes above them (0..20).
    rows_per_chunk : int or None
        theta2 rows per chunk (default: about 2000 configurations per chunk).

    Examples
    --------
    >>> s = MapStudy(np.radians([60.0, 90.0, 120.0]), np.radians(np.linspace(0, 180, 181)), rows_per_chunk=2)
    >>> s.n_chunks, s.chunk_range(1)
    (2, (2, 3))
    """

    theta2: tuple
    theta3: tuple
    preset: str = "paper"
    joint: str = "pinned"
    K1: float = 100.0
    root_twist: bool = False
    torsion: bool = True
    n_modes: int = 4
    guard: int = 2
    rows_per_chunk: int | None = None

    def __post_init__(self):
        from modal import ArmParameters

        for name in ("theta2", "theta3"):
            t = np.atleast_1d(np.asarray(getattr(self, name), dtype=float))
            if t.ndim != 1 or t.size == 0 or not np.all(np.isfinite(t)):
                raise ValueError(f"{name} has shape {t.shape}: it must be a non-empty 1-D grid of finite angles [rad]")
            if t.size > 1 and not np.all(np.diff(t) > 0):
                raise ValueError(f"{name} must be strictly increasing")
            object.__setattr__(self, name, tuple(float(v) for v in t))
        if self.preset not in ArmParameters.preset_names():
            raise ValueError(f"preset = {self.preset!r} is not allowed: it must be one of "
                             f"{', '.join(ArmParameters.preset_names())}")
        _check_joint(self.joint, self.K1)
        object.__setattr__(self, "K1", float(self.K1))
        if self.joint == "clamped" and self.root_twist:
            raise ValueError("root_twist applies to the pinned-spring joint only")
        for t2 in (self.theta2[0], self.theta2[-1]):
            _check_angles(t2, self.theta3[0], self.joint)
        for t2 in self.theta2:
            _check_angles(t2, self.theta3[-1], self.joint)
        for k, lo, hi in (("n_modes", 1, 40), ("guard", 0, 20)):
            v = getattr(self, k)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not lo <= v <= hi:
                raise ValueError(f"{k} = {v!r} is out of range: it must be an integer in [{lo}, {hi}]")
            object.__setattr__(self, k, int(v))
        r = self.rows_per_chunk
        if r is None:
            r = max(1, round(2000 / len(self.theta3)))
        if isinstance(r, bool) or not isinstance(r, (int, np.integer)) or r < 1:
            raise ValueError(f"rows_per_chunk = {r!r} is out of range: it must be an integer >= 1")
        object.__setattr__(self, "rows_per_chunk", int(min(r, len(self.theta2))))

    @property
    def n_chunks(self) -> int:
        return -(-len(self.theta2) // self.rows_per_chunk)

    def chunk_range(self, k: int) -> tuple[int, int]:
        """theta2 rows ``[start, stop)`` of chunk ``k``."""
        return k * self.rows_per_chunk, min(len(self.theta2), (k + 1) * self.rows_per_chunk)

    def joint_model(self):
        from modal import Clamped, PinnedSpring

        return Clamped() if self.joint == "clamped" else PinnedSpring(K1=self.K1, root_twist=self.root_twist)

    def as_dict(self) -> dict:
        return {"kind": "map", "theta2": list(self.theta2), "theta3": list(self.theta3), "preset": self.preset,
                "joint": self.joint, "K1": self.K1, "root_twist": self.root_twist, "torsion": self.torsion,
                "n_modes": self.n_modes, "guard": self.guard, "rows_per_chunk": self.rows_per_chunk}

    @classmethod
    def from_dict(cls, d: dict) -> "MapStudy":
        return cls(**{k: v for k, v in d.items() if k != "kind"})


def _hash(d: dict) -> str:
    return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()[:16]


# ------------------------------------------------------------------ sampling and the chunk functions
def sample_parameters(study: MonteCarloStudy, start: int = 0, stop: int | None = None) -> np.ndarray:
    """Samples ``start..stop-1`` of every drawn parameter, shape (stop - start, n_parameters).

    Sample i depends only on the seed, the parameter's name and i (not on the chunking).

    Parameters
    ----------
    study : MonteCarloStudy
    start, stop : int, optional
        Sample range (default: all).

    Returns
    -------
    numpy.ndarray
        Columns in :attr:`MonteCarloStudy.parameter_names` order.

    Raises
    ------
    ValueError
        For a range outside ``[0, n_samples]``.

    Examples
    --------
    >>> s = MonteCarloStudy({"EI2": Normal(24.4, 1.0), "Mtip": Uniform(0.1, 0.2)}, n_samples=100, seed=7)
    >>> bool(np.array_equal(sample_parameters(s, 40, 60), sample_parameters(s)[40:60]))
    True
    """
    stop = study.n_samples if stop is None else int(stop)
    start = int(start)
    if not 0 <= start <= stop <= study.n_samples:
        raise ValueError(f"start = {start}, stop = {stop}: they must satisfy 0 <= start <= stop <= "
                         f"n_samples = {study.n_samples}")
    cols = [study.distributions[n].ppf(_uniforms(study.seed, n, start, stop)) for n in study.parameter_names]
    return np.stack(cols, axis=1) if cols else np.zeros((stop - start, 0))


def _sample_model(study: MonteCarloStudy, nominal, row: np.ndarray):
    from modal import Clamped, PinnedSpring

    values = {} if row is None else dict(zip(study.parameter_names, (float(v) for v in row)))
    K1 = values.pop("K1", study.K1)
    params = dataclasses.replace(nominal, **values)
    joint = Clamped() if study.joint == "clamped" else PinnedSpring(K1=K1, root_twist=study.root_twist)
    return params, joint, K1


_FMU_DIRS: dict = {}


def _fmu_dir(blob: bytes) -> str:
    """This process's extracted copy of the FMU given as bytes (written and extracted once per process)."""
    import atexit
    import shutil
    import tempfile

    sha = hashlib.sha256(blob).hexdigest()
    d = _FMU_DIRS.get(sha)
    if d is None:
        from fmpy import extract

        tmp = tempfile.mkdtemp(prefix="flexarm_study_fmu_")
        atexit.register(shutil.rmtree, tmp, True)
        path = os.path.join(tmp, "model.fmu")
        with open(path, "wb") as fh:
            fh.write(blob)
        d = _FMU_DIRS[sha] = extract(path, os.path.join(tmp, "x"))
    return d


def _run_manoeuvre(unzipdir: str, study: MonteCarloStudy, params, K1: float) -> tuple[float, float]:
    """Peak |tip_deflection| and |tip_deflection_elastic| of the slew, one FMU instance."""
    from fmu.driver import Slave
    from modal.loads import cycloidal_slew

    m = study.manoeuvre
    start = {name: getattr(params, name) for name in ("L2", "L3", "rho2", "rho3", "Mc", "Mtip", "Ic", "Itip", "J1",
                                                      "EI2", "EI3", "GJ2", "b2", "Jc0", "Jc_sin2")}
    start.update(joint=0 if study.joint == "clamped" else 1, n_modes=m.n_modes, damping_ratio=m.damping_ratio,
                 torsion=study.torsion, theta1=0.0, theta2=study.theta2, theta3=study.theta3, joint1_motion=0)
    if study.joint == "pinned":
        start.update(K1=K1, root_twist=study.root_twist)
    t = np.arange(m.n_steps + 1) * m.dt
    theta1 = cycloidal_slew(t, amplitude=m.amplitude, duration=m.duration)[0]
    with Slave(unzipdir, start_values=start, unzipdir=unzipdir) as s:
        bad = [c for c, st in s.init_statuses if st != 0] + s.errors()
        if bad:
            raise RuntimeError(f"the FMU refused the sample's start values: {bad}; messages: {s.errors()}")
        f = s.fmu
        vin = [s.vr("theta1")]
        vout = [s.vr("tip_deflection"), s.vr("tip_deflection_elastic")]
        peak = np.abs(np.asarray(f.getReal(vout)))
        for k in range(m.n_steps):
            f.setReal(vin, [float(theta1[k])])  # as fmpy's simulate_fmu: the sample at the step's start
            f.doStep(currentCommunicationPoint=float(t[k]), communicationStepSize=float(t[k + 1] - t[k]))
            peak = np.maximum(peak, np.abs(np.asarray(f.getReal(vout))))
    return float(peak[0]), float(peak[1])


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return f"local-{os.getpid()}"


def montecarlo_chunk(study_dict: dict, k: int, fmu_blob: bytes | None = None) -> dict:
    """Chunk ``k`` of a Monte-Carlo study (a pure function of its arguments; what each task runs).

    Returns
    -------
    dict
        ``index`` (sample numbers), ``samples``, ``frequencies_hz`` and, with a manoeuvre,
        ``peak_tip_deflection`` and ``peak_tip_deflection_elastic``.
    """
    from modal import solve_modes

    study = MonteCarloStudy.from_dict(study_dict)
    start, stop = study.chunk_range(k)
    X = sample_parameters(study, start, stop)
    nominal = study.nominal_parameters()
    f = np.empty((stop - start, study.n_modes))
    peaks = np.full((stop - start, 2), np.nan)
    unzipdir = None
    if study.manoeuvre is not None:
        if fmu_blob is None:
            raise ValueError("this study has a manoeuvre: the chunk needs the FMU (fmu_blob)")
        unzipdir = _fmu_dir(fmu_blob)
    # the nominal arm's roots seed every sample's brackets (confirmed by the count, else it is isolated
    # cold): the same guess in every chunk, so a sample's frequencies depend on its parameters only
    guess = solve_modes(nominal, theta2=study.theta2, theta3=study.theta3, joint=_sample_model(study, nominal, None)[1],
                        n_modes=study.n_modes, torsion=study.torsion).omega
    for i, row in enumerate(X):
        try:
            params, joint, K1 = _sample_model(study, nominal, row)
            f[i] = solve_modes(params, theta2=study.theta2, theta3=study.theta3, joint=joint, n_modes=study.n_modes,
                               torsion=study.torsion, guess=guess).frequencies_hz
            if unzipdir is not None:
                peaks[i] = _run_manoeuvre(unzipdir, study, params, K1)
        except (ValueError, RuntimeError) as exc:
            values = ", ".join(f"{n} = {v!r}" for n, v in zip(study.parameter_names, row.tolist()))
            raise RuntimeError(f"sample {start + i} ({values}) failed: {exc}") from exc
    out = {"index": np.arange(start, stop), "samples": X, "frequencies_hz": f}
    if unzipdir is not None:
        out["peak_tip_deflection"] = peaks[:, 0]
        out["peak_tip_deflection_elastic"] = peaks[:, 1]
    out["worker"] = np.array(_worker_name())
    return out


def map_chunk(study_dict: dict, k: int) -> dict:
    """Chunk ``k`` of a map study: :func:`modal.maps.workspace_map` over its theta2 rows (pure)."""
    from modal.maps import workspace_map

    study = MapStudy.from_dict(study_dict)
    a, b = study.chunk_range(k)
    wm = workspace_map(_preset(study.preset), np.asarray(study.theta2[a:b]), np.asarray(study.theta3), joint=study.joint_model(),
                       n_modes=study.n_modes, torsion=study.torsion, guard=study.guard)
    return {"rows": np.arange(a, b), "frequencies_hz": wm.frequencies_hz, "order": wm.order,
            "mac_theta3": wm.mac_theta3, "sorted_mac_theta3": wm.sorted_mac_theta3,
            "fallback": np.int64(wm.fallback), "worker": np.array(_worker_name())}


def _preset(name: str):
    from modal import ArmParameters

    return ArmParameters.preset(name)


# ------------------------------------------------------------------ the runner
class _TextProgress:
    """A progress line: tqdm's bar when tqdm is installed, else plain text (redrawn on a terminal, every 10 % otherwise)."""

    def __init__(self, label: str, total: int, done: int, *, stream=None):
        self.label, self.total, self.done = label, total, done
        self.stream = sys.stderr if stream is None else stream
        self.t0 = time.perf_counter()
        self.start_done = done
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._last = -1
        try:
            from tqdm import tqdm
        except ImportError:
            self.bar = None
        else:
            self.bar = tqdm(total=total, initial=done, desc=label, unit="chunk", file=self.stream)
        self._draw()

    def update(self) -> None:
        self.done += 1
        if self.bar is not None:
            self.bar.update(1)
        else:
            self._draw()

    def _draw(self) -> None:
        if self.bar is not None:
            return
        pct = int(100 * self.done / max(self.total, 1))
        if not self.tty and pct // 10 == self._last // 10 and self.done < self.total:
            return
        self._last = pct
        el = time.perf_counter() - self.t0
        new = self.done - self.start_done
        eta = f", ~{el / new * (self.total - self.done):.0f} s left" if new and self.done < self.total else ""
        text = f"[{self.label}] {self.done}/{self.total} chunks ({pct} %), {el:.1f} s{eta}"
        print(("\r" + text) if self.tty else text, end="" if self.tty else "\n", file=self.stream, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        elif self.tty:
            print(file=self.stream, flush=True)


def _atomic_savez(path: Path, arrays: dict) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp")
    with open(tmp, "wb") as fh:
        np.savez(fh, **arrays)
    os.replace(tmp, path)


def _atomic_json(path: Path, data: dict) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp")
    tmp.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")
    os.replace(tmp, path)


def _chunk_path(out: Path, k: int) -> Path:
    return out / "chunks" / f"{k:05d}.npz"


def _chunk_ok(path: Path, study_hash: str, k: int) -> bool:
    try:
        with np.load(path) as z:
            return str(z["study_hash"]) == study_hash and int(z["chunk"]) == k
    except (OSError, ValueError, KeyError, EOFError):
        return False


def _prepare(out, study, *, overwrite: bool, extra: dict) -> tuple[Path, dict]:
    out = Path(out)
    (out / "chunks").mkdir(parents=True, exist_ok=True)
    desc = study.as_dict()
    h = _hash(desc)
    mpath = out / "manifest.json"
    if mpath.exists():
        try:
            old = json.loads(mpath.read_text())
        except (OSError, ValueError):
            old = {}
        if old.get("study_hash") != h or old.get("fmu_sha256") != extra.get("fmu_sha256"):
            if not overwrite:
                what = "study" if old.get("study_hash") != h else "FMU"
                raise ValueError(f"out = {str(out)!r} holds a different {what} (study hash {old.get('study_hash')}, "
                                 f"this one {h}): give another output folder, or overwrite=True "
                                 "(--overwrite) to discard its chunks")
            for p in (out / "chunks").glob("*.npz"):
                p.unlink()
    manifest = {"format": FORMAT, "kind": desc["kind"], "study": desc, "study_hash": h, "n_chunks": study.n_chunks,
                "chunk_files": "chunks/NNNNN.npz (one per chunk, written as it completes)", "status": "running",
                "started": time.strftime("%Y-%m-%dT%H:%M:%S"), **extra}
    _atomic_json(mpath, manifest)
    return out, manifest


def _execute(label: str, fn, study, out: Path, manifest: dict, *, args_extra=(), serial: bool, client,
             scheduler, n_workers, progress, on_chunk) -> tuple[int, int, float, str]:
    """Run every chunk not yet written; returns (computed, skipped, wall time, engine description)."""
    h = manifest["study_hash"]
    todo = [k for k in range(study.n_chunks) if not _chunk_ok(_chunk_path(out, k), h, k)]
    skipped = study.n_chunks - len(todo)
    t0 = time.perf_counter()
    bar = None
    if progress is None:
        progress = True
    if progress is True:
        bar = _TextProgress(label, study.n_chunks, skipped)
    desc = study.as_dict()
    computed = 0

    def write(k, res):
        nonlocal computed
        arrays = {name: np.asarray(v) for name, v in res.items()}
        arrays.update(study_hash=np.array(h), chunk=np.int64(k))
        _atomic_savez(_chunk_path(out, k), arrays)
        computed += 1
        if bar is not None:
            bar.update()
        elif callable(progress):
            progress(skipped + computed, study.n_chunks)
        if on_chunk is not None:
            on_chunk(k, skipped + computed, study.n_chunks)

    try:
        if serial:
            engine = "serial (this process)"
            for k in todo:
                write(k, fn(desc, k, *args_extra))
        else:
            engine = _run_dask(fn, desc, todo, h, args_extra, write, client=client, scheduler=scheduler,
                               n_workers=n_workers, label=label)
    finally:
        if bar is not None:
            bar.close()
    return computed, skipped, time.perf_counter() - t0, engine


def _run_dask(fn, desc, todo, h, args_extra, write, *, client, scheduler, n_workers, label) -> str:
    import warnings

    from distributed import Client, LocalCluster, as_completed

    own_cluster = own_client = None
    try:
        if client is None:
            if scheduler is not None:
                own_client = client = Client(scheduler)
            else:
                n = (os.cpu_count() or 1) if n_workers is None else int(n_workers)
                if n < 1:
                    raise ValueError(f"n_workers = {n_workers!r} is out of range: it must be an integer >= 1")
                own_cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                           dashboard_address=":0")
                own_client = client = Client(own_cluster)
        engine = f"dask ({client.scheduler.address}, {len(client.scheduler_info()['workers'])} workers)"
        if not todo:
            return engine
        extra = []
        for v in args_extra:
            if isinstance(v, bytes):
                # shipped once as a task of its own: recomputable from its spec if every holder dies
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    v = client.submit(_identity, v, key=f"flexarm-blob-{hashlib.sha256(v).hexdigest()[:16]}",
                                      pure=False)
            extra.append(v)
        futures = {client.submit(fn, desc, k, *extra, key=f"flexarm-{desc['kind']}-{h}-{k:05d}", pure=False): k
                   for k in todo}
        ac = as_completed(futures)
        try:
            for fut in ac:
                k = futures[fut]
                res = fut.result()  # re-raises a task's exception (the sample named)
                write(k, res)
                fut.release()
        except BaseException:
            for fut in futures:
                fut.cancel()
            raise
        return engine
    finally:
        if own_client is not None:
            own_client.close()
        if own_cluster is not None:
            own_cluster.close()


def _identity(x):
    return x


def _load_chunks(out: Path, n_chunks: int) -> list[dict]:
    chunks = []
    for k in range(n_chunks):
        with np.load(_chunk_path(out, k)) as z:
            chunks.append({name: z[name] for name in z.files})
    return chunks


def statistics(values: np.ndarray, names) -> dict:
    """Mean, standard deviation (ddof 1), min, max and the 5/50/95 % percentiles of each column.

    Parameters
    ----------
    values : numpy.ndarray, shape (n, k)
    names : sequence of str, length k

    Returns
    -------
    dict
        ``{name: {"mean", "std", "min", "max", "p05", "p50", "p95"}}``.

    Examples
    --------
    >>> s = statistics(np.array([[1.0], [2.0], [3.0]]), ["x"])
    >>> s["x"]["mean"], s["x"]["std"], s["x"]["p50"]
    (2.0, 1.0, 2.0)
    """
    v = np.asarray(values, dtype=float)
    names = list(names)
    if v.ndim != 2 or v.shape[1] != len(names):
        raise ValueError(f"values has shape {v.shape}: it must be (n, {len(names)})")
    p = np.percentile(v, [5.0, 50.0, 95.0], axis=0)
    std = v.std(axis=0, ddof=1) if v.shape[0] > 1 else np.zeros(v.shape[1])
    return {n: {"mean": float(v[:, j].mean()), "std": float(std[j]), "min": float(v[:, j].min()),
                "max": float(v[:, j].max()), "p05": float(p[0, j]), "p50": float(p[1, j]), "p95": float(p[2, j])}
            for j, n in enumerate(names)}


@dataclasses.dataclass(frozen=True)
class MonteCarloResult:
    """An assembled Monte-Carlo study.

    Attributes
    ----------
    path : pathlib.Path
        The output folder (``manifest.json``, ``results.npz``, ``summary.json``, ``chunks/``).
    study : MonteCarloStudy
    samples : numpy.ndarray, shape (n_samples, n_parameters)
    frequencies_hz : numpy.ndarray, shape (n_samples, n_modes)
    peak_tip_deflection, peak_tip_deflection_elastic : numpy.ndarray or None
        Per sample [m], with a manoeuvre.
    statistics : dict
        Of every output (:func:`statistics`), and the correlation of each output with each parameter.
    chunks_computed, chunks_skipped : int
        Chunks run now, and found already written (resumed).
    wall_time : float
        Seconds spent running chunks.
    engine : str
    workers : numpy.ndarray of str
        Which worker computed each chunk.
    """

    path: Path
    study: MonteCarloStudy
    samples: np.ndarray
    frequencies_hz: np.ndarray
    peak_tip_deflection: np.ndarray | None
    peak_tip_deflection_elastic: np.ndarray | None
    statistics: dict
    chunks_computed: int
    chunks_skipped: int
    wall_time: float
    engine: str
    workers: np.ndarray


def _fmu_blob(study: MonteCarloStudy, out: Path, fmu) -> tuple[bytes | None, str | None]:
    if study.manoeuvre is None:
        return None, None
    if fmu is None:
        fmu = out / "FlexArmHorizontal.fmu"
        if not fmu.is_file():
            from fmu.build import build_fmu

            fmu = build_fmu(out)
    data = Path(fmu).read_bytes()
    return data, hashlib.sha256(data).hexdigest()


def run_montecarlo(study: MonteCarloStudy, out, *, serial: bool = False, client=None, scheduler: str | None = None,
                   n_workers: int | None = None, fmu=None, progress=None, overwrite: bool = False,
                   on_chunk=None) -> MonteCarloResult:
    """Run (or resume) a Monte-Carlo study and assemble its results.

    Parameters
    ----------
    study : MonteCarloStudy
    out : path-like
        Output folder: ``manifest.json``, ``chunks/NNNNN.npz`` (one per chunk, written as each
        completes), then ``results.npz`` (every sample) and ``summary.json`` (statistics).
    serial : bool, optional
        Run the chunks in this process, without dask.
    client : distributed.Client, optional
        Use this client's cluster.
    scheduler : str, optional
        Connect to this scheduler (``tcp://host:8786``) instead of starting a LocalCluster.
    n_workers : int, optional
        Workers of the LocalCluster (default: the CPU count), one thread each.
    fmu : path-like, optional
        The FlexArmHorizontal FMU for the manoeuvre (default: ``out/FlexArmHorizontal.fmu``, built
        there if missing). Workers receive it as bytes: they need no shared file system.
    progress : bool or callable, optional
        True (default): a progress bar on stderr; False: none; a callable: ``progress(done, total)``.
    overwrite : bool, optional
        Discard the chunks of a different study found in ``out`` (else a ValueError).
    on_chunk : callable, optional
        ``on_chunk(k, done, total)`` after chunk k is written (an exception raised there stops
        the run; the chunks written stay and a rerun resumes).

    Returns
    -------
    MonteCarloResult

    Raises
    ------
    ValueError, TypeError
        For bad arguments or a different study in ``out``.
    RuntimeError
        When a sample fails (the sample's number and values are named).

    Examples
    --------
    >>> import tempfile
    >>> s = MonteCarloStudy({"EI2": Normal(24.4, 1.0)}, n_samples=4, seed=1, chunk_size=2)
    >>> with tempfile.TemporaryDirectory() as d:
    ...     r = run_montecarlo(s, d, serial=True, progress=False)
    ...     again = run_montecarlo(s, d, serial=True, progress=False)
    >>> r.frequencies_hz.shape, again.chunks_skipped, bool(np.array_equal(r.frequencies_hz, again.frequencies_hz))
    ((4, 3), 2, True)
    """
    if not isinstance(study, MonteCarloStudy):
        raise TypeError(f"study = {study!r} is not allowed: it must be a MonteCarloStudy")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    blob, sha = _fmu_blob(study, out, fmu)
    out, manifest = _prepare(out, study, overwrite=overwrite, extra={"fmu_sha256": sha})
    computed, skipped, wall, engine = _execute(
        "montecarlo", montecarlo_chunk, study, out, manifest, args_extra=(blob,) if blob is not None else (),
        serial=serial, client=client, scheduler=scheduler, n_workers=n_workers, progress=progress,
        on_chunk=on_chunk)
    chunks = _load_chunks(out, study.n_chunks)
    X = np.concatenate([c["samples"] for c in chunks])
    F = np.concatenate([c["frequencies_hz"] for c in chunks])
    idx = np.concatenate([c["index"] for c in chunks])
    if not np.array_equal(idx, np.arange(study.n_samples)):
        raise RuntimeError(f"the chunks in {out} do not cover samples 0..{study.n_samples - 1} in order")
    outputs = {f"f{j + 1}_hz": F[:, j] for j in range(study.n_modes)}
    P = Pe = None
    if study.manoeuvre is not None:
        P = np.concatenate([c["peak_tip_deflection"] for c in chunks])
        Pe = np.concatenate([c["peak_tip_deflection_elastic"] for c in chunks])
        outputs.update(peak_tip_deflection_m=P, peak_tip_deflection_elastic_m=Pe)
    Y = np.stack(list(outputs.values()), axis=1)
    stats = statistics(Y, outputs)
    if study.n_samples > 2:
        corr = {}
        for j, pn in enumerate(study.parameter_names):
            corr[pn] = {on: float(np.corrcoef(X[:, j], Y[:, i])[0, 1]) for i, on in enumerate(outputs)}
        stats["correlation"] = corr
    workers = np.array([str(c["worker"]) for c in chunks])
    arrays = {"samples": X, "parameter_names": np.array(study.parameter_names), "frequencies_hz": F}
    if P is not None:
        arrays.update(peak_tip_deflection=P, peak_tip_deflection_elastic=Pe)
    _atomic_savez(out / "results.npz", arrays)
    _atomic_json(out / "summary.json", {"study": study.as_dict(), "statistics": stats})
    manifest.update(status="complete", finished=time.strftime("%Y-%m-%dT%H:%M:%S"), engine=engine,
                    chunks_computed=computed, chunks_skipped=skipped, wall_time_s=wall)
    _atomic_json(out / "manifest.json", manifest)
    return MonteCarloResult(path=out, study=study, samples=X, frequencies_hz=F, peak_tip_deflection=P,
                            peak_tip_deflection_elastic=Pe, statistics=stats, chunks_computed=computed,
                            chunks_skipped=skipped, wall_time=wall, engine=engine, workers=workers)


@dataclasses.dataclass(frozen=True)
class MapResult:
    """An assembled map study: the :class:`modal.maps.WorkspaceMap` and how it ran (see :class:`MonteCarloResult`)."""

    path: Path
    study: MapStudy
    map: object
    chunks_computed: int
    chunks_skipped: int
    wall_time: float
    engine: str
    workers: np.ndarray


def _assemble_map(study: MapStudy, chunks: list[dict]):
    """The chunks' rows tied together along theta2 at the first theta3, as workspace_map ties them."""
    from modal.batch import BatchFrequencyEquation, shape_vectors
    from modal.maps import WorkspaceMap, track_modes

    hz = np.concatenate([c["frequencies_hz"] for c in chunks])
    order_c = np.concatenate([c["order"] for c in chunks])
    mac_c = np.concatenate([c["mac_theta3"] for c in chunks])
    smac = np.concatenate([c["sorted_mac_theta3"] for c in chunks])
    t2, t3 = np.asarray(study.theta2), np.asarray(study.theta3)
    # in each chunk order[i] = o[i][:, first_chunk[i]] with o[i][0] = identity: undo, then apply the global tie
    inv = np.argsort(order_c[:, 0, :], axis=1)
    o = np.take_along_axis(order_c, inv[:, None, :], axis=2)
    m = np.take_along_axis(mac_c, inv[:, None, :], axis=2)
    batch = BatchFrequencyEquation(_preset(study.preset), t2, t3[0], study.joint_model(), torsion=study.torsion)
    V0 = shape_vectors(batch, 2.0 * math.pi * hz[:, 0, :])
    first, _ = track_modes(V0)
    order = np.take_along_axis(o, first[:, None, :], axis=2)
    mac3 = np.take_along_axis(m, first[:, None, :], axis=2)
    fallback = int(sum(int(c["fallback"]) for c in chunks))
    return WorkspaceMap(theta2=t2, theta3=t3, frequencies_hz=hz, order=order, mac_theta3=mac3,
                        sorted_mac_theta3=smac, n_modes=study.n_modes, fallback=fallback)


def run_map(study: MapStudy, out, *, serial: bool = False, client=None, scheduler: str | None = None,
            n_workers: int | None = None, progress=None, overwrite: bool = False, on_chunk=None) -> MapResult:
    """Run (or resume) a map study; writes the chunks, then ``map.npz`` and ``map.csv`` (:class:`~modal.maps.WorkspaceMap`).

    Options as :func:`run_montecarlo`.

    Returns
    -------
    MapResult

    Raises
    ------
    ValueError, TypeError
        For bad arguments or a different study in ``out``.

    Examples
    --------
    >>> import tempfile
    >>> s = MapStudy(np.radians([80.0, 90.0]), np.radians([0.0, 30.0, 60.0]), n_modes=2, guard=1, rows_per_chunk=1)
    >>> with tempfile.TemporaryDirectory() as d:
    ...     r = run_map(s, d, serial=True, progress=False)
    >>> r.map.tracked_hz.shape, r.chunks_computed
    ((2, 3, 2), 2)
    """
    if not isinstance(study, MapStudy):
        raise TypeError(f"study = {study!r} is not allowed: it must be a MapStudy")
    out, manifest = _prepare(out, study, overwrite=overwrite, extra={"fmu_sha256": None})
    computed, skipped, wall, engine = _execute(
        "map", map_chunk, study, out, manifest, serial=serial, client=client, scheduler=scheduler,
        n_workers=n_workers, progress=progress, on_chunk=on_chunk)
    chunks = _load_chunks(out, study.n_chunks)
    wm = _assemble_map(study, chunks)
    wm.save_npz(out / "map.npz")
    wm.save_csv(out / "map.csv")
    manifest.update(status="complete", finished=time.strftime("%Y-%m-%dT%H:%M:%S"), engine=engine,
                    chunks_computed=computed, chunks_skipped=skipped, wall_time_s=wall)
    _atomic_json(out / "manifest.json", manifest)
    return MapResult(path=out, study=study, map=wm, chunks_computed=computed, chunks_skipped=skipped,
                     wall_time=wall, engine=engine, workers=np.array([str(c["worker"]) for c in chunks]))


# ------------------------------------------------------------------ command line
def _add_engine(p) -> None:
    from .cli import _int_at_least

    g = p.add_argument_group("where the chunks run")
    g.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="a running dask scheduler (tcp://host:8786); default: a LocalCluster on this machine")
    g.add_argument("--workers", type=_int_at_least(1), default=None,
                   help="LocalCluster workers, one thread each (default: the CPU count)")
    g.add_argument("--serial", action="store_true", help="run the chunks in this process, without dask")
    g.add_argument("--overwrite", action="store_true",
                   help="discard the chunks of a different study found in --out (default: refuse)")
    g.add_argument("--no-progress", action="store_true", help="no progress bar")


def _add_arm(p, *, joint_default: str = "pinned") -> None:
    from modal import ArmParameters

    from .cli import _finite_float

    p.add_argument("--preset", default="paper", help=f"parameter preset ({', '.join(ArmParameters.preset_names())})")
    p.add_argument("--joint", choices=("clamped", "pinned"), default=joint_default, help="joint-1 model")
    p.add_argument("--K1", type=_finite_float, default=None,
                   help="servo gain K1 [N m/rad] when not drawn, pinned only (default 100)")
    p.add_argument("--root-twist", action="store_true", help="pinned only: complete joint kinematics")
    p.add_argument("--no-torsion", action="store_true", help="neglect link-2 torsion")


def add_arguments(p) -> None:
    """Add ``flexarm study``'s subcommands (``montecarlo``, ``map``) to its parser ``p``."""
    from .cli import _HelpFormatter, _finite_float, _int_at_least

    sub = p.add_subparsers(dest="study_command", required=True, metavar="STUDY",
                           help="montecarlo or map ('flexarm study STUDY --help' shows its options)")
    mc = sub.add_parser("montecarlo", formatter_class=_HelpFormatter,
                        help="frequencies (and FMU peak tip deflections of a slew) over parameters drawn from "
                             "distributions",
                        description="A Monte-Carlo study on Dask: arm parameters drawn from distributions (seeded; "
                                    "the same samples whatever the chunking), the natural frequencies of each "
                                    "sample and, with --slew, the peak tip deflection of a cycloidal joint-1 slew "
                                    "simulated by the FlexArmHorizontal FMU (fmpy). Chunks are written as they "
                                    "complete; a rerun resumes.")
    mc.add_argument("--param", action="append", default=None, metavar="NAME=KIND:A,B", required=True,
                    help="a drawn parameter (repeatable): normal:MEAN,STD, uniform:LOW,HIGH or "
                         "lognormal:MEDIAN,SIGMA, in SI units; NAME one of " + ", ".join(SAMPLED_PARAMETERS))
    mc.add_argument("--samples", type=_int_at_least(1), default=1000, help="number of samples")
    mc.add_argument("--seed", type=_int_at_least(0), default=0, help="random seed")
    _add_arm(mc)
    mc.add_argument("--theta2", type=_finite_float, default=90.0, help="shoulder angle [deg]")
    mc.add_argument("--theta3", type=_finite_float, default=30.0, help="elbow angle [deg]")
    mc.add_argument("--n", type=_int_at_least(1), default=3, help="frequencies per sample (1..30)")
    mc.add_argument("--slew", type=_finite_float, nargs=2, default=None, metavar=("ANGLE_DEG", "SECONDS"),
                    help="also simulate a cycloidal joint-1 slew of ANGLE_DEG in SECONDS through the FMU per sample "
                         "(default: none)")
    mc.add_argument("--settle", type=_finite_float, default=0.5, help="time simulated after the slew [s]")
    mc.add_argument("--dt", type=_finite_float, default=1e-3, help="FMU communication step [s]")
    mc.add_argument("--damping", type=_finite_float, default=0.02, help="FMU modal damping ratio")
    mc.add_argument("--fmu-modes", type=int, default=6, help="modes in the FMU (3..30)")
    mc.add_argument("--fmu", default=None, help="a FlexArmHorizontal FMU to use (default: built into --out)")
    mc.add_argument("--chunk", type=_int_at_least(1), default=None,
                    help="samples per chunk (default 400, or 20 with --slew: about a second or two each)")
    mc.add_argument("--out", default="out/study_montecarlo", help="output folder (chunks, manifest, results)")
    _add_engine(mc)
    mc.set_defaults(study_command="montecarlo")

    mp = sub.add_parser("map", formatter_class=_HelpFormatter,
                        help="a theta2 x theta3 workspace map with MAC-tracked modes, in blocks of theta2 rows",
                        description="The workspace map of 'flexarm map' on Dask: blocks of theta2 rows per task, "
                                    "written as they complete, tied together along theta2 at the end (the same "
                                    "map as one call). Writes map.npz, map.csv and the PNGs.")
    _add_arm(mp)
    mp.add_argument("--theta2", type=_finite_float, nargs=3, default=None, metavar=("START", "STOP", "N"),
                    help="shoulder angles [deg]: START STOP COUNT (default 30 150 25)")
    mp.add_argument("--theta3", type=_finite_float, nargs=3, default=None, metavar=("START", "STOP", "N"),
                    help="elbow angles [deg]: START STOP COUNT (default 0 180 46)")
    mp.add_argument("--n", type=int, default=4, help="tracked modes (1..40)")
    mp.add_argument("--guard", type=int, default=2, help="extra modes solved and tracked above them (0..20)")
    mp.add_argument("--rows", type=_int_at_least(1), default=None,
                    help="theta2 rows per chunk (default: about 2000 configurations per chunk)")
    mp.add_argument("--out", default="out/study_map", help="output folder")
    _add_engine(mp)
    mp.set_defaults(study_command="map")


def _engine_kwargs(args) -> dict:
    if args.serial and (args.scheduler or args.workers):
        raise ValueError("--serial runs in this process: leave out --scheduler and --workers")
    if args.scheduler and args.workers:
        raise ValueError("--workers sizes the LocalCluster: leave it out with --scheduler")
    return {"serial": args.serial, "scheduler": args.scheduler, "n_workers": args.workers,
            "progress": not args.no_progress, "overwrite": args.overwrite}


def _joint_options(args) -> dict:
    if args.joint == "clamped" and (args.K1 is not None or args.root_twist):
        raise ValueError("--K1 and --root-twist apply to the pinned-spring joint only")
    return {"preset": args.preset, "joint": args.joint, "K1": 100.0 if args.K1 is None else args.K1,
            "root_twist": args.root_twist, "torsion": not args.no_torsion}


def _cmd_montecarlo(args) -> int:
    dists = {}
    for text in args.param:
        name, eq, spec = text.partition("=")
        name = name.strip()
        if not eq:
            raise ValueError(f"--param = {text!r} is not allowed: it must be NAME=KIND:A,B (e.g. EI2=normal:24.4,1.2)")
        if name in dists:
            raise ValueError(f"--param {name} is given twice")
        if name not in SAMPLED_PARAMETERS:
            raise ValueError(f"--param {name!r} is not allowed: NAME must be one of {', '.join(SAMPLED_PARAMETERS)}")
        dists[name] = parse_distribution(spec)
    man = None
    if args.slew is not None:
        man = Manoeuvre(amplitude=math.radians(args.slew[0]), duration=args.slew[1], settle=args.settle, dt=args.dt,
                        damping_ratio=args.damping, n_modes=args.fmu_modes)
    study = MonteCarloStudy(dists, n_samples=args.samples, seed=args.seed, theta2=math.radians(args.theta2),
                            theta3=math.radians(args.theta3), n_modes=args.n, manoeuvre=man, chunk_size=args.chunk,
                            **_joint_options(args))
    r = run_montecarlo(study, args.out, fmu=args.fmu, **_engine_kwargs(args))
    print(f"Monte-Carlo: {study.n_samples} samples of {', '.join(f'{k} ~ {d}' for k, d in study.distributions.items())}")
    print(f"  {study.n_chunks} chunks of {study.chunk_size}: {r.chunks_computed} computed, {r.chunks_skipped} already "
          f"written; {r.wall_time:.2f} s on {r.engine}")
    print(f"  {'output':<32} {'mean':>12} {'std':>12} {'p05':>12} {'p95':>12}")
    for name, s in r.statistics.items():
        if name == "correlation":
            continue
        print(f"  {name:<32} {s['mean']:>12.6g} {s['std']:>12.4g} {s['p05']:>12.6g} {s['p95']:>12.6g}")
    for p in ("manifest.json", "results.npz", "summary.json"):
        print(f"wrote {r.path / p}", file=sys.stderr)
    return 0


def _cmd_map(args) -> int:
    from .cli import _pinned_admits
    from .design_cli import _grid, plot_campbell, plot_map

    t2 = _grid("--theta2", args.theta2 or (30.0, 150.0, 25.0), 0.0, 180.0)
    t3 = _grid("--theta3", args.theta3 or (0.0, 180.0, 46.0), -180.0, 180.0)
    if args.joint == "pinned":
        bad = [a for a in t2 if not _pinned_admits(float(a))]
        if bad:
            raise ValueError(f"--theta2 = {bad[0]:g} deg is not allowed with the pinned-spring joint: "
                             "sin(theta2) must be >= 0.001")
    study = MapStudy(np.radians(t2), np.radians(t3), n_modes=args.n, guard=args.guard, rows_per_chunk=args.rows,
                     **_joint_options(args))
    r = run_map(study, args.out, **_engine_kwargs(args))
    wm = r.map
    out = Path(args.out)
    paths = [out / "map.npz", out / "map.csv",
             plot_map(wm, out / "map.png", title=f"{args.preset} preset, {args.joint} joint"),
             plot_campbell(wm, t2.size // 2, out / "map_campbell.png")]
    n = wm.n_modes
    print(f"{t2.size} x {t3.size} map in {study.n_chunks} chunks of {study.rows_per_chunk} theta2 rows: "
          f"{r.chunks_computed} computed, {r.chunks_skipped} already written; {r.wall_time:.2f} s on {r.engine}")
    print(f"  tracked MAC between theta3 neighbours: min {wm.mac_theta3[..., :n].min():.4f}; "
          f"{wm.veerings().shape[0]} veering steps; {wm.fallback} configurations solved one by one")
    for k in range(min(4, n)):
        f = wm.frequencies_hz[..., k]
        print(f"  f{k + 1}: {f.min():.4f} .. {f.max():.4f} Hz")
    for p in paths:
        print(f"wrote {p}", file=sys.stderr)
    return 0


def run(args) -> int:
    """Run ``flexarm study STUDY`` (``args.study_command``)."""
    return {"montecarlo": _cmd_montecarlo, "map": _cmd_map}[args.study_command](args)
