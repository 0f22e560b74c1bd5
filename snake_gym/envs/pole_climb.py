"""``SnakeGym/PoleClimb-v0``: climb a pole of constant diameter."""

from __future__ import annotations

import dataclasses

from snake_gym.envs.arguments import real_arg
from snake_gym.envs.snake_pole_env import SnakePoleEnv
from snake_gym.pole import PoleProfile
from snake_gym.sim import SnakePoleSim


class PoleClimbEnv(SnakePoleEnv):
    """Climb a vertical pole of constant diameter (Rollinson & Choset 2013, experiment IV-A).

    ## Description

    The snake starts wrapped round the pole, 0.4 m above the ground, head down, and is scored for climbing
    without letting go, using little energy and staying within its torque limits.  Actions, observations,
    reward terms and episode end are those of :class:`~snake_gym.envs.snake_pole_env.SnakePoleEnv`.

    ## Success

    ``info["is_success"]``: the centre of mass has risen ``success_climb`` (m) above where it settled at
    reset, and the robot has not fallen.  The paper's curvature + position compliance
    (``action_from_offsets(PAPER_RHO_A, PAPER_RHO_PHI)``) climbs about 2 cm/s here, so it succeeds within the
    default 10 s.

    ## Arguments

    | name | type | default | meaning |
    |---|---|---|---|
    | ``pole_diameter`` | float | 0.10 | pole diameter (m); the default robot wraps 0.05-0.15 m (and up to ~0.20) |
    | ``episode_duration`` | float | 10.0 | time limit (s) |
    | ``success_climb`` | float | 0.15 | climb (m) that counts as success |

    and every argument of :class:`~snake_gym.envs.snake_pole_env.SnakePoleEnv`.  With
    ``domain_randomization=DomainRandomization(pole_diameter=(low, high))`` the diameter is drawn per episode
    (both ends are checked at every start phase when the environment is built, about 2 s).

    ## Version History

    * v0: initial release.
    """

    def __init__(self, pole_diameter: float = 0.10, *, episode_duration: float = 10.0,
                 success_climb: float = 0.15, **kwargs):
        self.pole_diameter = real_arg("pole_diameter", pole_diameter, lambda v: v > 0, "a positive diameter (m)")
        self.success_climb = real_arg("success_climb", success_climb, lambda v: v > 0, "a positive height (m)")
        super().__init__(PoleProfile.constant(self.pole_diameter), episode_duration=episode_duration, **kwargs)

    def _placement_error(self, err: ValueError) -> str:
        return f"pole_diameter = {self.pole_diameter} m cannot be wrapped: {err}"

    def _check_pole_randomization(self, bounds) -> None:
        # Both ends of the range, at every start phase (whether a diameter can be wrapped depends on the phase;
        # within one phase the reachable diameters form one interval, so the ends stand for the range).
        for diameter in bounds:
            try:
                sim = SnakePoleSim(dataclasses.replace(self._nominal, pole=self._pole_with_diameter(diameter)))
                for phi0 in self._start_phases():
                    sim.check_placement(phi0)
            except ValueError as err:
                raise ValueError(f"domain_randomization.pole_diameter = {bounds}: {diameter} m cannot be "
                                 f"wrapped at every start phase: {err}") from None

    def _pole_with_diameter(self, diameter: float) -> PoleProfile:
        return PoleProfile.constant(diameter)

    def _task_step(self, truth) -> bool:
        return truth.com_height_m - self._height0 >= self.success_climb
