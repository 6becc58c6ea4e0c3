"""The public solvers of both planes, :func:`solve_modes` and :func:`solve_vertical_modes`: the gravity and sag
dispatch, above the planes' gravity-free solvers and the gravity modules (imports run one way: the planes never
import this module, nor gravity)."""

from __future__ import annotations

import math

import numpy as np

from ._validation import check_in_range, check_int_in_range
from .gravity import solve_gravity_modes
from .joints import Joint, PlanarJoint
from .modes import MAX_MODES, ModeSet
from .modes import solve_modes as horizontal_modes
from .parameters import ArmParameters
from .preloaded import MAX_GRAVITY
from .vertical import VerticalModeSet
from .vertical import solve_vertical_modes as inplane_modes
from .vertical_sag import solve_vertical_sag_modes

__all__ = ["solve_modes", "solve_vertical_modes"]


def solve_modes(
    params: ArmParameters,
    *,
    theta2: float,
    theta3: float,
    joint: Joint,
    n_modes: int = 4,
    torsion: bool = True,
    guess: np.ndarray | None = None,
    gravity: float = 0.0,
    coupling: bool = False,
    sag: bool = False,
    shoulder=None,
    elbow=None,
) -> ModeSet:
    """The ``n_modes`` lowest horizontal system modes of the arm at one configuration.

    Parameters
    ----------
    params : ArmParameters
        The arm.
    theta2 : float
        Shoulder angle from the vertical axis [rad], 0..pi (pinned-spring: sin(theta2) >= 1e-3).
    theta3 : float
        Relative elbow angle [rad], -pi..pi (0: links collinear).
    joint : Clamped or PinnedSpring
        Joint-1 model.
    n_modes : int, optional
        Number of modes, 1..60.
    torsion : bool, optional
        Include link-2 torsion (default); ``False`` is the paper's Table 3 variant.
    guess : array_like, optional
        Circular frequencies of a nearby configuration [rad/s] (e.g. the previous step of a
        sweep) to seed the brackets; every seeded bracket is checked with the
        Wittrick-Williams count, and the cold search is used where a check fails.
    gravity : float, optional
        Gravitational acceleration [m/s^2], 0 .. 100. Default 0: no gravity, the model exactly
        as without this option. Above 0: each link's out-of-plane bending carries the axial
        preload of the weights beyond the section (its geometric stiffness, docs/model.md
        section 12; :func:`modal.gravity.solve_gravity_modes`); the modes are those about the
        undeformed configuration.
    coupling : bool, optional
        With gravity: add the links' bending-torsion coupling under the weights' in-plane moment
        (exact, docs/model.md 12.3). Default False.
    sag : bool, optional
        With gravity: linearize about the exact static sag (12.4; implies the coupling). Default
        False.
    shoulder, elbow : Clamped or SpringHinge, optional
        With ``sag=True``: joints 2 and 3 in the plane (default rigid, ``None``). A servo spring
        turns statically by the weights' moment over K, and the modes are those at the turned
        angles (:class:`modal.gravity.SaggedState`).

    Returns
    -------
    ModeSet
        Frequencies ascending, none missed or duplicated, shapes mass-normalized. With gravity a
        :class:`modal.gravity.GravityModeSet` (its ``stiffness_matrix`` includes the geometric
        stiffness).

    Raises
    ------
    ValueError, TypeError
        For a bad argument, naming it, its value and the accepted range; with gravity, also for
        a preload beyond the members' limit or a statically unstable configuration.

    Examples
    --------
    >>> import math
    >>> from modal import ArmParameters, PinnedSpring, solve_modes
    >>> m = solve_modes(ArmParameters.preset("paper"), theta2=math.pi / 2, theta3=math.radians(30),
    ...                 joint=PinnedSpring(K1=100.0), n_modes=4)
    >>> m.n_modes, bool(np.all(np.diff(m.frequencies_hz) > 0))
    (4, True)
    """
    check_int_in_range("n_modes", n_modes, 1, MAX_MODES)
    check_in_range("gravity", gravity, 0.0, 100.0, unit="m/s^2")
    if gravity > 0.0:
        return solve_gravity_modes(params, theta2=theta2, theta3=theta3, joint=joint, n_modes=n_modes,
                                   torsion=torsion, guess=guess, gravity=gravity, coupling=coupling, sag=sag,
                                   shoulder=shoulder, elbow=elbow)
    # gravity-free: the plane's solver (which refuses the gravity-only options by name)
    return horizontal_modes(params, theta2=theta2, theta3=theta3, joint=joint, n_modes=n_modes, torsion=torsion,
                            guess=guess, coupling=coupling, sag=sag, shoulder=shoulder, elbow=elbow)


