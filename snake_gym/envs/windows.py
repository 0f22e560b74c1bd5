"""The one rule for the spatial frequency ``nu`` a pole with changes of diameter is climbed at.

Only the amplitude adapts as the robot climbs (curvature compliance), so one ``nu`` must wrap every diameter of
the pole.  For each diameter, the *window* ``[nu_low, nu_high]`` (rad/joint) is the range of ``nu`` at which
the placement (:func:`~snake_gym.kinematics.helix_for_pole` at that ``nu``) succeeds at every start phase the
environments draw (``k pi / 12``): below ``nu_low`` the narrow pole would need ``A > pi/2``, above ``nu_high``
the chain would not go round.  A pole is climbed :data:`WINDOW_FRACTION` of the way up the common window of
its diameters (:func:`climbing_nu`): the family's draws, and the tasks' ``nu=None``, which prefer the paper's
``nu`` where it lies in the window.

For the default robot on the table's grid (4-20 cm every 5 mm) the windows are read from the shipped table
(``snake_gym/envs/data/wrap_windows.json``, written by ``probes/wrap_windows.py`` with :func:`solve_window`);
any other diameter or robot is solved by the same bisection (about 45 s a diameter on a 2-core AMD EPYC, then
remembered for the process).
"""

from __future__ import annotations

import functools
import json
from pathlib import Path

import numpy as np

from snake_gym.placement import wrap_for_pole
from snake_gym.robot import SnakeRobotConfig

#: The shipped table of the spatial frequencies that wrap each diameter (``probes/wrap_windows.py``).
WRAP_WINDOWS_PATH = Path(__file__).with_name("data") / "wrap_windows.json"
#: The diameters the table covers (m): 4-20 cm every 5 mm.
WRAP_WINDOW_GRID_M = tuple(round(0.04 + 0.005 * k, 4) for k in range(33))
#: The start phases every context must wrap at (rad): the environments' default ``k pi / 12``.
CONTEXT_START_PHASES = tuple(k * np.pi / 12 for k in range(12))
#: Where in the common window of nu a pole with changes is climbed (0: the narrow pole's limit, 1: the wide
#: pole's).  The narrow pole's limit moves with the placement phase (at 10 -> 5 cm, 0.38 failed at 2 of 12
#: phases while 0.385, 0.83 of the way up the 0.36-0.39 window, wrapped all 12), so stay near the top.
WINDOW_FRACTION = 0.8
#: How closely :func:`solve_window` finds a window's edges (rad/joint), as the shipped table's.
WINDOW_TOLERANCE = 1e-4


def wraps_at_every_phase(diameter: float, nu: float, robot: SnakeRobotConfig | None = None,
                         phases=CONTEXT_START_PHASES) -> bool:
    """Whether the robot can be placed on a pole of ``diameter`` (m) at spatial frequency ``nu`` (rad/joint) at
    every one of ``phases`` (rad)."""
    robot = robot or SnakeRobotConfig()
    for phi in phases:
        try:
            wrap_for_pole(float(diameter), robot.module_length_m, robot.module_radius_m, n_joints=robot.n_joints,
                          nu=float(nu), phi=float(phi))
        except ValueError:
            return False
    return True


