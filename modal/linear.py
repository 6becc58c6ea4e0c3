"""Linear plant models of one configuration: the state-space form of :class:`~modal.response.ModalModel`,
its exports (python-control, scipy.signal, MATLAB ``.mat``, ``.npz``) and damped frequency responses.

The state is ``x = [q_1..q_n, q_1'..q_n']`` (mass-normalized modal coordinates and their rates), so

    A = [[0, I], [-W^2, -2 zeta W]],   B = [[0], [B_modal]],
    y = C x + D u

with the outputs of :data:`modal.response.OUTPUT_NAMES` (their ``D`` is the model's exact static
correction ``G - C W^-2 B``, so the DC gain ``-C A^-1 B + D`` is the exact static gain) and two
accelerometer-type outputs: ``tip_velocity`` (``c_tip q'``) and ``tip_acceleration``
(``c_tip q''``, with the feed-through ``c_tip B_modal``), ``c_tip`` the modes' tip deflections.
The static correction's own rate and acceleration (``D_tip u'``, ``D_tip u''``) involve the
derivatives of the inputs and so cannot be outputs of a proper state-space model; the frequency
response :func:`frequency_response` includes them exactly (``i w`` and ``-w^2`` times the corrected
tip deflection).

This module imports numpy and scipy only; python-control is imported by
:meth:`StateSpace.to_control` alone.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from .joints import PinnedSpring
from .response import INPUT_NAMES, OUTPUT_NAMES, ModalModel

__all__ = [
    "STATE_SPACE_OUTPUT_NAMES",
    "INPUT_UNITS",
    "OUTPUT_UNITS",
    "StateSpace",
    "FrequencyResponse",
    "state_space",
    "frequency_response",
    "load_state_space",
]

#: Outputs of :func:`state_space` and :func:`frequency_response`: the modal model's outputs
#: followed by the horizontal tip velocity [m/s] and acceleration [m/s^2] (along n, relative to
#: the rigidly moving reference arm, like ``tip_deflection``).
STATE_SPACE_OUTPUT_NAMES = OUTPUT_NAMES + ("tip_velocity", "tip_acceleration")
#: SI unit of each input.
INPUT_UNITS = {"tau1": "N m", "tip_force": "N", "alpha1": "rad/s^2", "coriolis2": "rad^2/s^2",
               "coriolis3": "rad^2/s^2"}
#: SI unit of each output.
OUTPUT_UNITS = {"tip_deflection": "m", "theta1_elastic": "rad", "strain_link2": "1", "strain_link3": "1",
                "shear_strain_link2": "1", "joint1_reaction_torque": "N m", "tip_deflection_elastic": "m",
                "tip_velocity": "m/s", "tip_acceleration": "m/s^2"}


def _check_model(model: object) -> ModalModel:
    if not isinstance(model, ModalModel):
        raise TypeError(f"model must be a modal.response.ModalModel, got {type(model).__name__}")
    return model


def _configuration(model: ModalModel) -> dict:
    m = model.modes
    j = m.joint
    pinned = isinstance(j, PinnedSpring)
    return {"theta2": float(m.theta2), "theta3": float(m.theta3), "joint": j.name,
            "K1": float(j.K1) if pinned else float("nan"), "root_twist": bool(pinned and j.root_twist),
            "torsion": bool(m.torsion), "n_modes": int(m.n_modes)}


@dataclasses.dataclass(frozen=True)
class StateSpace:
    """A continuous-time linear model ``x' = A x + B u``, ``y = C x + D u`` with named signals.

    Built by :func:`state_space` (or :meth:`modal.response.ModalModel.state_space`).

    Attributes
    ----------
    A, B, C, D : numpy.ndarray
        Shapes (2n, 2n), (2n, 5), (9, 2n), (9, 5).
    state_names, input_names, output_names : tuple of str
        ``q1..qn, q1_dot..qn_dot``; :data:`modal.response.INPUT_NAMES`; :data:`STATE_SPACE_OUTPUT_NAMES`.
    frequencies_hz : numpy.ndarray
        The modes' natural frequencies [Hz].
    damping_ratio : float
    static_correction : bool
    configuration : dict
        theta2, theta3 [rad], joint name, K1 (NaN when clamped), root_twist, torsion, n_modes.

    Examples
    --------
    >>> import math
    >>> from modal import ArmParameters, PinnedSpring, solve_modes
    >>> from modal.response import ModalModel
    >>> m = solve_modes(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.0, joint=PinnedSpring(K1=100.0))
    >>> ss = state_space(ModalModel(m, damping_ratio=0.02))
    >>> ss.A.shape, ss.D.shape
    ((8, 8), (9, 5))
    >>> round(float(ss.dcgain()[0, 0]), 12)   # tip deflection per N m: (L2 + L3) / K1
    0.0104
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    state_names: tuple
    input_names: tuple
    output_names: tuple
    frequencies_hz: np.ndarray
    damping_ratio: float
    static_correction: bool
    configuration: dict

    def dcgain(self) -> np.ndarray:
        """Steady-state gain ``D - C A^-1 B``, shape (n_outputs, n_inputs).

        Raises
        ------
        ValueError
            If A is singular (a free joint's rigid mode, K1 = 0): there is no static equilibrium.
        """
        if np.any(self.frequencies_hz == 0.0):
            raise ValueError("K1 = 0.0 is not allowed for a DC gain: a free joint's rigid mode makes A singular "
                             "(K1 must be > 0)")
        return self.D - self.C @ np.linalg.solve(self.A, self.B)

    def to_scipy(self):
        """The model as a :class:`scipy.signal.StateSpace` (continuous time; signal names are not kept)."""
        from scipy import signal

        return signal.StateSpace(self.A, self.B, self.C, self.D)

    def to_control(self):
        """The model as a ``control.StateSpace`` with named states, inputs and outputs.

        Raises
        ------
        ImportError
            If python-control is not installed (``pip install 'flexarm[control]'``).
        """
        try:
            import control
        except ImportError as exc:  # pragma: no cover - depends on the environment
            raise ImportError("StateSpace.to_control needs python-control: pip install 'flexarm[control]' "
                              f"(importing control failed: {exc})") from exc
        return control.ss(self.A, self.B, self.C, self.D, states=list(self.state_names),
                          inputs=list(self.input_names), outputs=list(self.output_names), name="flexarm")

    def as_dict(self) -> dict:
        """Arrays and names as a flat dict of numpy values (the ``.npz`` and ``.mat`` contents).

        Keys: ``A, B, C, D, state_names, input_names, output_names, input_units, output_units,
        frequencies_hz, damping_ratio, static_correction`` and the configuration's fields prefixed
        ``config_`` (theta2 and theta3 in rad).
        """
        d = {"A": self.A, "B": self.B, "C": self.C, "D": self.D,
             "state_names": np.array(self.state_names), "input_names": np.array(self.input_names),
             "output_names": np.array(self.output_names),
             "input_units": np.array([INPUT_UNITS[n] for n in self.input_names]),
             "output_units": np.array([OUTPUT_UNITS[n] for n in self.output_names]),
             "frequencies_hz": np.asarray(self.frequencies_hz), "damping_ratio": np.float64(self.damping_ratio),
             "static_correction": np.bool_(self.static_correction)}
        for k, v in self.configuration.items():
            d["config_" + k] = np.array(v)
        return d

    def save_npz(self, path: str | Path) -> Path:
        """Write :meth:`as_dict` to ``path`` with :func:`numpy.savez` (no pickles); returns the path."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "wb") as fh:
            np.savez(fh, **self.as_dict())
        return path

    def save_mat(self, path: str | Path) -> Path:
        """Write :meth:`as_dict` to a MATLAB ``.mat`` file (:func:`scipy.io.savemat`); returns the path.

        In MATLAB: ``s = load('arm.mat'); sys = ss(s.A, s.B, s.C, s.D, 'StateName', cellstr(s.state_names), ...)``.
        """
        from scipy import io

        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        io.savemat(str(path), self.as_dict(), oned_as="column")
        return path


def load_state_space(path: str | Path) -> StateSpace:
    """Read a :class:`StateSpace` written by :meth:`StateSpace.save_npz` or :meth:`StateSpace.save_mat`.

    Parameters
    ----------
    path : str or Path
        A ``.npz`` or ``.mat`` file.

    Returns
    -------
    StateSpace

    Raises
    ------
    ValueError
        If the suffix is neither ``.npz`` nor ``.mat``, or an array is missing.

    Examples
    --------
    >>> import math, tempfile, pathlib
    >>> from modal import ArmParameters, Clamped, solve_modes
    >>> ss = state_space(ModalModel(solve_modes(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.0,
    ...                                         joint=Clamped(), n_modes=2)))
    >>> with tempfile.TemporaryDirectory() as d:
    ...     back = load_state_space(ss.save_mat(pathlib.Path(d) / "arm.mat"))
    >>> bool(np.array_equal(back.A, ss.A)), back.output_names[-1]
    (True, 'tip_acceleration')
    """
    path = Path(path)
    if path.suffix == ".npz":
        with np.load(path, allow_pickle=False) as z:
            d = {k: z[k] for k in z.files}
    elif path.suffix == ".mat":
        from scipy import io

        d = {k: v for k, v in io.loadmat(str(path)).items() if not k.startswith("__")}
    else:
        raise ValueError(f"path = {str(path)!r} is not allowed: the suffix must be .npz or .mat")
    missing = [k for k in ("A", "B", "C", "D", "state_names", "input_names", "output_names") if k not in d]
    if missing:
        raise ValueError(f"path = {str(path)!r} lacks {', '.join(missing)}: not a flexarm state-space file")

    def names(v):
        return tuple(str(s).strip() for s in np.asarray(v).ravel())

    def scalar(v):
        return np.asarray(v).ravel()[0].item()

    config = {k[7:]: scalar(v) for k, v in d.items() if k.startswith("config_")}
    for k in ("joint",):
        if k in config:
            config[k] = str(config[k]).strip()
    for k in ("root_twist", "torsion"):
        if k in config:
            config[k] = bool(config[k])
    if "n_modes" in config:
        config["n_modes"] = int(config["n_modes"])
    return StateSpace(A=np.asarray(d["A"], float), B=np.asarray(d["B"], float), C=np.asarray(d["C"], float),
                      D=np.asarray(d["D"], float), state_names=names(d["state_names"]),
                      input_names=names(d["input_names"]), output_names=names(d["output_names"]),
                      frequencies_hz=np.asarray(d.get("frequencies_hz", np.zeros(0)), float).ravel(),
                      damping_ratio=float(scalar(d.get("damping_ratio", 0.0))),
                      static_correction=bool(scalar(d.get("static_correction", False))), configuration=config)


def state_space(model: ModalModel) -> StateSpace:
    """The state-space form of a :class:`~modal.response.ModalModel`.

    Parameters
    ----------
    model : ModalModel
        Its modes, modal damping ratio and (exact) static correction are used as they are.

    Returns
    -------
    StateSpace
        States ``q1..qn, q1_dot..qn_dot``; inputs :data:`~modal.response.INPUT_NAMES`; outputs
        :data:`STATE_SPACE_OUTPUT_NAMES`. Rows 0..6 of ``C`` and ``D`` are the model's ``[C, 0]``
        and ``D``, so simulating ``(A, B, C, D)`` reproduces :meth:`ModalModel.simulate`.

    Raises
    ------
    TypeError
        If ``model`` is not a ModalModel.

    Examples
    --------
    >>> import math
    >>> from modal import ArmParameters, Clamped, solve_modes
    >>> m = solve_modes(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.5, joint=Clamped(), n_modes=3)
    >>> ss = state_space(ModalModel(m, damping_ratio=0.01))
    >>> ss.state_names
    ('q1', 'q2', 'q3', 'q1_dot', 'q2_dot', 'q3_dot')
    >>> bool(np.allclose(np.sort(np.abs(np.linalg.eigvals(ss.A))), np.repeat(m.omega, 2), rtol=1e-12))
    True
    """
    model = _check_model(model)
    w = model.omega
    n = w.size
    z = model.damping_ratio
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -np.diag(w**2)
    A[n:, n:] = -np.diag(2.0 * z * w)
    B = np.vstack([np.zeros_like(model.B), model.B])
    c_tip = model.C[OUTPUT_NAMES.index("tip_deflection")]
    C = np.zeros((len(STATE_SPACE_OUTPUT_NAMES), 2 * n))
    C[:len(OUTPUT_NAMES), :n] = model.C
    C[len(OUTPUT_NAMES), n:] = c_tip  # tip velocity
    C[len(OUTPUT_NAMES) + 1] = c_tip @ A[n:]  # tip acceleration: c_tip q''
    D = np.zeros((len(STATE_SPACE_OUTPUT_NAMES), len(INPUT_NAMES)))
    D[:len(OUTPUT_NAMES)] = model.D
    D[len(OUTPUT_NAMES) + 1] = c_tip @ model.B
    names = tuple(f"q{k + 1}" for k in range(n)) + tuple(f"q{k + 1}_dot" for k in range(n))
    return StateSpace(A=A, B=B, C=C, D=D, state_names=names, input_names=INPUT_NAMES,
                      output_names=STATE_SPACE_OUTPUT_NAMES, frequencies_hz=model.modes.frequencies_hz.copy(),
                      damping_ratio=z, static_correction=model.static_correction,
                      configuration=_configuration(model))


@dataclasses.dataclass(frozen=True)
class FrequencyResponse:
    """Complex frequency responses of every output to every input.

    Attributes
    ----------
    f_hz : numpy.ndarray, shape (m,)
        Frequencies [Hz].
    H : numpy.ndarray of complex, shape (m, n_outputs, n_inputs)
        Output amplitude per unit input amplitude (``u = e^{i w t}``), in the units of
        :data:`OUTPUT_UNITS` per :data:`INPUT_UNITS`.
    output_names, input_names : tuple of str

    Examples
    --------
    >>> r = FrequencyResponse(np.array([1.0]), np.ones((1, 1, 1), complex), ("tip_deflection",), ("tau1",))
    >>> r.response("tip_deflection", "tau1").tolist()
    [(1+0j)]
    """

    f_hz: np.ndarray
    H: np.ndarray
    output_names: tuple
    input_names: tuple

    def response(self, output: str, input: str) -> np.ndarray:
        """The response of ``output`` to ``input`` over :attr:`f_hz`, shape (m,).

        Raises
        ------
        ValueError
            For an unknown output or input name.
        """
        for kind, name, known in (("output", output, self.output_names), ("input", input, self.input_names)):
            if name not in known:
                raise ValueError(f"{kind} = {name!r} is not allowed: it must be one of {', '.join(known)}")
        return self.H[:, self.output_names.index(output), self.input_names.index(input)]

    def magnitude(self, output: str, input: str) -> np.ndarray:
        """``|H|`` of one pair."""
        return np.abs(self.response(output, input))

    def phase_deg(self, output: str, input: str, *, unwrap: bool = True) -> np.ndarray:
        """Phase of one pair [deg], unwrapped along frequency by default."""
        ph = np.angle(self.response(output, input))
        return np.degrees(np.unwrap(ph) if unwrap else ph)


def _frequencies(f_hz: object) -> np.ndarray:
    f = np.atleast_1d(np.asarray(f_hz, dtype=float))
    if f.ndim != 1 or f.size == 0:
        raise ValueError(f"f_hz has shape {f.shape}: it must be a number or a non-empty 1-D array of frequencies [Hz]")
    bad = ~np.isfinite(f) | (f < 0.0)
    if bad.any():
        raise ValueError(f"f_hz = {float(f[bad][0])!r} Hz is out of range: frequencies must be finite and >= 0")
    return f


def frequency_response(model: ModalModel, f_hz: object) -> FrequencyResponse:
    """Damped frequency responses of every output of :data:`STATE_SPACE_OUTPUT_NAMES` to every input.

    Modal superposition with the model's modal damping, ``q_j = B_j u / (w_j^2 - w^2 + 2 i zeta w_j w)``,
    plus the model's exact static correction ``D u`` (the truncated modes' quasi-static part). The tip
    velocity and acceleration are ``i w`` and ``-w^2`` times the corrected tip deflection, so they
    carry the static correction as well (the state-space model cannot: it would need the inputs'
    derivatives).

    Parameters
    ----------
    model : ModalModel
    f_hz : float or array_like
        Frequencies [Hz], finite and >= 0.

    Returns
    -------
    FrequencyResponse

    Raises
    ------
    TypeError
        If ``model`` is not a ModalModel.
    ValueError
        For a negative or non-finite frequency, or, undamped, a frequency equal to a natural
        frequency (0 Hz for a free joint's rigid mode).

    Examples
    --------
    >>> import math
    >>> from modal import ArmParameters, PinnedSpring, solve_modes
    >>> m = solve_modes(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.0, joint=PinnedSpring(K1=100.0))
    >>> r = frequency_response(ModalModel(m, damping_ratio=0.02), [0.0, 1.0])
    >>> round(float(r.response("tip_deflection", "tau1")[0].real), 12)   # static: (L2 + L3) / K1
    0.0104
    >>> r.H.shape
    (2, 9, 5)
    """
    model = _check_model(model)
    f = _frequencies(f_hz)
    w = 2.0 * math.pi * f
    wn = model.omega
    den = wn[None, :] ** 2 - w[:, None] ** 2 + 2j * model.damping_ratio * wn[None, :] * w[:, None]
    if np.any(den == 0.0):
        i, j = np.argwhere(den == 0.0)[0]
        raise ValueError(f"f_hz = {float(f[i])!r} Hz is not allowed: it is the natural frequency of mode {j + 1} "
                         "and the model is undamped there (give damping_ratio > 0 or another frequency)")
    q = model.B[None, :, :] / den[:, :, None]  # (m, n, inputs)
    y = np.einsum("on,mni->moi", model.C, q) + model.D[None]
    tip = y[:, OUTPUT_NAMES.index("tip_deflection")]
    iw = (1j * w)[:, None]
    H = np.concatenate([y, (iw * tip)[:, None], (iw**2 * tip)[:, None]], axis=1)
    return FrequencyResponse(f_hz=f, H=H, output_names=STATE_SPACE_OUTPUT_NAMES, input_names=INPUT_NAMES)
