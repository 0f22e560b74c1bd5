"""Domain randomisation: a new robot and world drawn at every reset, from the environment's own generator.

Each field of :class:`DomainRandomization` is a ``(low, high)`` range drawn uniformly per episode, or ``None``
to keep the environment's nominal value.  The ranges are assumptions, not measurements of a real robot: they
are meant to cover what the simulation leaves uncertain (method.md section 1; ``snake_gym/robot.py`` marks
which nominal values are tuned or assumed).

==========================  ===============  ================================================================
field                       default range    what it changes
==========================  ===============  ================================================================
``friction``                0.7 - 1.3        sliding friction of modules and pole (nominal 1.0 is assumed)
``servo_gain_scale``        0.75 - 1.25      servo stiffness kp (nominal 20 N m/rad is tuned)
``module_mass_scale``       0.9 - 1.1        mass of every module
``encoder_noise_rad``       0.005 - 0.02     standard deviation of the encoder noise (the filter still
                                             assumes the nominal value, as on a robot)
``feedback_rate_hz``        16 - 25          command and feedback rate (the paper's "about 20 Hz"); the
                                             period is rounded to whole physics steps
``feedback_latency_s``      0 - 0.01         age of the joint angles when they reach the filter; rounded to
                                             whole physics steps
``pole_diameter``           ``None``         the pole's diameter (m); PoleClimb only
==========================  ===============  ================================================================

A reset of a randomised world rebuilds the MuJoCo model and settles it afresh: it takes about 20-30 ms, against
0.2 ms for a nominal world's reset that restores a remembered settled state, and 0.07-0.26 s when it draws a
pole diameter, whose wrapping helix is then solved anew (measured on this project's machine;
``scripts/benchmark.py`` times the first two).  The drawn values replace the environment's ``friction``,
``encoder_noise`` and ``control_dt``: the ranges are absolute, not scale factors of those.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from snake_gym.robot import MAX_FRICTION
from snake_gym.sim import SimConfig
from snake_gym.world import ENCODER_NOISE_RANGE

#: What each range must lie within: (test, in words).
_VALID = {
    "friction": (lambda v: 0 < v <= MAX_FRICTION, f"in (0, {MAX_FRICTION:g}]"),
    "servo_gain_scale": (lambda v: v > 0, "above 0"),
    "module_mass_scale": (lambda v: v > 0, "above 0"),
    "encoder_noise_rad": ENCODER_NOISE_RANGE,
    "feedback_rate_hz": (lambda v: 0 < v <= 500, "in (0, 500] Hz (a period of at least one physics step)"),
    "feedback_latency_s": (lambda v: v >= 0, "at or above 0 s"),
    "pole_diameter": (lambda v: v > 0, "above 0 m"),
}


@dataclass(frozen=True)
class DomainRandomization:
    """Ranges to draw per episode (``None``: keep the nominal value); see the module docstring."""

    friction: tuple[float, float] | None = (0.7, 1.3)
    servo_gain_scale: tuple[float, float] | None = (0.75, 1.25)
    module_mass_scale: tuple[float, float] | None = (0.9, 1.1)
    encoder_noise_rad: tuple[float, float] | None = (0.005, 0.02)
    feedback_rate_hz: tuple[float, float] | None = (16.0, 25.0)
    feedback_latency_s: tuple[float, float] | None = (0.0, 0.01)
    pole_diameter: tuple[float, float] | None = None

    def __post_init__(self):
        for f in dataclasses.fields(self):
            bounds = getattr(self, f.name)
            if bounds is None:
                continue
            try:
                lo, hi = (float(v) for v in bounds)
            except (TypeError, ValueError):
                raise ValueError(f"domain_randomization.{f.name} must be None or a (low, high) pair of numbers, "
                                 f"got {bounds!r}") from None
            if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
                raise ValueError(f"domain_randomization.{f.name} must be a finite (low, high) range with "
                                 f"low <= high, got {bounds!r}")
            ok, valid = _VALID[f.name]
            if not (ok(lo) and ok(hi)):
                raise ValueError(f"domain_randomization.{f.name} must lie {valid}, got {bounds!r}")

    def sample(self, rng: np.random.Generator, config: SimConfig) -> tuple[SimConfig, float | None]:
        """Draw one world from ``config``: ``(new config, drawn pole diameter or None)``.

        The pole diameter is returned rather than applied, because only the task knows how to build its pole.
        One uniform number is drawn per field, in field order, even for a field that is ``None``, so that
        changing or switching off one range does not change what the others draw.
        """
        u = rng.random(len(dataclasses.fields(self)))
        draws = {}
        for f, u_i in zip(dataclasses.fields(self), u):
            bounds = getattr(self, f.name)
            draws[f.name] = None if bounds is None else float(bounds[0] + (bounds[1] - bounds[0]) * u_i)
        robot = config.robot
        robot_changes = {}
        if draws["friction"] is not None:
            robot_changes["friction"] = draws["friction"]
        if draws["servo_gain_scale"] is not None:
            robot_changes["kp_nm_per_rad"] = robot.kp_nm_per_rad * draws["servo_gain_scale"]
        if draws["module_mass_scale"] is not None:
            robot_changes["module_mass_kg"] = robot.module_mass_kg * draws["module_mass_scale"]
        changes = {"robot": dataclasses.replace(robot, **robot_changes)}
        if draws["encoder_noise_rad"] is not None:
            changes["encoder_noise_rad"] = draws["encoder_noise_rad"]
        dt = config.physics_dt_s
        control_dt = config.control_dt_s
        if draws["feedback_rate_hz"] is not None:
            control_dt = max(1, round(1.0 / draws["feedback_rate_hz"] / dt)) * dt
            changes["control_dt_s"] = control_dt
        latency = config.feedback_latency_s if draws["feedback_latency_s"] is None else draws["feedback_latency_s"]
        # Under a period in any case (a faster rate may have shortened it below the nominal latency).
        changes["feedback_latency_s"] = min(round(latency / dt), round(control_dt / dt) - 1) * dt
        return dataclasses.replace(config, **changes), draws["pole_diameter"]