def solve_window(diameter: float, robot: SnakeRobotConfig | None = None, *, wraps=wraps_at_every_phase,
                 tolerance_rad: float = WINDOW_TOLERANCE) -> tuple[float, float] | None:
    """``(nu_low, nu_high)`` (rad/joint) wrapping ``diameter`` (m) at every start phase, solved by bisection to
    ``tolerance_rad`` (rad/joint) from the placement's own nu (along ``A = 3 nu``), or None if no nu wraps it.

    ``wraps(diameter, nu, robot)`` decides a point (:func:`wraps_at_every_phase`; tests pass a stand-in)."""
    from snake_gym.kinematics import helix_for_pole

    robot = robot or SnakeRobotConfig()
    try:
        own = helix_for_pole(diameter, robot.module_length_m, robot.module_radius_m, n_joints=robot.n_joints).nu
    except ValueError:
        return None
    if not wraps(diameter, own, robot):
        # The ray's own nu fails at some phase: a coarse scan for any nu that wraps at all of them.
        candidates = [nu for nu in np.linspace(0.05, 1.2, 47) if wraps(diameter, nu, robot)]
        if not candidates:
            return None
        own = candidates[len(candidates) // 2]

    def edge(good: float, bad: float) -> float:
        while abs(bad - good) > tolerance_rad:
            mid = 0.5 * (good + bad)
            good, bad = (mid, bad) if wraps(diameter, mid, robot) else (good, mid)
        return good

    return edge(own, 0.02), edge(own, float(np.pi / 2 - 1e-6))


@functools.lru_cache(maxsize=1)
def wrap_windows() -> dict[float, tuple[float, float] | None]:
    """The shipped table: diameter (m) -> ``(nu_low, nu_high)`` (rad/joint) wrapping it at every start phase,
    or None where no nu does (default robot)."""
    table = json.loads(WRAP_WINDOWS_PATH.read_text())["windows"]
    return {float(d): (None if w is None else (float(w[0]), float(w[1]))) for d, w in table.items()}


def _geometry(robot: SnakeRobotConfig | None) -> tuple[float, float, int]:
    """What a window depends on: the modules' length and radius (m) and the number of joints."""
    robot = robot or SnakeRobotConfig()
    return float(robot.module_length_m), float(robot.module_radius_m), int(robot.n_joints)


@functools.lru_cache(maxsize=256)
def _solved(diameter: float, geometry: tuple[float, float, int]) -> tuple[float, float] | None:
    length, radius, n_joints = geometry
    return solve_window(diameter, SnakeRobotConfig(module_length_m=length, module_radius_m=radius,
                                                   n_joints=n_joints))


def wrap_window(diameter: float, robot: SnakeRobotConfig | None = None) -> tuple[float, float] | None:
    """The window of ``nu`` (rad/joint) wrapping ``diameter`` (m) at every start phase, or None: the shipped
    table's for modules of the default robot's size on the table's grid, else :func:`solve_window`'s
    (remembered)."""
    key = round(float(diameter), 4)
    if _geometry(robot) == _geometry(None) and key in wrap_windows() and abs(key - float(diameter)) < 1e-9:
        return wrap_windows()[key]
    return _solved(float(diameter), _geometry(robot))


def common_window(diameters, robot: SnakeRobotConfig | None = None) -> tuple[float, float] | None:
    """The window of nu (rad/joint) that wraps every one of ``diameters`` (m) at every start phase, or None if
    they share none."""
    lows, highs = [], []
    for d in diameters:
        w = wrap_window(d, robot)
        if w is None:
            return None
        lows.append(w[0])
        highs.append(w[1])
    low, high = max(lows), min(highs)
    return (low, high) if low <= high else None


def climbing_nu(diameters, robot: SnakeRobotConfig | None = None, *, preferred_nu: float | None = None) -> float:
    """The nu (rad/joint) a pole of ``diameters`` (m) is climbed at: ``preferred_nu`` where it lies in their
    common window (:func:`common_window`), else :data:`WINDOW_FRACTION` up that window.

    The family draws with no preference; the pole tasks prefer the paper's set-up's
    :data:`~snake_gym.setups.TRANSITION_NU` (0.385), which the 10 and 5 cm window 0.3825-0.3886 holds.

    Raises:
        ValueError: they share no window (the message names the diameters).
    """
    diameters = tuple(float(d) for d in diameters)
    window = common_window(diameters, robot)
    if window is None:
        which = "both" if len(diameters) == 2 else "all of"
        raise ValueError(f"no single nu wraps {which} {diameters} m at every start phase with these modules (only A "
                         "adapts, so one nu must wrap every diameter); choose closer diameters")
    if preferred_nu is not None and window[0] <= preferred_nu <= window[1]:
        return float(preferred_nu)
    return window[0] + WINDOW_FRACTION * (window[1] - window[0])


__all__ = ["CONTEXT_START_PHASES", "WINDOW_FRACTION", "WRAP_WINDOWS_PATH", "WRAP_WINDOW_GRID_M", "climbing_nu",
           "common_window", "solve_window", "wrap_window", "wrap_windows", "wraps_at_every_phase"]
