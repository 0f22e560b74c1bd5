"""An environment's built worlds: :class:`WorldCache`, the simulations of the contexts it has drawn, kept with
their placements and settled states for the contexts it draws again.

A world is a :class:`~snake_gym.world.SimConfig`: the robot, rates and noise every world of an environment
shares, with one context's pole, hold, start height and ``nu`` (:meth:`WorldCache.key`).  Building one costs
about 20 ms plus its placement, and it holds about 1 MB.  Which worlds are cached never changes an episode, only
the time a reset takes.
"""

from __future__ import annotations

import collections
import dataclasses

from snake_gym.envs.context import EpisodeContext
from snake_gym.kinematics import PlacementError
from snake_gym.sim import SimConfig, SnakePoleSim

#: How many worlds (pole, hold, start) an environment keeps built, with their placements and settled states,
#: for the contexts it draws again: a world costs about 1 MB, and rebuilding one about 20 ms plus its placement.
WORLD_CACHE_SIZE = 32


def placement_error(context: EpisodeContext, err: ValueError, where: str = "") -> ValueError:
    """The error for a context the robot cannot be placed in: a :class:`~snake_gym.kinematics.PlacementError`
    reworded by its reason (its fields kept), any other ``ValueError`` as a placement failure; ``where`` (such
    as ``"at start phase 0.262 rad: "``) goes before the cause."""
    noun = context.pole.noun
    if not isinstance(err, PlacementError):
        return ValueError(f"the robot cannot be placed on this {noun} ({context.describe()}): {where}{err}")
    if err.reason == "above top":
        return err.reworded(f"start height {context.start_height_m} m puts the robot above the {noun}: {where}{err}")
    if err.reason == "across change":
        return err.reworded(f"the {noun}'s change must be above the robot's placement ({context.describe()}): "
                            f"{where}{err}")
    return err.reworded(f"the robot cannot be placed on this {noun} ({context.describe()}): {where}{err}")


class WorldCache:
    """The built worlds of one environment, the least recently used dropped past :attr:`size`.

    Args:
        size: how many worlds to keep (at least 1 is always kept).
        build_phase_rad: the phase every world is built placed at (rad; the environment's fixed start phase, or
            0): the model's reference pose comes from that first placement and changes the last bits of what
            follows, so an episode must not depend on which phase a world happened to be built at.
    """

    def __init__(self, size: int = WORLD_CACHE_SIZE, build_phase_rad: float = 0.0):
        self.size = size
        self.build_phase_rad = float(build_phase_rad)
        self._worlds: collections.OrderedDict[SimConfig, SnakePoleSim] = collections.OrderedDict()

    @staticmethod
    def key(base: SimConfig, context: EpisodeContext) -> SimConfig:
        """The world of ``context`` on ``base``'s robot and rates: the placement phase and the hold's times are
        left at fixed values (they are set at reset, not in the world)."""
        hold = context.hold
        if hold is not None:
            hold = dataclasses.replace(hold, start_s=0.0, duration_s=1.0)
        return dataclasses.replace(base, pole=context.pole, nu=context.nu, start_height_m=context.start_height_m,
                                   hold=hold, phi0=0.0)

    def get(self, key: SimConfig, context: EpisodeContext) -> SnakePoleSim:
        """The simulation of world ``key`` (of ``context``), from the cache or built.

        Raises:
            PlacementError: the robot cannot be placed in it (reworded by :func:`placement_error`).
        """
        sim = self._worlds.get(key)
        if sim is not None:
            self._worlds.move_to_end(key)
            return sim
        try:
            sim = SnakePoleSim(dataclasses.replace(key, phi0=self.build_phase_rad))
        except ValueError as err:
            raise placement_error(context, err) from None
        self._worlds[key] = sim
        while len(self._worlds) > max(self.size, 1):
            self._worlds.popitem(last=False)
        return sim

    def __len__(self) -> int:
        return len(self._worlds)


__all__ = ["WORLD_CACHE_SIZE", "WorldCache", "placement_error"]
