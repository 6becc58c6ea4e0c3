"""Workspace maps: natural frequencies over a theta2 x theta3 grid, with MAC-based mode tracking.

:func:`workspace_map` solves the whole grid with the batch solver (:mod:`modal.batch`): every
``coarse``-th point cold, the others from brackets seeded by interpolating the coarse roots and
confirmed by the Wittrick-Williams count. Each mode is sampled as a mass-weighted vector
(:func:`modal.batch.shape_vectors`) and the modes are tracked by their MAC with the previous grid
point (an optimal assignment, :func:`track_modes`): along theta3 in every theta2 row, and along
theta2 in the first column to tie the rows together. A tracked branch keeps its identity where
two frequencies veer so sharply that the plain sorted order swaps the shapes. ``guard`` extra
modes are solved and tracked so that a branch crossing the n-th frequency is not lost.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from ._validation import check_int_in_range
from .batch import BatchFrequencyEquation, shape_vectors, solve_frequencies
from .joints import Joint
from .parameters import ArmParameters

__all__ = ["WorkspaceMap", "workspace_map", "track_modes", "mac_matrix"]


def mac_matrix(va: np.ndarray, vb: np.ndarray) -> np.ndarray:
    """Modal assurance criterion between two sets of unit vectors, ``(va_i . vb_j)^2``.

    Parameters
    ----------
    va, vb : numpy.ndarray, shape (..., n, d) and (..., m, d)

    Returns
    -------
    numpy.ndarray, shape (..., n, m)

    Examples
    --------
    >>> mac_matrix(np.eye(2), np.array([[0.6, 0.8], [0.0, 1.0]])).round(2).tolist()
    [[0.36, 0.0], [0.64, 1.0]]
    """
    return np.einsum("...nd,...md->...nm", va, vb) ** 2


def track_modes(vectors: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Follow each mode along a sequence of configurations by its MAC with the previous one.

    Parameters
    ----------
    vectors : numpy.ndarray, shape (S, n, d)
        Unit shape vectors of the n sorted modes at each of S consecutive configurations.

    Returns
    -------
    order : numpy.ndarray of int, shape (S, n)
        ``order[s, j]``: the sorted index, at step s, of the branch that is sorted mode j at step 0.
    mac : numpy.ndarray, shape (S - 1, n)
        MAC of each branch between steps s and s + 1.

    Raises
    ------
    ValueError
        If ``vectors`` is not 3-D.

    Examples
    --------
    >>> a, b = np.array([1.0, 0.0]), np.array([0.0, 1.0])
    >>> order, mac = track_modes(np.array([[a, b], [b, a]]))   # the two modes swap their order
    >>> order.tolist(), mac.tolist()
    ([[0, 1], [1, 0]], [[1.0, 1.0]])
    """
    V = np.asarray(vectors, dtype=float)
    if V.ndim != 3:
        raise ValueError(f"vectors has shape {V.shape}: it must have shape (steps, modes, samples)")
    order, mac = _track(V[None])
    return order[0], mac[0]


