"""Episode contexts: the world of one episode (its pole, its hold, its length), and the distributions drawn from.

Every snake_gym environment is one class, :class:`~snake_gym.envs.snake_pole_env.SnakePoleEnv`, driven by a
:class:`ContextDistribution`; at each reset it draws an :class:`EpisodeContext` (``self.np_random``), builds
(or takes from its cache) the world it describes, and reports it in ``info["context"]``.  The nine task ids are
fixed contexts (:data:`NAMED_CONTEXTS`; PoleHeld's hold start is drawn), ``SnakeGym/PoleFamily-v0`` draws
from :data:`FAMILY_SPLITS`' ``"train"`` distribution, and ``reset(options={"context": c})`` fixes one episode's.
Domain randomisation (the robot, friction, sensing) is a separate argument and draws on top of any context.

The family's distributions (lengths in m, times in s; ``U(a, b)`` uniform):

=====================  ===================================================================================
split                  what it draws (each kind with equal probability)
=====================  ===================================================================================
``train``              on diameters ``5, 6, ..., 15 cm`` (:data:`TRAIN_DIAMETERS_M`):
                       *constant*: a pole of one diameter, episode ``U(10, 20)``;
                       *step*: an ordered pair of different diameters (narrowing or widening) that one
                       ``nu`` wraps (:func:`common_window`), the change at ``U(1.15, 1.45)``, episode
                       ``U(35, 55)``; *taper*: the same pairs, over ``U(0.25, 0.75)``, episode ``U(45, 65)``;
                       *held*: a constant pole and a person's hand on link 0 from ``U(2, 6)`` for ``U(2, 4)``,
                       episode ``U(12, 20)``
``test_interpolation`` the same kinds and ranges on diameters ``5.5, 6.5, ..., 14.5 cm``
                       (:data:`INTERPOLATION_DIAMETERS_M`), which ``train`` never draws
``test_pipe``          *inside a pipe*, which no other split draws: a constant pipe of inner diameter
                       ``24, 26, ..., 32 cm`` (:data:`PIPE_SPLIT_DIAMETERS_M`), episode ``U(10, 20)``; a step or
                       a taper between two different bores of ``24, 26, 28, 30 cm`` at ``nu`` 0.20, as
                       ``train``'s (the change at ``U(1.15, 1.45)``, taper ``U(0.25, 0.75)``, episodes
                       ``U(35, 55)`` and ``U(45, 65)``)
``test_extrapolation`` *outside*: a constant pole of 4-4.5 or 16-20 cm, or a step or taper between a diameter
                       inside 5-15 cm and one outside it, where one ``nu`` wraps both;
                       *two changes*: two steps on one pole (three training diameters, the first at
                       ``U(1.15, 1.35)``, the second ``U(0.4, 0.6)`` above it), episode ``U(55, 75)``;
                       *held at a change*: a step of training diameters and a hand from ``U(16, 24)`` s,
                       when the paper's controllers are near the change, for ``U(2, 4)``, episode ``U(45, 65)``
=====================  ===================================================================================

The robot starts 0.4 m up on a constant pole and 0.3 m up below a change, which begins at least
:data:`MIN_CHANGE_HEIGHT_M` up: the tallest placement of any split's start diameter, at any ``nu`` of its window,
reaches 1.096 m (measured at each diameter's window ends and middle, at the 12 start phases), and a change the
robot spans at its start would leave no task.  On a constant pole it is placed along
the ray ``A = 3 nu`` (``nu=None``, as ``PoleClimb``); a pole with changes is climbed at one ``nu`` (only ``A``
adapts), ``WINDOW_FRACTION`` of the way up the window that wraps all its diameters at every start phase,
read from the shipped table (``snake_gym/envs/data/wrap_windows.json``, ``probes/wrap_windows.py``), so no
draw has to solve for it.  Poles reach 3 m above their last change (4 m when constant), more than any
controller here climbs in twice the longest episode.  Pipes (``test_pipe`` and the pipe tasks) differ: a
constant pipe is placed along ``A = 5 nu`` (:func:`~snake_gym.kinematics.helix_for_pipe`), a pipe with changes
at :data:`PIPE_TRANSITION_NU` (0.20, not from the table, which covers poles), and its tallest placement below a
change reaches 0.773 m (30 cm, at the 12 start phases).
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from snake_gym.hand import HumanHand
from snake_gym.hold import HOLD_GRIPS, HoldConfig
from snake_gym.placement import wrap_for_pole
from snake_gym.pole import DEFAULT_SHOULDER_M, PipeProfile, PoleProfile
from snake_gym.robot import SnakeRobotConfig
from snake_gym.setups import (
    TAPER_LENGTH_M,
    TRANSITION_NU,
    TRANSITION_START_HEIGHT_M,
    TRANSITION_STEP_M,
)

#: The shipped table of the spatial frequencies that wrap each diameter (``probes/wrap_windows.py``).
WRAP_WINDOWS_PATH = Path(__file__).with_name("data") / "wrap_windows.json"
#: The diameters the table covers (m): 4-20 cm every 5 mm.
WRAP_WINDOW_GRID_M = tuple(round(0.04 + 0.005 * k, 4) for k in range(33))
#: The start phases every context must wrap at (rad): the environments' default ``k pi / 12``.
CONTEXT_START_PHASES = tuple(k * np.pi / 12 for k in range(12))
#: Where in the common window of nu a pole with changes is climbed (0: the narrow pole's limit, 1: the wide
#: pole's), here and by :func:`snake_gym.envs.pole_transition.common_nu`.  The narrow pole's limit moves with the
#: placement phase (at 10 -> 5 cm, 0.38 failed at 2 of 12 phases while 0.385, 0.83 of the way up the 0.36-0.39
#: window, wrapped all 12), so stay near the top.
WINDOW_FRACTION = 0.8
#: The lowest change the family draws (m): above every placement's span (the module docstring), and the named
#: tasks' 1.15 m.
MIN_CHANGE_HEIGHT_M = 1.15
#: Height of the pole above its last change (m: more than any gait climbs in the default episode), and of a
#: constant pole of the family (m).
POLE_ABOVE_CHANGE_M = 3.0
FAMILY_CONSTANT_POLE_M = 4.0
#: Where the robot starts (m, its lowest point): on a constant pole, and below a change.
CONSTANT_START_HEIGHT_M = 0.4
#: One control period at the slowest feedback rate a drawn world may have (s): a hold must release this long
#: before the episode ends.
LONGEST_PERIOD_S = 1.0 / 16.0

#: The pipe tasks' inner diameters (m): a constant 26 cm (about a 10-inch pipe's bore), and 30 <-> 24 cm
#: for the changes, inside the bores the robot grips (:data:`snake_gym.kinematics.PIPE_GRIP_RANGE_M`).
PIPE_CLIMB_DIAMETER_M = 0.26
PIPE_CHANGE_DIAMETERS_M = (0.30, 0.24)
#: The spatial frequency (rad/joint) a pipe with a change is climbed at: 0.20 wraps 24 and 30 cm at every start
#: phase with ``A`` 4.6-4.7 ``nu`` at 30 cm and 7.0-7.2 ``nu`` at 24 cm (0.19-0.22 all wrap both; at the
#: higher end the 30 cm amplitude nears ``A = 4 nu``, below which the grip weakens: ``PIPE_AMPLITUDE_PER_NU``).
PIPE_TRANSITION_NU = 0.20

TRAIN_DIAMETERS_M = tuple(round(0.05 + 0.01 * k, 4) for k in range(11))
INTERPOLATION_DIAMETERS_M = tuple(round(0.055 + 0.01 * k, 4) for k in range(10))
#: Diameters outside the training band (m) for the extrapolation split (those the table says wrap).
OUTSIDE_DIAMETERS_M = (0.04, 0.045, 0.16, 0.17, 0.18, 0.19, 0.20)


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


@functools.lru_cache(maxsize=1)
def wrap_windows() -> dict[float, tuple[float, float] | None]:
    """The shipped table: diameter (m) -> ``(nu_low, nu_high)`` (rad/joint) wrapping it at every start phase,
    or None where no nu does (default robot)."""
    table = json.loads(WRAP_WINDOWS_PATH.read_text())["windows"]
    return {float(d): (None if w is None else (float(w[0]), float(w[1]))) for d, w in table.items()}


def _window_of(diameter: float) -> tuple[float, float] | None:
    windows = wrap_windows()
    key = round(float(diameter), 4)
    if key not in windows:
        raise ValueError(f"{diameter} m is not on the wrap table's grid (4-20 cm every 5 mm)")
    return windows[key]


def common_window(diameters) -> tuple[float, float] | None:
    """The window of nu (rad/joint) that wraps every one of ``diameters`` (m, on the table's grid) at every
    start phase, or None if they share none."""
    lows, highs = [], []
    for d in diameters:
        w = _window_of(d)
        if w is None:
            return None
        lows.append(w[0])
        highs.append(w[1])
    low, high = max(lows), min(highs)
    return (low, high) if low <= high else None


def climbing_nu(diameters) -> float:
    """The nu (rad/joint) a pole of ``diameters`` is climbed at: :data:`WINDOW_FRACTION` up their common window.

    Raises:
        ValueError: they share no window (or a diameter is off the table's grid).
    """
    window = common_window(diameters)
    if window is None:
        raise ValueError(f"no single nu wraps all of {tuple(diameters)} m at every start phase")
    return window[0] + WINDOW_FRACTION * (window[1] - window[0])


# --------------------------------------------------------------------------------------------- the context
@dataclass(frozen=True)
class EpisodeContext:
    """The world of one episode: what the robot climbs, what holds it, and for how long.

    Attributes:
        pole: the pole's profile (:class:`~snake_gym.pole.PoleProfile`; its changes of diameter are the goal), or
            a pipe's (:class:`~snake_gym.pole.PipeProfile`: the robot climbs inside, its inner diameter).
        duration_s: the episode's time limit (s of simulated time; truncation, never in the observation).
        hold: a hand that holds the robot (:class:`~snake_gym.hold.HoldConfig`: grip, link, start, duration), or
            None.
        start_height_m: the robot's lowest point at placement (m).
        nu: the spatial frequency the robot is placed with and keeps (rad/joint); None solves it with the
            amplitude (only on a constant pole).
    """

    pole: PoleProfile
    duration_s: float
    hold: HoldConfig | None = None
    start_height_m: float = CONSTANT_START_HEIGHT_M
    nu: float | None = None

    def __post_init__(self):
        if not isinstance(self.pole, PoleProfile):
            raise ValueError(f"pole must be a PoleProfile, got {self.pole!r}")
        for name, ok in (("duration_s", lambda v: v > 0), ("start_height_m", lambda v: v >= 0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                    or not ok(value):
                raise ValueError(f"context {name} must be a finite {'positive time' if name == 'duration_s' else 'height >= 0'}, got {value!r}")
        if self.nu is not None and not (isinstance(self.nu, (int, float)) and 0 < self.nu < math.pi / 2):
            raise ValueError(f"context nu must be None or in (0, pi/2) rad/joint, got {self.nu!r}")
        if self.nu is None and self.changes:
            raise ValueError("a pole with a change of diameter needs the context's nu (only A adapts, so one nu must "
                             "wrap every diameter; climbing_nu() gives one)")
        if self.hold is not None:
            if self.pole.inside:
                raise ValueError("context hold must be None inside a pipe (no hand reaches a robot in one here)")
            if not isinstance(self.hold, HoldConfig):
                raise ValueError(f"context hold must be a HoldConfig or None, got {self.hold!r}")
            release = self.hold.start_s + self.hold.duration_s + LONGEST_PERIOD_S
            if self.duration_s <= release:
                raise ValueError(f"context duration_s = {self.duration_s} s must exceed the hold's release plus one "
                                 f"control period ({release:g} s)")

    # ------------------------------------------------------------------ what it is
    @property
    def changes(self) -> tuple[tuple[float, float, float, float], ...]:
        """The pole's changes of diameter, bottom up: ``(z_start, z_end, d_below, d_above)`` (m)."""
        z, d = self.pole.height_m, self.pole.diameter_m
        return tuple((z[i], z[i + 1], d[i], d[i + 1]) for i in range(len(z) - 1) if d[i] != d[i + 1])

    @property
    def diameters(self) -> tuple[float, ...]:
        """The pole's diameters (m), bottom up, each stretch once."""
        out = [self.pole.diameter_m[0]]
        for *_, d_above in self.changes:
            out.append(d_above)
        return tuple(out)

    @property
    def goal_height_m(self) -> float | None:
        """The height the centre of mass must pass (m): the top of the last change, or None on a constant pole."""
        return self.changes[-1][1] if self.changes else None

    @property
    def kind(self) -> str:
        """``constant``, ``step``, ``taper`` or ``changes`` (several), with ``+hold`` when a hand holds, and ``pipe ``
        before it inside a pipe."""
        changes = self.changes
        if not changes:
            kind = "constant"
        elif len(changes) > 1:
            kind = "changes"
        else:
            kind = "step" if changes[0][1] - changes[0][0] <= DEFAULT_SHOULDER_M + 1e-12 else "taper"
        return ("pipe " if self.pole.inside else "") + kind + ("+hold" if self.hold is not None else "")

    def with_duration(self, duration_s: float) -> EpisodeContext:
        """The same world for ``duration_s`` seconds."""
        return dataclasses.replace(self, duration_s=float(duration_s))

    def describe(self) -> str:
        """One line: ``step 10.0->5.0 cm at 1.15 m, 30 s`` and so on."""
        cm = "->".join(f"{100 * d:.1f}" for d in self.diameters)
        where = ", ".join(f"{z0:.2f}-{z1:.2f} m" for z0, z1, *_ in self.changes)
        text = f"{self.kind.split('+')[0]} {cm} cm" + (f" at {where}" if where else "")
        if self.pole.inside:
            text = text.replace(" cm", " cm inner", 1)
        if self.hold is not None:
            text += f", {self.hold.grip} from {self.hold.start_s:.2f} s for {self.hold.duration_s:.2f} s"
        return text + f", {self.duration_s:g} s"

    # ------------------------------------------------------------------ as data
    def to_dict(self) -> dict:
        """Plain data (JSON-able), read back by :meth:`from_dict`."""
        out = {"pole": {"height_m": list(self.pole.height_m), "diameter_m": list(self.pole.diameter_m)},
               "duration_s": self.duration_s, "start_height_m": self.start_height_m, "nu": self.nu, "hold": None}
        if self.pole.inside:  # a pole's dict stays as it was; a pipe's says so, and how many staves its wall has
            out["pole"]["inside"] = True
            out["pole"]["staves"] = self.pole.staves
        if self.hold is not None:
            out["hold"] = dataclasses.asdict(self.hold)
        return out

    @classmethod
    def from_dict(cls, data: dict) -> EpisodeContext:
        """The context a :meth:`to_dict` describes (a ``ValueError`` names a missing or unknown key)."""
        from snake_gym.envs.arguments import config_arg

        if not isinstance(data, dict):
            raise ValueError(f"a context must be an EpisodeContext, a dict of its fields or a name, got {data!r}")
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown or "pole" not in data or "duration_s" not in data:
            raise ValueError(f"a context dict needs 'pole' and 'duration_s' and may have {sorted(known)}; got "
                             f"{sorted(data)}")
        pole = data["pole"]
        if isinstance(pole, dict):
            inside = pole.get("inside", False)
            unknown = sorted(set(pole) - {"height_m", "diameter_m", "inside", "staves"})
            if unknown or not isinstance(inside, bool) or ("staves" in pole and not inside):
                raise ValueError(f"a context's pole dict has 'height_m', 'diameter_m' and optionally 'inside' (True "
                                 f"for a pipe) and, for a pipe, 'staves'; got {pole!r}")
            shape = (tuple(pole.get("height_m", ())), tuple(pole.get("diameter_m", ())))
            pole = PipeProfile(*shape, **({"staves": pole["staves"]} if "staves" in pole else {})) if inside \
                else PoleProfile(*shape)
        hold = config_arg("context hold", data.get("hold"), HoldConfig)
        return cls(pole=pole, duration_s=data["duration_s"], hold=hold,
                   start_height_m=data.get("start_height_m", CONSTANT_START_HEIGHT_M), nu=data.get("nu"))


def constant_context(diameter_m: float, duration_s: float, *, height_m: float = FAMILY_CONSTANT_POLE_M,
                     hold: HoldConfig | None = None, start_height_m: float = CONSTANT_START_HEIGHT_M,
                     nu: float | None = None, pipe: bool = False) -> EpisodeContext:
    """A constant pole of ``diameter_m`` (m), ``height_m`` tall; with ``pipe``, a pipe of that inner diameter."""
    profile = PipeProfile if pipe else PoleProfile
    return EpisodeContext(profile.constant(diameter_m, height_m), duration_s, hold=hold,
                          start_height_m=start_height_m, nu=nu)


def change_context(diameters, change_height_m: float, duration_s: float, *, length_m: float = DEFAULT_SHOULDER_M,
                   nu: float | None = None, hold: HoldConfig | None = None,
                   start_height_m: float = TRANSITION_START_HEIGHT_M, top_m: float | None = None,
                   pipe: bool = False) -> EpisodeContext:
    """A pole whose diameter changes ``diameters[0] -> diameters[1] -> ...`` (m): the first change begins at
    ``change_height_m``, each lasts ``length_m`` (a scalar or one per change; the 2 cm shoulder of a step by
    default) and the next begins 0.5 m after the previous ends unless ``change_height_m`` is a sequence of
    starts.  The pole ends ``top_m`` up (default :data:`POLE_ABOVE_CHANGE_M` above the last change).  ``nu``
    None: :func:`climbing_nu` of the diameters (for a pole only: the table covers poles).  With ``pipe``, the
    diameters are a pipe's inner ones, and ``nu`` must be given (:data:`PIPE_TRANSITION_NU` wraps 24-30 cm)."""
    diameters = tuple(float(d) for d in diameters)
    n = len(diameters) - 1
    if n < 1:
        raise ValueError(f"a change needs at least two diameters, got {diameters}")
    lengths = (float(length_m),) * n if np.ndim(length_m) == 0 else tuple(float(v) for v in length_m)
    starts = [float(change_height_m)] if np.ndim(change_height_m) == 0 else [float(v) for v in change_height_m]
    while len(starts) < n:
        starts.append(starts[-1] + lengths[len(starts) - 1] + 0.5)
    if len(lengths) != n or len(starts) != n:
        raise ValueError(f"{n} change(s) need {n} lengths and starts, got {lengths} and {starts}")
    z, d = [0.0], [diameters[0]]
    for i in range(n):
        z += [starts[i], starts[i] + lengths[i]]
        d += [diameters[i], diameters[i + 1]]
    z.append(z[-1] + POLE_ABOVE_CHANGE_M if top_m is None else float(top_m))
    d.append(diameters[-1])
    if nu is None:
        if pipe:
            raise ValueError("a pipe with a change of diameter needs nu (the wrap table covers poles); "
                             f"PIPE_TRANSITION_NU = {PIPE_TRANSITION_NU} wraps 24-30 cm")
        nu = climbing_nu(diameters)
    profile = PipeProfile if pipe else PoleProfile
    return EpisodeContext(profile(tuple(z), tuple(d)), duration_s, hold=hold, start_height_m=start_height_m,
                          nu=float(nu))


# --------------------------------------------------------------------------------------------- distributions
class ContextDistribution:
    """Where an environment's contexts come from: :meth:`sample` draws one from a generator.

    Subclasses: :class:`FixedContext`, :class:`DrawnHoldStart`, :class:`FamilyDistribution`.  ``name`` is how
    tables and ``info`` call it; :meth:`fixed_worlds` lists the worlds of a distribution that has a finite few
    (checked at every start phase when an environment is built), None for one that draws them.
    """

    name = "contexts"

    def sample(self, rng: np.random.Generator) -> EpisodeContext:
        """Draw one episode's context with ``rng`` (the environment's ``np_random``); subclasses implement it."""
        raise NotImplementedError

    def fixed_worlds(self) -> tuple[EpisodeContext, ...] | None:
        """The finite few worlds this distribution draws from, or None (the default) for one that draws its worlds."""
        return None

    def scaled(self, factor: float) -> ContextDistribution:
        """The same distribution with every episode ``factor`` times as long (the twice-duration rows)."""
        return _Scaled(self, factor)

    def __repr__(self):
        return f"{type(self).__name__}({self.name!r})"


@dataclass(frozen=True, repr=False)
class FixedContext(ContextDistribution):
    """Always the same context."""

    context: EpisodeContext
    name: str = "fixed"

    def sample(self, rng) -> EpisodeContext:
        """The fixed context (``rng`` is not used)."""
        return self.context

    def fixed_worlds(self):
        """The one world: ``(context,)``."""
        return (self.context,)


@dataclass(frozen=True, repr=False)
class DrawnHoldStart(ContextDistribution):
    """A fixed context whose hold starts at a time drawn uniformly from ``[low, high]`` (s), as PoleHeld's;
    ``low == high`` draws nothing."""

    context: EpisodeContext
    low: float
    high: float
    name: str = "drawn hold start"

    def __post_init__(self):
        if self.context.hold is None:
            raise ValueError("DrawnHoldStart needs a context with a hold")
        if not (0 <= self.low <= self.high):
            raise ValueError(f"hold start range must be 0 <= low <= high, got ({self.low}, {self.high})")
        # The latest start must still leave the episode time after the release (the context checks it).
        dataclasses.replace(self.context, hold=dataclasses.replace(self.context.hold, start_s=self.high))

    def sample(self, rng) -> EpisodeContext:
        """The context with its hold's ``start_s`` drawn uniformly from ``[low, high]`` (s; ``low`` when they
        are equal, drawing nothing from ``rng``)."""
        start = self.low if self.high == self.low else float(self.low + (self.high - self.low) * rng.random())
        return dataclasses.replace(self.context, hold=dataclasses.replace(self.context.hold, start_s=start))

    def fixed_worlds(self):
        """The one world, ``(context,)``: the drawn hold start is set at reset, not in the world."""
        return (self.context,)  # the hold's start is set at reset, not in the world


@dataclass(frozen=True, repr=False)
class _Scaled(ContextDistribution):
    base: ContextDistribution
    factor: float

    @property
    def name(self):
        return f"{self.base.name} x{self.factor:g}"

    def sample(self, rng):
        context = self.base.sample(rng)
        return context.with_duration(context.duration_s * self.factor)

    def fixed_worlds(self):
        worlds = self.base.fixed_worlds()
        return None if worlds is None else tuple(c.with_duration(c.duration_s * self.factor) for c in worlds)


def _uniform(rng, low: float, high: float) -> float:
    return float(low + (high - low) * rng.random())


def _hand(start_s: float, duration_s: float) -> HoldConfig:
    return HoldConfig(link=0, grip="hand", start_s=start_s, duration_s=duration_s, hand=HumanHand())


@functools.cache
def _pairs(diameters: tuple[float, ...], others: tuple[float, ...] | None = None) -> tuple[tuple[float, float], ...]:
    """Ordered pairs of different diameters (both from ``diameters``, or one from each of ``diameters`` and
    ``others``) that one nu wraps, both ways."""
    if others is None:
        candidates = [(a, b) for a in diameters for b in diameters if a != b]
    else:
        candidates = [p for a in diameters for b in others for p in ((a, b), (b, a))]
    return tuple(p for p in candidates if common_window(p) is not None)


@functools.cache
def _triples(diameters: tuple[float, ...]) -> tuple[tuple[float, float, float], ...]:
    return tuple((a, b, c) for a in diameters for b in diameters for c in diameters
                 if a != b and b != c and common_window((a, b, c)) is not None)


#: The kinds of each split of the family, drawn with equal probability.
FAMILY_KINDS = {"train": ("constant", "step", "taper", "held"),
                "test_interpolation": ("constant", "step", "taper", "held"),
                "test_extrapolation": ("outside", "two changes", "held at a change"),
                "test_pipe": ("pipe constant", "pipe step", "pipe taper")}
#: The ``test_pipe`` split's bores (m): constant pipes, and the changes' (between any two of the first four, which
#: ``PIPE_TRANSITION_NU`` wraps at every start phase: ``tests/test_context.py``).
PIPE_SPLIT_DIAMETERS_M = (0.24, 0.26, 0.28, 0.30, 0.32)
PIPE_SPLIT_CHANGE_DIAMETERS_M = (0.24, 0.26, 0.28, 0.30)


@dataclass(frozen=True, repr=False)
class FamilyDistribution(ContextDistribution):
    """One split of the family (the table in this module's docstring): ``"train"``, ``"test_interpolation"``,
    ``"test_extrapolation"`` or ``"test_pipe"`` (inside a pipe)."""

    split: str = "train"

    def __post_init__(self):
        if self.split not in FAMILY_KINDS:
            raise ValueError(f"the family's splits are {sorted(FAMILY_KINDS)}, got {self.split!r}")

    @property
    def name(self):
        """The split's name (``split``), as tables and ``info`` call the distribution."""
        return self.split

    def _diameters(self) -> tuple[float, ...]:
        return INTERPOLATION_DIAMETERS_M if self.split == "test_interpolation" else TRAIN_DIAMETERS_M

    def sample(self, rng) -> EpisodeContext:
        """Draw a kind of the split (:data:`FAMILY_KINDS`, equally likely), then its diameters, change heights,
        taper length, hold and duration as the module docstring's table gives."""
        kinds = FAMILY_KINDS[self.split]
        kind = kinds[int(rng.integers(len(kinds)))]
        diameters = self._diameters()
        pick = lambda options: options[int(rng.integers(len(options)))]
        if kind == "pipe constant":
            return constant_context(pick(PIPE_SPLIT_DIAMETERS_M), _uniform(rng, 10.0, 20.0), pipe=True)
        if kind in ("pipe step", "pipe taper"):
            bores = PIPE_SPLIT_CHANGE_DIAMETERS_M
            pair = pick([(a, b) for a in bores for b in bores if a != b])
            height = _uniform(rng, MIN_CHANGE_HEIGHT_M, MIN_CHANGE_HEIGHT_M + 0.3)
            if kind == "pipe step":
                return change_context(pair, height, _uniform(rng, 35.0, 55.0), nu=PIPE_TRANSITION_NU, pipe=True)
            return change_context(pair, height, _uniform(rng, 45.0, 65.0), length_m=_uniform(rng, 0.25, 0.75),
                                  nu=PIPE_TRANSITION_NU, pipe=True)
        if kind == "constant":
            return constant_context(pick(diameters), _uniform(rng, 10.0, 20.0))
        if kind == "held":
            start, length = _uniform(rng, 2.0, 6.0), _uniform(rng, 2.0, 4.0)
            return constant_context(pick(diameters), _uniform(rng, 12.0, 20.0), hold=_hand(start, length))
        if kind in ("step", "taper"):
            pair = pick(_pairs(diameters))
            height = _uniform(rng, MIN_CHANGE_HEIGHT_M, MIN_CHANGE_HEIGHT_M + 0.3)
            if kind == "step":
                return change_context(pair, height, _uniform(rng, 35.0, 55.0))
            return change_context(pair, height, _uniform(rng, 45.0, 65.0), length_m=_uniform(rng, 0.25, 0.75))
        if kind == "outside":
            outside = tuple(d for d in OUTSIDE_DIAMETERS_M if _window_of(d) is not None)
            which = int(rng.integers(3))
            if which == 0:
                return constant_context(pick(outside), _uniform(rng, 10.0, 20.0))
            pair = pick(_pairs(TRAIN_DIAMETERS_M, outside))
            height = _uniform(rng, MIN_CHANGE_HEIGHT_M, MIN_CHANGE_HEIGHT_M + 0.3)
            if which == 1:
                return change_context(pair, height, _uniform(rng, 35.0, 55.0))
            return change_context(pair, height, _uniform(rng, 45.0, 65.0), length_m=_uniform(rng, 0.25, 0.75))
        if kind == "two changes":
            triple = pick(_triples(TRAIN_DIAMETERS_M))
            first = _uniform(rng, MIN_CHANGE_HEIGHT_M, MIN_CHANGE_HEIGHT_M + 0.2)
            second = first + DEFAULT_SHOULDER_M + _uniform(rng, 0.4, 0.6)
            return change_context(triple, (first, second), _uniform(rng, 55.0, 75.0))
        # held at a change
        pair = pick(_pairs(TRAIN_DIAMETERS_M))
        hold = _hand(_uniform(rng, 16.0, 24.0), _uniform(rng, 2.0, 4.0))
        return change_context(pair, _uniform(rng, MIN_CHANGE_HEIGHT_M, MIN_CHANGE_HEIGHT_M + 0.3),
                              _uniform(rng, 45.0, 65.0), hold=hold)


#: The family's distributions by name.
FAMILY_SPLITS = {split: FamilyDistribution(split) for split in FAMILY_KINDS}


# --------------------------------------------------------------------------------------------- named contexts
def _named() -> dict[str, ContextDistribution]:
    climb = constant_context(0.10, 10.0, height_m=2.5)
    # The step's pole ends 3 m above where the step begins, the taper's 3 m above its end (as in v0).
    step = dict(nu=TRANSITION_NU, change_height_m=TRANSITION_STEP_M, top_m=TRANSITION_STEP_M + POLE_ABOVE_CHANGE_M)
    taper = dict(nu=TRANSITION_NU, change_height_m=TRANSITION_STEP_M, length_m=TAPER_LENGTH_M,
                 top_m=TRANSITION_STEP_M + TAPER_LENGTH_M + POLE_ABOVE_CHANGE_M)
    return {
        "PoleClimb": FixedContext(climb, "PoleClimb"),
        "PoleTransition": FixedContext(change_context((0.10, 0.05), duration_s=30.0, **step), "PoleTransition"),
        "PoleTaper": FixedContext(change_context((0.10, 0.05), duration_s=40.0, **taper), "PoleTaper"),
        "PoleHeld": DrawnHoldStart(constant_context(0.10, 10.0, height_m=2.5, hold=_hand(3.0, 3.0)), 3.0, 5.0,
                                   "PoleHeld"),
        "PoleWidening": FixedContext(change_context((0.05, 0.10), duration_s=30.0, **step), "PoleWidening"),
        "PoleWideningTaper": FixedContext(change_context((0.05, 0.10), duration_s=40.0, **taper),
                                          "PoleWideningTaper"),
        "PipeClimb": FixedContext(constant_context(PIPE_CLIMB_DIAMETER_M, 10.0, height_m=2.5, pipe=True),
                                  "PipeClimb"),
        "PipeTransition": FixedContext(change_context(PIPE_CHANGE_DIAMETERS_M, duration_s=30.0, pipe=True,
                                                      **{**step, "nu": PIPE_TRANSITION_NU}), "PipeTransition"),
        "PipeWidening": FixedContext(change_context(PIPE_CHANGE_DIAMETERS_M[::-1], duration_s=30.0, pipe=True,
                                                    **{**step, "nu": PIPE_TRANSITION_NU}), "PipeWidening"),
    }


#: The tasks as contexts (PoleHeld's hold start drawn from 3-5 s), by name; each is also an id: the six pole
#: tasks ``SnakeGym/<name>-v1``, the pipe tasks ``SnakeGym/<name>-v0`` (:data:`snake_gym.TASK_IDS`).
NAMED_CONTEXTS: dict[str, ContextDistribution] = _named()
#: The names of the named contexts round a pole (the six the family's splits are made of), and inside a pipe
#: (which no split draws: held out of the family's training altogether).
POLE_CONTEXT_NAMES = tuple(name for name, c in NAMED_CONTEXTS.items() if not c.fixed_worlds()[0].pole.inside)
PIPE_CONTEXT_NAMES = tuple(name for name in NAMED_CONTEXTS if name not in POLE_CONTEXT_NAMES)


def context_distribution(value) -> ContextDistribution:
    """``value`` as a :class:`ContextDistribution`: one already, an :class:`EpisodeContext` (fixed), a dict of a
    context's fields (fixed), or a name from :data:`NAMED_CONTEXTS` or :data:`FAMILY_SPLITS`.

    Raises:
        ValueError: anything else (the message lists the names).
    """
    if isinstance(value, ContextDistribution):
        return value
    if isinstance(value, EpisodeContext):
        return FixedContext(value)
    if isinstance(value, dict):
        return FixedContext(EpisodeContext.from_dict(value))
    if isinstance(value, str):
        if value in NAMED_CONTEXTS:
            return NAMED_CONTEXTS[value]
        if value in FAMILY_SPLITS:
            return FAMILY_SPLITS[value]
    raise ValueError(f"contexts must be a ContextDistribution, an EpisodeContext, a dict of its fields, or one of "
                     f"{sorted(NAMED_CONTEXTS) + sorted(FAMILY_SPLITS)}; got {value!r}")


def episode_context(value) -> EpisodeContext:
    """``value`` (an :class:`EpisodeContext`, a dict of its fields, or the name of a fixed named context) as a
    context, for ``reset(options={"context": value})``."""
    if isinstance(value, EpisodeContext):
        return value
    if isinstance(value, dict):
        return EpisodeContext.from_dict(value)
    if isinstance(value, str) and isinstance(NAMED_CONTEXTS.get(value), FixedContext):
        return NAMED_CONTEXTS[value].context
    raise ValueError(f"options['context'] must be an EpisodeContext, a dict of its fields or one of "
                     f"{sorted(k for k, v in NAMED_CONTEXTS.items() if isinstance(v, FixedContext))}; got {value!r}")


__all__ = [
    "CONTEXT_START_PHASES",
    "FAMILY_SPLITS",
    "HOLD_GRIPS",
    "NAMED_CONTEXTS",
    "PIPE_CONTEXT_NAMES",
    "PIPE_SPLIT_DIAMETERS_M",
    "POLE_CONTEXT_NAMES",
    "ContextDistribution",
    "DrawnHoldStart",
    "EpisodeContext",
    "FamilyDistribution",
    "FixedContext",
    "change_context",
    "climbing_nu",
    "common_window",
    "constant_context",
    "context_distribution",
    "episode_context",
    "wrap_windows",
    "wraps_at_every_phase",
]
