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
between its points they are interpolated from the two neighbours, and the ``nu`` drawn from them is checked to
wrap every diameter at every start phase (solved exactly where it does not).  Other modules are solved by the
same bisection (about 45 s a diameter on a 2-core AMD EPYC, then remembered for the process).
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


def _between_table_points(diameter: float) -> tuple[float, float] | None:
    """For the default modules, the window between the table's two grid points either side of ``diameter``
    (m), interpolated linearly edge by edge; None where ``diameter`` is outside the grid or a neighbour has no
    window."""
    grid = WRAP_WINDOW_GRID_M
    if not grid[0] < diameter < grid[-1]:
        return None
    k = int((diameter - grid[0]) // 0.005)
    below, above = wrap_windows()[grid[k]], wrap_windows()[grid[k + 1]]
    if below is None or above is None:
        return None
    w = (diameter - grid[k]) / (grid[k + 1] - grid[k])
    return below[0] + w * (above[0] - below[0]), below[1] + w * (above[1] - below[1])


def wrap_window(diameter: float, robot: SnakeRobotConfig | None = None, *, exact: bool = False
                ) -> tuple[float, float] | None:
    """The window of ``nu`` (rad/joint) wrapping ``diameter`` (m) at every start phase, or None.  For modules
    of the default robot's size: the shipped table's on its grid, and between its points (unless ``exact``)
    the two neighbours' windows interpolated (the edges move smoothly with the diameter; :func:`climbing_nu`
    checks the ``nu`` it draws from one).  Otherwise :func:`solve_window`'s, remembered (about 45 s a
    diameter)."""
    diameter = float(diameter)
    if _on_table(diameter, robot):
        return wrap_windows()[round(diameter, 4)]
    if _geometry(robot) == _geometry(None) and not exact:
        between = _between_table_points(diameter)
        if between is not None:
            return between
    return _solved(diameter, _geometry(robot))


def _on_table(diameter: float, robot: SnakeRobotConfig | None) -> bool:
    key = round(float(diameter), 4)
    return _geometry(robot) == _geometry(None) and key in wrap_windows() and abs(key - float(diameter)) < 1e-9


def common_window(diameters, robot: SnakeRobotConfig | None = None, *, exact: bool = False
                  ) -> tuple[float, float] | None:
    """The window of nu (rad/joint) that wraps every one of ``diameters`` (m) at every start phase
    (:func:`wrap_window`'s, ``exact`` as there), or None if they share none."""
    lows, highs = [], []
    for d in diameters:
        w = wrap_window(d, robot, exact=exact)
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
    tabled = all(_on_table(d, robot) for d in diameters)
    if preferred_nu is not None and not tabled:  # off the table: whether it wraps is a direct question
        if all(wraps_at_every_phase(d, preferred_nu, robot) for d in diameters):
            return float(preferred_nu)
        preferred_nu = None
    nu = _fraction_up(diameters, common_window(diameters, robot), preferred_nu)
    if not tabled and not all(wraps_at_every_phase(d, nu, robot) for d in diameters):
        nu = _fraction_up(diameters, common_window(diameters, robot, exact=True), None)  # interpolated too far
    return nu


def _fraction_up(diameters, window, preferred_nu) -> float:
    if window is None:
        which = "both" if len(diameters) == 2 else "all of"
        raise ValueError(f"no single nu wraps {which} {diameters} m at every start phase with these modules (only A "
                         "adapts, so one nu must wrap every diameter); choose closer diameters")
    if preferred_nu is not None and window[0] <= preferred_nu <= window[1]:
        return float(preferred_nu)
    return window[0] + WINDOW_FRACTION * (window[1] - window[0])


__all__ = ["CONTEXT_START_PHASES", "WINDOW_FRACTION", "WRAP_WINDOWS_PATH", "WRAP_WINDOW_GRID_M", "climbing_nu",
           "common_window", "solve_window", "wrap_window", "wrap_windows", "wraps_at_every_phase"]