def solve_vertical_modes(
    params: ArmParameters,
    *,
    theta3: float,
    shoulder: PlanarJoint,
    elbow: PlanarJoint,
    n_modes: int = 4,
    guess: np.ndarray | None = None,
    gravity: float = 0.0,
    theta2: float | None = None,
    sag: bool = False,
) -> VerticalModeSet:
    """The ``n_modes`` lowest in-plane (vertical) system modes of the arm at one elbow angle.

    The parallel of :func:`modal.solve_modes` for the vertical subsystem. No root is missed (the
    Wittrick-Williams count on the planar frame's exact dynamic stiffness), near-double roots
    are separated as in the horizontal solver, and the shapes are mass-normalized with the
    in-plane inner product. Without gravity theta2 does not enter; with ``gravity > 0`` the links
    carry their weight's axial preload (its geometric stiffness, docs/model.md 10.9), which depends
    on theta2.

    Parameters
    ----------
    params : ArmParameters
        The arm; the vertical fields (EI2v, EI3v, EA2, EA3, Icv, Itipv, J2, J3) have defaults.
    theta3 : float
        Relative elbow angle [rad], -pi..pi (0: links collinear; positive turns link 3
        counter-clockwise about the plane's normal e_z).
    shoulder, elbow : Clamped or SpringHinge
        Joint 2 and joint 3. ``SpringHinge(K=0)`` is a free hinge: its rigid mode is returned
        at 0 Hz among the first modes.
    n_modes : int, optional
        Number of modes, 1..60.
    guess : array_like, optional
        Circular frequencies of a nearby configuration [rad/s] to seed the brackets (checked by
        the count; the cold search is used where a check fails).
    gravity : float, optional
        Gravitational acceleration [m/s^2], 0 .. 100. Default 0: no gravity, theta2 not used and
        the model exactly as without this option. Above 0: the axial preload of each link (the
        weights of the link beyond x and of the bodies it carries, along the link) adds the
        geometric stiffness ``int N w'^2``; the modes are those about the undeformed
        configuration (the static sag is not in them).
    theta2 : float, optional
        Link 2's angle from the upward vertical [rad], 0..pi (0: link 2 standing, pi: hanging);
        required when ``gravity > 0``. Link 3 is at ``theta2 - theta3`` from the vertical.
    sag : bool, optional
        With gravity: the modes about the exact static sag instead (curved, prestressed links and
        the servo joints' static turns; :func:`modal.vertical_sag.solve_vertical_sag_modes`,
        docs/model.md 12.6). Default False.

    Returns
    -------
    VerticalModeSet
        With gravity a :class:`PreloadedVerticalModeSet` (its ``stiffness_matrix`` includes the
        geometric stiffness); with ``sag=True`` a :class:`modal.vertical_sag.SaggedVerticalModeSet`.

    Raises
    ------
    ValueError, TypeError
        For a bad argument, naming it, its value and the accepted range; with gravity, also for a
        configuration that gravity makes statically unstable (e.g. a soft shoulder holding the arm
        upright: the preload's stiffness -10.5 N m/rad beats K2 below about 10.5 N m/rad).

    Examples
    --------
    >>> import math
    >>> from modal import ArmParameters, Clamped, SpringHinge
    >>> m = solve_vertical_modes(ArmParameters.preset(), theta3=math.radians(90), shoulder=Clamped(),
    ...                          elbow=Clamped(), n_modes=4)
    >>> [round(float(f), 5) for f in m.frequencies_hz]     # docs/model.md's reference table
    [1.99866, 3.86732, 34.05611, 60.16915]
    >>> bool(np.allclose(m.mass_matrix, np.eye(4), atol=1e-9))
    True
    >>> g = solve_vertical_modes(ArmParameters.preset(), theta3=math.radians(90), shoulder=SpringHinge(K=100.0),
    ...                          elbow=Clamped(), n_modes=2, gravity=9.81, theta2=0.0)
    >>> s = solve_vertical_modes(ArmParameters.preset(), theta3=math.radians(90), shoulder=SpringHinge(K=100.0),
    ...                          elbow=Clamped(), n_modes=2)
    >>> round(100 * float(g.frequencies_hz[0] / s.frequencies_hz[0] - 1), 2)   # link 2 standing: f1 falls by 9 %
    -9.27
    """
    if sag is not True:  # the plane's solver, its checks (a sag that is not a bool refused there by name)
        return inplane_modes(params, theta3=theta3, shoulder=shoulder, elbow=elbow, n_modes=n_modes, guess=guess,
                             gravity=gravity, theta2=theta2, sag=sag)
    check_int_in_range("n_modes", n_modes, 1, MAX_MODES)
    if theta2 is not None:
        check_in_range("theta2", theta2, 0.0, math.pi, unit="rad")
    check_in_range("gravity", gravity, 0.0, MAX_GRAVITY, unit="m/s^2")
    if not gravity > 0.0 or theta2 is None:
        raise ValueError(f"sag=True needs gravity > 0 and theta2 (got gravity = {gravity!r} m/s^2, theta2 = "
                         f"{theta2!r})")
    return solve_vertical_sag_modes(params, theta2=theta2, theta3=theta3, shoulder=shoulder, elbow=elbow,
                                    gravity=gravity, n_modes=int(n_modes))
