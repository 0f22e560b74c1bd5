"""The back-end seam: N worlds' physics, a control period at a time (:class:`Physics`), and its MuJoCo CPU back
end, each world's ``mj_step`` on a pool of threads (:class:`ThreadedMujoco`).

A control period of N worlds, seen from the control loop (``snake_gym.vector``'s batched end, issue 37):

1. every world's command law gives its commanded gait, ``alpha_cmd`` (N x 3: ``phi, A, nu``;
   :meth:`SnakePoleEnv.begin_command <snake_gym.envs.snake_pole_env.SnakePoleEnv.begin_command>`);
2. :meth:`Physics.begin` sets a world's controls from it (the helix's joint targets, clipped to the joint
   range) and runs the hold's schedule (the hand closes, follows, lets go);
3. :meth:`Physics.step` runs one control period of every world begun, calling ``on_end(i)`` as world ``i``'s
   ends;
4. :meth:`Physics.end_period` gives world ``i``'s :class:`PeriodEnd`: its encoder reading at the period's end
   (n_joints angles, with the encoder noise and a feedback latency's delay), whether its physics diverged, and
   what the reward, the success and the fall detector read (:class:`~snake_gym.truth.SimTruth`).

Everything else (the filter, the monitors, the reward, the observation) is the loop's, on arrays across worlds
(:func:`snake_gym.control_loop.end_steps`).  So a back end that steps many worlds as arrays, on a GPU (MJX,
MuJoCo Warp), fills these four calls and nothing else changes; what it must give and what it costs in fidelity
is in docs/speed.md ("A GPU back end").  This module's back end is the CPU one: a world's
:class:`~snake_gym.sim.SnakePoleSim` does each part (``begin_step``, ``physics``, ``end_step``, ``unstable``,
``truth``), and the periods run on threads, where MuJoCo lets go of the GIL.  ``tests/test_physics.py`` checks
that N worlds stepped through it are the worlds stepped one by one, bit for bit.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np

from snake_gym.sim import SnakePoleSim
from snake_gym.truth import SimTruth
from snake_gym.workers import Workers

__all__ = ["PeriodEnd", "Physics", "ThreadedMujoco", "end_period"]


class PeriodEnd(NamedTuple):
    """How a world's control period ended (:meth:`Physics.end_period`).

    Attributes:
        theta: the encoders' reading (rad, ``(n_joints,)``).
        unstable: the physics diverged (the state is no longer the robot's).
        truth: the world's truth at the period's end; None where it diverged.
    """

    theta: np.ndarray
    unstable: bool
    truth: SimTruth | None


@runtime_checkable
class Physics(Protocol):
    """N worlds' physics, one control period at a time (the module docstring has the order of the calls).

    Worlds are named by their index ``0 .. num_worlds - 1``.  The worlds begun (:meth:`begin`) since the last
    :meth:`step` are the ones it steps, so that worlds whose episodes ended (and are being reset) sit a period
    out.  A back end may start a world's period as soon as it is begun (the CPU one does, so that one world's
    physics runs while the next world's command is computed) or step them all as one in :meth:`step` (a GPU
    one would); either way :meth:`step` returns once every begun world's period has ended."""

    num_worlds: int

    def begin(self, i: int, alpha_cmd: np.ndarray) -> None:
        """Set world ``i``'s controls for the coming period from its commanded gait (``(3,)``: ``phi, A, nu``;
        the helix's joint targets, clipped to the joint range) and run the hold's schedule."""

    def step(self, on_end: Callable[[int], None] | None = None) -> None:
        """One control period of every world begun since the last step; ``on_end(i)`` is called in this thread
        as world ``i``'s ends (all at the end, for a back end that steps them as one).  An error in a world's
        period (or in ``on_end``) is raised once every world's period has ended."""

    def end_period(self, i: int) -> PeriodEnd:
        """End world ``i``'s period: its encoders' reading, whether it diverged, and its truth (privileged:
        what the reward, the success and the fall read, never the policy)."""


class ThreadedMujoco:
    """The MuJoCo CPU back end of :class:`Physics`: world ``i`` is ``sim(i)``, a
    :class:`~snake_gym.sim.SnakePoleSim` (asked for at every call: an environment may rebuild its world at a
    reset), and its periods run on ``pool``'s threads and the calling thread (:class:`~snake_gym.workers.Workers`,
    whose jobs must all be this back end's while a step is under way).  A world's period starts on the pool as
    soon as it is begun.

    Args:
        sim: world ``i``'s simulator, for ``i`` in ``range(num_worlds)``.
        num_worlds: how many worlds.
        pool: the threads (shared with its owner, which closes it).
        physics: per world index, what runs its period (default ``sim(i).physics``): a vector environment
            passes its worlds' own ``physics``, which time themselves.
    """

    def __init__(self, sim: Callable[[int], SnakePoleSim], num_worlds: int, pool: Workers,
                 physics: Callable[[int], Callable[[], None]] | None = None):
        self._sim = sim
        self.num_worlds = int(num_worlds)
        self.pool = pool
        self._physics = physics
        self._begun = 0

    def begin(self, i: int, alpha_cmd: np.ndarray) -> None:
        """World ``i``'s controls (:meth:`SnakePoleSim.begin_step <snake_gym.sim.SnakePoleSim.begin_step>`), and
        its period handed to the threads."""
        sim = self._sim(i)
        sim.begin_step(alpha_cmd)
        self.pool.submit(self._physics(i) if self._physics is not None else sim.physics, ("period", i))
        self._begun += 1

    def step(self, on_end: Callable[[int], None] | None = None) -> None:
        """Wait for every begun world's period (this thread runs periods too while none has ended), calling
        ``on_end(i)`` as each ends (:meth:`Physics.step`)."""
        pool, error = self.pool, None
        while self._begun:
            try:
                (_, i), err = pool.wait()
            except BaseException as interrupt:  # noqa: BLE001 -- Ctrl-C while waiting: wait on, then raise
                error = error or interrupt
                continue
            self._begun -= 1
            error = error or err
            if error is None and on_end is not None:
                try:
                    on_end(i)
                except BaseException as err:  # noqa: BLE001 -- raised once every period has ended
                    error = err
        if error is not None:
            raise error

    def end_period(self, i: int) -> PeriodEnd:
        """World ``i``'s :func:`end_period`."""
        return end_period(self._sim(i))


def end_period(sim: SnakePoleSim) -> PeriodEnd:
    """End a world's control period on the CPU: its encoders read (:meth:`SnakePoleSim.end_step
    <snake_gym.sim.SnakePoleSim.end_step>`), and its truth unless the physics diverged."""
    theta = sim.end_step()
    if sim.unstable:
        return PeriodEnd(theta, True, None)
    return PeriodEnd(theta, False, sim.truth())
