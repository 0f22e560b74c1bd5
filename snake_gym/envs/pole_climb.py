"""``SnakeGym/PoleClimb-v0``: climb a pole of constant diameter."""

from __future__ import annotations

import numpy as np

from snake_gym.envs.snake_pole_env import SnakePoleEnv
from snake_gym.pole import PoleProfile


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
    ``domain_randomization=DomainRandomization(pole_diameter=(low, high))`` the diameter is drawn per episode.

    ## Version History

    * v0: initial release.
    """

    def __init__(self, pole_diameter: float = 0.10, *, episode_duration: float = 10.0,
                 success_climb: float = 0.15, **kwargs):
        if not (np.isfinite(pole_diameter) and pole_diameter > 0):
            raise ValueError(f"pole_diameter must be positive and finite (m), got {pole_diameter!r}")
        if not (np.isfinite(success_climb) and success_climb > 0):
            raise ValueError(f"success_climb must be positive and finite (m), got {success_climb!r}")
        self.pole_diameter, self.success_climb = float(pole_diameter), float(success_climb)
        super().__init__(PoleProfile.constant(self.pole_diameter), episode_duration=episode_duration, **kwargs)

    def _check_pole_randomization(self) -> None:
        pass  # the ends of the range are checked when the first world is drawn; see _pole_with_diameter

    def _pole_with_diameter(self, diameter: float) -> PoleProfile:
        return PoleProfile.constant(diameter)

    def _task_step(self, truth, info: dict) -> bool:
        return info["climb_height"] >= self.success_climb