def _track(V: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`track_modes` for R sequences at once, V shape (R, S, n, d).

    Where every branch's best match is a distinct mode (the usual case) that is the optimal
    assignment; elsewhere scipy's linear_sum_assignment decides.
    """
    from scipy.optimize import linear_sum_assignment

    R, S, n, _ = V.shape
    M = mac_matrix(V[:, :-1], V[:, 1:])  # (R, S-1, n, n), sorted against sorted
    order = np.empty((R, S, n), dtype=int)
    order[:, 0] = np.arange(n)
    mac = np.empty((R, max(S - 1, 0), n))
    rr = np.arange(R)[:, None]
    for s in range(1, S):
        Ms = M[rr, s - 1, order[:, s - 1]]  # (R, n, n): rows are branches
        best = Ms.argmax(axis=2)
        unique = np.all(np.sort(best, axis=1) == np.arange(n), axis=1)
        order[:, s] = best
        for i in np.flatnonzero(~unique):
            rows, cols = linear_sum_assignment(-Ms[i])
            order[i, s, rows] = cols
        mac[:, s - 1] = np.take_along_axis(Ms, order[:, s][:, :, None], axis=2)[..., 0]
    return order, mac


@dataclasses.dataclass(frozen=True)
class WorkspaceMap:
    """Frequencies over a theta2 x theta3 grid, sorted and tracked.

    Attributes
    ----------
    theta2, theta3 : numpy.ndarray
        The grid [rad], shapes (n2,), (n3,).
    frequencies_hz : numpy.ndarray, shape (n2, n3, n_modes + guard)
        Sorted natural frequencies [Hz] at each grid point.
    order : numpy.ndarray of int, shape (n2, n3, n_modes + guard)
        Sorted index of each tracked branch (branch j is sorted mode j at theta2[0], theta3[0]).
    mac_theta3 : numpy.ndarray, shape (n2, n3 - 1, n_modes + guard)
        MAC of each tracked branch between theta3 neighbours.
    sorted_mac_theta3 : numpy.ndarray, shape (n2, n3 - 1, n_modes + guard)
        MAC between sorted modes of the same index at theta3 neighbours (what the plain sorted
        order would follow).
    n_modes : int
        The branches reported (the others are the guard).
    fallback : int
        Grid points the batch solver handed to :func:`modal.solve_modes`.
    """

    theta2: np.ndarray
    theta3: np.ndarray
    frequencies_hz: np.ndarray
    order: np.ndarray
    mac_theta3: np.ndarray
    sorted_mac_theta3: np.ndarray
    n_modes: int
    fallback: int

    @property
    def tracked_hz(self) -> np.ndarray:
        """Frequency of each tracked branch [Hz], shape (n2, n3, n_modes)."""
        return np.take_along_axis(self.frequencies_hz, self.order, axis=2)[..., :self.n_modes]

    def veerings(self) -> np.ndarray:
        """The veering locus: grid steps along theta3 where tracked branches exchange their sorted order.

        Returns
        -------
        numpy.ndarray, shape (k, 4)
            Rows ``(theta2, theta3_mid, lower_sorted_index, relative_gap)``: theta2 [rad], the
            midpoint of the theta3 step [rad], the lower of the two sorted indices exchanged (0-based)
            and the smallest relative gap ``(f_{i+1} - f_i) / f_i`` at the step's two ends.
        """
        rows = []
        f = self.frequencies_hz
        for i in range(self.theta2.size):
            for s in range(1, self.theta3.size):
                a, b = self.order[i, s - 1], self.order[i, s]
                moved = np.flatnonzero(a != b)
                lows = sorted({int(min(a[j], b[j])) for j in moved if min(a[j], b[j]) < self.n_modes})
                for k in lows:
                    if k + 1 >= f.shape[2]:
                        continue
                    gap = min((f[i, s - 1, k + 1] - f[i, s - 1, k]) / f[i, s - 1, k],
                              (f[i, s, k + 1] - f[i, s, k]) / f[i, s, k])
                    rows.append((self.theta2[i], 0.5 * (self.theta3[s - 1] + self.theta3[s]), k, gap))
        return np.array(rows, dtype=float).reshape(-1, 4)

    def save_npz(self, path: str | Path) -> Path:
        """Write every array (and the veering locus) to an ``.npz`` file; returns the path."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "wb") as fh:
            np.savez(fh, theta2=self.theta2, theta3=self.theta3, frequencies_hz=self.frequencies_hz,
                     tracked_hz=self.tracked_hz, order=self.order, mac_theta3=self.mac_theta3,
                     sorted_mac_theta3=self.sorted_mac_theta3, veerings=self.veerings(),
                     n_modes=np.int64(self.n_modes))
        return path

    def save_csv(self, path: str | Path) -> Path:
        """One row per grid point: theta2_deg, theta3_deg, f1..fn (sorted), b1..bn (tracked) [Hz]."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        n = self.n_modes
        T2, T3 = np.meshgrid(np.degrees(self.theta2), np.degrees(self.theta3), indexing="ij")
        data = np.column_stack([T2.ravel(), T3.ravel(), self.frequencies_hz[..., :n].reshape(-1, n),
                                self.tracked_hz.reshape(-1, n)])
        header = ",".join(["theta2_deg", "theta3_deg"] + [f"f{k + 1}_hz" for k in range(n)]
                          + [f"branch{k + 1}_hz" for k in range(n)])
        np.savetxt(path, data, delimiter=",", header=header, comments="", fmt="%.12g")
        return path


def _interpolated_guess(omega_c: np.ndarray, ic2: np.ndarray, ic3: np.ndarray, n2: int, n3: int) -> np.ndarray:
    """Bilinear interpolation (in the grid index) of coarse roots to every grid point, per sorted index."""
    i2, i3 = np.arange(n2), np.arange(n3)
    out = np.empty((n2, n3, omega_c.shape[2]))
    tmp = np.empty((ic2.size, n3, omega_c.shape[2]))
    for k in range(omega_c.shape[2]):
        for a in range(ic2.size):
            tmp[a, :, k] = np.interp(i3, ic3, omega_c[a, :, k])
        for c in range(n3):
            out[:, c, k] = np.interp(i2, ic2, tmp[:, c, k])
    return out


def workspace_map(params: ArmParameters, theta2, theta3, *, joint: Joint, n_modes: int = 4, torsion: bool = True,
                  guard: int = 2, coarse: int = 4) -> WorkspaceMap:
    """Solve and track the modes over the grid ``theta2 x theta3``.

    Parameters
    ----------
    params : ArmParameters
    theta2, theta3 : array_like, 1-D
        Grid angles [rad], each increasing (or a single value).
    joint : Clamped or PinnedSpring
    n_modes : int, optional
        Branches reported, 1..40.
    torsion : bool, optional
    guard : int, optional
        Extra modes solved and tracked above the reported ones, 0..20.
    coarse : int, optional
        Stride of the cold-solved sub-grid (1: every point cold), 1..64.

    Returns
    -------
    WorkspaceMap

    Raises
    ------
    ValueError, TypeError
        For a bad argument or configuration.

    Examples
    --------
    >>> import math
    >>> from modal import ArmParameters, Clamped
    >>> wm = workspace_map(ArmParameters.preset(), [math.pi / 2], np.radians([0.0, 45.0, 90.0]), joint=Clamped(),
    ...                    n_modes=2, guard=1)
    >>> wm.frequencies_hz.shape, wm.tracked_hz.shape
    ((1, 3, 3), (1, 3, 2))
    >>> bool(wm.mac_theta3.min() > 0.9)
    True
    """
    check_int_in_range("n_modes", n_modes, 1, 40)
    check_int_in_range("guard", guard, 0, 20)
    check_int_in_range("coarse", coarse, 1, 64)
    t2 = np.atleast_1d(np.asarray(theta2, dtype=float))
    t3 = np.atleast_1d(np.asarray(theta3, dtype=float))
    for name, t in (("theta2", t2), ("theta3", t3)):
        if t.ndim != 1 or t.size == 0:
            raise ValueError(f"{name} has shape {t.shape}: it must be a non-empty 1-D grid [rad]")
        if t.size > 1 and not np.all(np.diff(t) > 0):
            raise ValueError(f"{name} must be strictly increasing")
    n2, n3 = t2.size, t3.size
    nt = n_modes + guard
    T2, T3 = np.meshgrid(t2, t3, indexing="ij")
    batch = BatchFrequencyEquation(params, T2.ravel(), T3.ravel(), joint, torsion=torsion)
    ic2 = np.unique(np.concatenate([np.arange(0, n2, coarse), [n2 - 1]]))
    ic3 = np.unique(np.concatenate([np.arange(0, n3, coarse), [n3 - 1]]))
    flat = np.arange(n2 * n3).reshape(n2, n3)
    omega = np.empty((n2 * n3, nt))
    fallback = 0
    if coarse == 1 or (ic2.size * ic3.size) >= 0.5 * n2 * n3:
        r = solve_frequencies(params, batch.theta2, batch.theta3, joint=joint, n_modes=nt, torsion=torsion,
                              batch=batch)
        omega[:] = r.omega
        fallback = r.fallback.size
    else:
        cidx = flat[np.ix_(ic2, ic3)].ravel()
        cb = BatchFrequencyEquation(params, batch.theta2[cidx], batch.theta3[cidx], joint, torsion=torsion)
        rc = solve_frequencies(params, cb.theta2, cb.theta3, joint=joint, n_modes=nt, torsion=torsion, batch=cb)
        guess = _interpolated_guess(rc.omega.reshape(ic2.size, ic3.size, nt), ic2, ic3, n2, n3).reshape(-1, nt)
        r = solve_frequencies(params, batch.theta2, batch.theta3, joint=joint, n_modes=nt, torsion=torsion,
                              batch=batch, guess=guess)
        omega[:] = r.omega
        fallback = r.fallback.size + rc.fallback.size
    V = shape_vectors(batch, omega).reshape(n2, n3, nt, -1)
    hz = (omega / (2.0 * math.pi)).reshape(n2, n3, nt)
    order = np.empty((n2, n3, nt), dtype=int)
    mac3 = np.empty((n2, max(n3 - 1, 0), nt))
    # rows tied together along theta2 at the first theta3
    first, _ = track_modes(V[:, 0])
    o, m = _track(V)
    for i in range(n2):
        order[i] = o[i][:, first[i]]
        mac3[i] = m[i][:, first[i]]
    sorted_mac = np.einsum("isnd,isnd->isn", V[:, :-1], V[:, 1:]) ** 2
    return WorkspaceMap(theta2=t2, theta3=t3, frequencies_hz=hz, order=order, mac_theta3=mac3,
                        sorted_mac_theta3=sorted_mac, n_modes=n_modes, fallback=int(fallback))
