"""Many worlds in one process: a Gymnasium vector environment that steps its worlds on a pool of threads.

    envs = gym.make_vec("SnakeGym/PoleFamily-v1", num_envs=8, vectorization_mode="vector_entry_point")

Every registered id has this class as its ``vector_entry_point`` (``gym.make_vec``'s default mode for them).
:class:`SnakePoleVectorEnv` holds ``num_envs`` environments of one id, each with its own MuJoCo model and data,
its own ``np_random`` and its own filter, and steps them on ``num_threads`` threads of this process (by default
as many as the cores it may use).  MuJoCo's bindings release the GIL inside ``mj_step``, so while one thread
integrates a world's physics another runs the Python around a step (the filter, the monitors, the reward, the
truth); only that Python is serialised.  A thread takes the next world that has not been stepped yet, so a
world that resets (a new context builds a world: about 24 ms, 97 ms while its placements are first solved,
``scripts/benchmark.py``) does not hold the others back.

**The same episodes.**  A world is exactly an environment made with ``gym.make(id, **kwargs)``: world ``i``
after ``reset(seed=s)`` plays bit for bit what that environment plays after ``reset(seed=s + i)``, through its
autoresets, whatever the number of threads (``tests/test_vector.py`` checks it against Gymnasium's
``SyncVectorEnv`` for N = 1, 2 and 5, with domain randomisation and with the family's drawn contexts).  Nothing
is shared between worlds but the thread that happens to step them.

**Gymnasium's semantics.**  ``autoreset_mode`` is Gymnasium's (:class:`gymnasium.vector.AutoresetMode`):
``NEXT_STEP`` (default, as ``SyncVectorEnv``): the step after a world's episode ended resets it, returning
its first observation with reward 0 and both flags False, and ignores that world's action; ``SAME_STEP``: the
ending step resets at once, its last observation and info in ``info["final_obs"]`` and ``info["final_info"]``
(what stable-baselines3 expects, :class:`snake_gym.sb3.ThreadVecEnv`); ``DISABLED``: the caller resets with
``reset(options={"reset_mask": mask})``.  ``info`` is Gymnasium's dict of arrays, each key ``k`` with its
mask ``"_k"`` (the same arrays ``SyncVectorEnv`` builds, built per key rather than per world and key).
``render()`` returns the frame of one world, ``render_world`` (default 0): only that world is made with
``render_mode``, and its resets run in the calling thread, which owns its GL context.  ``max_episode_steps``
is kept as ``gym.make`` keeps it (a ``TimeLimit`` on each world).

**Errors.**  An exception in a world's step (or Ctrl-C during one) is raised once every job handed out has
ended; the worlds are then at different points of the step, so stepping again raises ``ResetNeeded`` until
every world has been reset (:meth:`~SnakePoleVectorEnv.reset`, at once or by masks).

**What it costs** (``scripts/benchmark.py``, docs/speed.md): steps per second and memory per added world
against one environment and SB3's ``SubprocVecEnv`` at the same N.

**Ending the steps together.**  From :data:`BATCHED_END_FROM` worlds (:attr:`SnakePoleVectorEnv.batched_end`),
the worlds' steps end together: each world's command law begins its period on the back-end seam
(:class:`snake_gym.physics.Physics`; here :class:`~snake_gym.physics.ThreadedMujoco`, the MuJoCo CPU back end on
these threads), each world's Python up to its filter runs as its period ends, then every world's filter steps
as one stack (:func:`snake_gym.control_loop.end_steps`, :func:`snake_gym.estimation.stacked.step_filters`),
then each world's reward, observation and info.  Below it each world's whole Python after its physics runs as
soon as that physics has ended, beside the others' physics: at a few worlds, running the rest of it beside the
physics saves more than stacking the filters (``scripts/benchmark.py``'s ``batched_end_gain``, docs/speed.md).
Both give every world the same episode, bit for bit.

**Where a GPU back end would plug in.**  The steps that end together talk to the physics only through
:class:`~snake_gym.physics.Physics`: begin a world's period from its commanded gait, step every begun world,
end a world's period (its encoders' reading, whether it diverged, its truth).  A batched back end such as MJX
or MuJoCo Warp (which step many worlds of one model on a GPU) would fill those calls; docs/speed.md says what
it needs (one model topology for every world) and what it would cost.
"""

from __future__ import annotations

import contextlib
import sys
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any, NamedTuple

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from snake_gym.control_loop import end_steps
from snake_gym.physics import ThreadedMujoco
from snake_gym.workers import Workers, available_cores  # noqa: F401  (available_cores: public here too)

#: How long a thread may hold the GIL before another that waits for it may take it, while a vector env steps
#: (s; Python's default is 0.005).  A thread that comes back from ``mj_step`` waits for the GIL until the
#: thread in Python lets it go; shorter turns let it start its next world sooner (``scripts/benchmark.py``
#: measures the effect).  Restored after each step.
SWITCH_INTERVAL_S = 0.0001
#: The fewest worlds whose steps end together by default (:attr:`SnakePoleVectorEnv.batched_end`): below it
#: waiting for every world's physics costs more than the stacked filters save (docs/speed.md, on 2 cores).
BATCHED_END_FROM = 16
#: How many vector envs are stepping now, and the switch interval to restore when none is.
_TURNS = [0, 0.005]
_TURNS_LOCK = threading.Lock()


def _batch_values(values: list, n: int) -> Any:
    """One info key's values of all ``n`` worlds, batched as Gymnasium's ``VectorEnv._add_info`` batches them."""
    first = values[0]
    kind = type(first)
    if kind is float or kind is bool or kind is int or isinstance(first, np.number):
        return np.array(values, dtype=kind)
    if kind is dict:
        return batch_infos(values, n)
    if isinstance(first, np.ndarray):
        return np.stack(values).astype(first.dtype, copy=False)
    array = np.empty(n, dtype=object)
    for i, value in enumerate(values):
        array[i] = value  # element by element: a tuple must stay one element
    return array


def batch_infos(infos: Sequence[dict], n: int | None = None) -> dict:
    """Gymnasium's vector ``info`` from the worlds' info dicts, which must share their keys: for each key ``k``
    its values as one array (numbers by their first value's type, arrays stacked, anything else an object
    array; dicts recursively) and the mask ``"_k"``, all True; what ``VectorEnv._add_info`` builds world by
    world, built key by key."""
    n = len(infos) if n is None else n
    out: dict = {}
    mask = np.ones(n, dtype=bool)
    for key in infos[0]:
        out[key] = _batch_values([info[key] for info in infos], n)
        out["_" + key] = mask.copy()
    return out


def _timed(world, run, part: str = "end"):
    """``run()``, its time added to ``world.part_times[part]`` when the world times its parts."""
    times = world.part_times
    if times is None:
        return run()
    started = time.perf_counter()
    try:
        return run()
    finally:
        times[part] += time.perf_counter() - started


def _timed_all(worlds: list, part):
    """``part()`` for many worlds together: each world's share of its time (the time over ``len(worlds)``) is
    added to the ``"end"`` part of those of the ``worlds`` that time their parts."""
    timing = [w for w in worlds if w.part_times is not None]
    if not timing:
        return part()
    started = time.perf_counter()
    try:
        return part()
    finally:
        share = (time.perf_counter() - started) / len(worlds)
        for w in timing:
            w.part_times["end"] += share


class WorldsStep(NamedTuple):
    """What every world gave at a step, unbatched (:meth:`SnakePoleVectorEnv.step_each`).

    Attributes:
        observations: ``(num_envs, 18)``, the vector env's buffer.
        rewards: ``(num_envs,)``, the buffer.
        terminations: ``(num_envs,)``, the buffer.
        truncations: ``(num_envs,)``, the buffer.
        infos: each world's info dict.
        finals: per world, ``(final observation, final info)`` where its episode ended at this step and it
            was reset in the same step (``AutoresetMode.SAME_STEP``), else None.
    """

    observations: np.ndarray
    rewards: np.ndarray
    terminations: np.ndarray
    truncations: np.ndarray
    infos: list
    finals: list


class SnakePoleVectorEnv(VectorEnv):
    """``num_envs`` worlds of one snake_gym id, stepped on a pool of threads (module docstring).

    Args:
        env_id: the registered id (``gym.make_vec`` passes it through the id's ``vector_entry_point``).
        num_envs: how many worlds.
        num_threads: threads that step them (default: the cores this process may use, at most ``num_envs``);
            1 steps them one after another in the calling thread.
        autoreset_mode: Gymnasium's :class:`~gymnasium.vector.AutoresetMode` or its value (default
            ``NEXT_STEP``).
        wrappers: Gymnasium wrappers (callables ``env -> env``) applied to each world, in order, as
            ``gym.make_vec``'s ``wrappers`` are in its sync mode.
        render_mode: how the rendering world renders (the others are made without).
        render_world: the index of the world that renders.
        copy: return copies of the observation buffer (default; False returns the buffer itself, which the
            next step overwrites).
        world_cache_size: built worlds each world keeps for the contexts it draws again (default: the single
            environment's :data:`~snake_gym.envs.snake_pole_env.WORLD_CACHE_SIZE` shared out,
            ``max(2, 32 // num_envs)``, so that many worlds do not hold 32 built worlds each, about 1 MB apiece).
            Which worlds are cached never changes an episode, only how long a reset takes: the placements
            solved are shared by every world of the process.
        **kwargs: the environment's arguments, as for ``gym.make(env_id, **kwargs)``.

    Raises:
        ValueError: ``num_envs`` or ``num_threads`` not a positive integer, an unknown autoreset mode, or a
            ``render_world`` outside the worlds; the environment's own errors for its arguments.
    """

    def __init__(self, env_id: str, num_envs: int = 1, *, num_threads: int | None = None,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP, wrappers: Sequence = (),
                 render_mode: str | None = None, render_world: int = 0, copy: bool = True,
                 world_cache_size: int | None = None, **kwargs):
        from snake_gym.envs.arguments import int_arg
        from snake_gym.envs.snake_pole_env import WORLD_CACHE_SIZE

        num_envs = int_arg("num_envs", num_envs, lambda v: v >= 1, "an integer >= 1")
        try:
            self.autoreset_mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise ValueError(f"autoreset_mode must be one of {[m.value for m in AutoresetMode]}, "
                             f"got {autoreset_mode!r}") from None
        render_world = int_arg("render_world", render_world, lambda v: 0 <= v < num_envs,
                               f"the index of a world, 0 to {num_envs - 1}")
        num_threads = int_arg("num_threads", min(available_cores(), num_envs) if num_threads is None else num_threads,
                              lambda v: v >= 1, "an integer >= 1")
        world_cache_size = int_arg("world_cache_size", max(2, WORLD_CACHE_SIZE // num_envs)
                                   if world_cache_size is None else world_cache_size, lambda v: v >= 1,
                                   "an integer >= 1")
        self.env_id = env_id
        self.num_envs = num_envs
        self.render_world = render_world
        self.render_mode = render_mode
        self.copy = bool(copy)
        self._pool = None  # before anything can fail: close() must work on a half-made env
        self._broken: str | None = None  # what failed in a step, until every world has been reset since
        self._unreset: set[int] = set()  # the worlds not reset since it failed
        wrappers = list(wrappers)
        if kwargs.get("max_episode_steps") is not None:  # gym.make's TimeLimit, which .unwrapped would drop
            limit = kwargs.pop("max_episode_steps")
            wrappers.insert(0, lambda env: gym.wrappers.TimeLimit(env, max_episode_steps=limit))
        kwargs.pop("max_episode_steps", None)
        self.envs: list[gym.Env] = []
        for i in range(num_envs):
            env = gym.make(env_id, disable_env_checker=True, render_mode=render_mode if i == render_world else None,
                           **kwargs).unwrapped
            for wrapper in wrappers:
                env = wrapper(env)
            self.envs.append(env)
        for env in self.envs:
            env.unwrapped.world_cache_size = world_cache_size
        self._split = self._split_steps()
        self._batched = num_envs >= BATCHED_END_FROM and self._can_end_together()
        self.num_threads = num_threads
        # This thread and num_threads - 1 workers: this one runs the Python of the worlds' steps, and physics
        # when it has none to run; the workers run physics (and resets).
        self._pool = Workers(self.num_threads - 1)
        #: The worlds' physics as the back-end seam sees them (:class:`~snake_gym.physics.ThreadedMujoco`, on
        #: this env's threads): the path of the steps that end together (:attr:`batched_end`).
        self._physics = ThreadedMujoco(lambda i: self._split[i][0].sim, num_envs, self._pool,
                                       physics=lambda i: self._split[i][0].physics)
        first = self.envs[0]
        self.metadata = dict(first.metadata, autoreset_mode=self.autoreset_mode)
        self.spec = None
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._observations = np.zeros(self.observation_space.shape, dtype=self.observation_space.dtype)
        self._rewards = np.zeros(num_envs, dtype=np.float64)
        self._terminations = np.zeros(num_envs, dtype=bool)
        self._truncations = np.zeros(num_envs, dtype=bool)
        self._autoreset = np.zeros(num_envs, dtype=bool)
        self._infos: list[dict | None] = [None] * num_envs
        self._finals: list[tuple | None] = [None] * num_envs  # SAME_STEP: (final obs, final info) per world
        self._queued: list[dict | None] = [None] * num_envs  # each world's next autoreset's options

    # ---------------------------------------------------------------------------------------- worlds
    def _split_steps(self) -> list | None:
        """Per world, its environment and the map of an action through its wrappers, when the environment
        offers the step's parts (:class:`~snake_gym.envs.snake_pole_env.StepParts`) and every wrapper only maps
        the action (``gym.ActionWrapper``; the wrapper's ``action`` is what its ``step`` applies): then a step
        can be taken in parts.  None if any world has another kind of wrapper."""
        from snake_gym.envs.snake_pole_env import StepParts

        split = []
        for env in self.envs:
            chain = []
            while env is not env.unwrapped:
                # An action wrapper whose step is ActionWrapper's: its step is env.step(self.action(a)).
                if not isinstance(env, gym.ActionWrapper) or type(env).step is not gym.ActionWrapper.step:
                    return None
                chain.append(env.action)
                env = env.env
            if not isinstance(env, StepParts):
                return None

            def to_base(action, chain=tuple(chain), base=env):
                for action_map in chain:
                    action = action_map(action)
                return base.check_action(action)

            split.append((env, to_base))
        return split

    @property
    def batched_end(self) -> bool:
        """Whether the worlds end their steps together (:func:`snake_gym.control_loop.end_steps`: each world's
        Python after the physics up to its filter as its physics ends, then every filter as one stack, then each
        world's reward, observation and info) rather than each as its physics ends: by default from
        :data:`BATCHED_END_FROM` worlds.  Either way every world plays the same episode, bit for bit; only the
        speed differs (docs/speed.md).

        Raises:
            ValueError: set True where a world cannot end together (it is not a plain ``SnakePoleEnv`` stepped in
                parts: another environment, a wrapper that does more than map the action, or a class of its own
                ``begin_step`` or ``end_step``, which ending together would go round).
        """
        return self._batched

    @batched_end.setter
    def batched_end(self, value: bool) -> None:
        if value and not self._can_end_together():
            raise ValueError("these worlds cannot end their steps together: each must be a SnakePoleEnv stepped in "
                             "parts, with its own class's begin_step and end_step")
        self._batched = bool(value)

    def _can_end_together(self) -> bool:
        """Every world is a :class:`~snake_gym.envs.snake_pole_env.SnakePoleEnv` stepped in parts whose
        ``begin_step`` and ``end_step`` are its own: the steps that end together go round those two (through
        ``begin_command``, the back end, the loop and ``finish_step``), so a world that changed them steps apart."""
        from snake_gym.envs.snake_pole_env import SnakePoleEnv

        if self._split is None:
            return False
        return all(isinstance(env, SnakePoleEnv) and type(env).begin_step is SnakePoleEnv.begin_step
                   and type(env).end_step is SnakePoleEnv.end_step for env, _ in self._split)

    @property
    def unwrapped_envs(self) -> list:
        """Each world's :class:`~snake_gym.envs.snake_pole_env.SnakePoleEnv`."""
        return [env.unwrapped for env in self.envs]

    @property
    def np_random_seed(self) -> tuple:
        """Each world's ``np_random_seed``."""
        return tuple(env.unwrapped.np_random_seed for env in self.envs)

    @property
    def np_random(self) -> tuple:
        """Each world's random generator (``np_random``)."""
        return tuple(env.unwrapped.np_random for env in self.envs)

    def get_attr(self, name: str) -> tuple:
        """Each world's attribute ``name`` (looked up through its wrappers)."""
        return tuple(env.get_wrapper_attr(name) for env in self.envs)

    def set_attr(self, name: str, values) -> None:
        """Set attribute ``name`` of every world: to ``values[i]`` for a list or tuple of ``num_envs``, else to
        ``values``."""
        if not isinstance(values, (list, tuple)):
            values = [values] * self.num_envs
        if len(values) != self.num_envs:
            raise ValueError(f"values must have one entry per world ({self.num_envs}), got {len(values)}")
        for env, value in zip(self.envs, values):
            env.set_wrapper_attr(name, value)

    def call(self, name: str, *args, **kwargs) -> tuple:
        """Call each world's method ``name`` (or read its attribute), in this thread."""
        results = []
        for env in self.envs:
            attr = env.get_wrapper_attr(name)
            results.append(attr(*args, **kwargs) if callable(attr) else attr)
        return tuple(results)

    # ---------------------------------------------------------------------------------------- gym API
    def reset(self, *, seed: int | Sequence[int | None] | None = None, options: dict | None = None):
        """Reset the worlds (all, or those of ``options["reset_mask"]``): world ``i`` with ``seed + i`` for an
        int, ``seed[i]`` for a list; ``options`` (but the mask) go to every world reset."""
        n = self.num_envs
        if seed is None:
            seeds = [None] * n
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"seed must be an int, None or a list of {n} (one per world), got {len(seeds)}")
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if mask is not None:  # checked as SyncVectorEnv checks it
            if not isinstance(mask, np.ndarray):
                raise TypeError(f"options['reset_mask'] must be a numpy array, got {type(mask)}")
            if mask.shape != (n,):
                raise ValueError(f"options['reset_mask'] must have shape ({n},), got {mask.shape}")
            if mask.dtype != np.bool_:
                raise TypeError(f"options['reset_mask'] must have dtype bool, got {mask.dtype}")
            if not mask.any():
                raise ValueError("options['reset_mask'] must reset at least one world (no True value)")
            worlds = [i for i in range(n) if mask[i]]
        else:
            worlds = list(range(n))
        infos: list = [None] * n

        def reset_world(i: int) -> Callable[[], None]:
            def reset() -> None:
                obs, infos[i] = self.envs[i].reset(seed=seeds[i], options=options or None)
                self._observations[i], self._infos[i] = obs, infos[i]
            return reset

        here = self._here_set()
        with self._short_turns():
            try:
                self._pool.run_all([reset_world(i) for i in worlds],
                                   here=frozenset(k for k, i in enumerate(worlds) if i in here))
            except BaseException as err:
                self._fail(f"a reset raised {type(err).__name__}: {err}")
                raise
        self._unreset.difference_update(worlds)
        if not self._unreset:
            self._broken = None
        for i in worlds:
            self._autoreset[i] = False
            self._terminations[i] = self._truncations[i] = False
        if mask is None:
            info = batch_infos(infos)
        else:
            info = {}
            for i in worlds:
                info = self._add_info(info, infos[i], i)
        return (self._observations.copy() if self.copy else self._observations), info

    def step(self, actions):
        """Step every world with its row of ``actions`` (``(num_envs, 2)``); see the module docstring for what a
        world whose episode ended does."""
        actions = np.asarray(actions)
        if actions.shape != self.action_space.shape:
            raise ValueError(f"actions must have shape {self.action_space.shape}, got {actions.shape}")
        self._step_worlds(actions)
        info = batch_infos(self._infos)
        if self.autoreset_mode == AutoresetMode.SAME_STEP:
            for i, final in enumerate(self._finals):
                if final is not None:
                    info = self._add_info(info, {"final_obs": final[0], "final_info": final[1]}, i)
        return ((self._observations.copy() if self.copy else self._observations), self._rewards.copy(),
                self._terminations.copy(), self._truncations.copy(), info)

    def step_each(self, actions: np.ndarray) -> WorldsStep:
        """Step every world as :meth:`step` does, and return what each world gave, unbatched: the buffers
        themselves (the next step overwrites them) and each world's own info dict (SB3's per-world infos,
        :class:`snake_gym.sb3.ThreadVecEnv`).  ``actions`` must have the shape of :attr:`action_space`."""
        self._step_worlds(actions)
        return WorldsStep(self._observations, self._rewards, self._terminations, self._truncations,
                          list(self._infos), list(self._finals))

    @property
    def world_infos(self) -> list[dict | None]:
        """Each world's last info dict, as its reset or step gave it (None before the first reset)."""
        return list(self._infos)

    def _step_worlds(self, actions: np.ndarray) -> None:
        """Step every world, filling the buffers, ``_infos`` and (SAME_STEP) ``_finals``.

        Apart (:attr:`batched_end` False): each world's Python before its physics (:meth:`SnakePoleEnv.begin_step`)
        runs here, world by world, each world's physics (:meth:`SnakePoleEnv.physics`) is handed to the workers
        as soon as it can start, and each world's Python after it (:meth:`SnakePoleEnv.end_step`) runs here as
        soon as its physics has ended, while the workers go on with the others'.  Together
        (:attr:`batched_end`): :meth:`_step_together`, then the resets.  Resets run on the workers (the rendering
        world's here: its GL context belongs to this thread).  Without the split (wrappers that do more than map
        the action) the workers take whole steps.

        Whatever is raised, every job handed out is waited for before this returns; an error in a world's step
        (a world's own exception, or Ctrl-C) leaves the worlds at different points of the step, so the vector
        env then refuses to step until :meth:`reset`."""
        if self._broken is not None:
            raise gym.error.ResetNeeded(f"a step failed ({self._broken}) and left the worlds at different points "
                                        "of it: call reset() before stepping again")
        mode = self.autoreset_mode
        if mode == AutoresetMode.DISABLED and self._autoreset.any():
            ended = np.flatnonzero(self._autoreset).tolist()
            raise gym.error.ResetNeeded(f"worlds {ended} ended their episodes: reset them "
                                        "(options={'reset_mask': ...}) before stepping (autoreset_mode DISABLED)")
        obs_buf, infos, finals = self._observations, self._infos, self._finals
        rewards, terms, truncs, autoreset = self._rewards, self._terminations, self._truncations, self._autoreset
        same_step = mode == AutoresetMode.SAME_STEP
        resetting = autoreset.tolist() if mode == AutoresetMode.NEXT_STEP else [False] * self.num_envs
        stepping = [i for i in range(self.num_envs) if not resetting[i]]
        pool, split, here = self._pool, self._split, self._here_set()
        # Every action is mapped and checked before any world begins: a bad one leaves them as they were.
        mapped = [split[i][1](actions[i]) for i in stepping] if split is not None else None
        if same_step:
            finals[:] = [None] * self.num_envs
        batched = self._batched
        state = {"pending": 0, "error": None}

        def end_world(i: int, result) -> None:
            """World ``i``'s step's end from its result (SAME_STEP: an ended world's reset handed out)."""
            obs_buf[i], rewards[i], terms[i], truncs[i], infos[i] = result
            if same_step and (terms[i] or truncs[i]):
                finals[i] = (obs_buf[i].copy(), infos[i])
                pool.submit(self._reset_job(i, keep_step=True), ("reset", i), here=i in here)
                state["pending"] += 1

        def drain() -> None:
            """Wait for every job handed out; run each world's Python after its physics as the physics ends."""
            while state["pending"]:
                try:
                    (kind, i), err = pool.wait()
                except BaseException as interrupt:  # noqa: BLE001 -- Ctrl-C while waiting: wait on, then raise
                    state["error"] = state["error"] or interrupt
                    continue
                state["pending"] -= 1
                if err is not None or state["error"] is not None:
                    state["error"] = state["error"] or err
                    continue
                try:
                    if kind == "physics":
                        end_world(i, split[i][0].end_step())
                    elif kind == "whole" and same_step and (terms[i] or truncs[i]):  # its buffers are filled
                        end_world(i, (obs_buf[i], rewards[i], terms[i], truncs[i], infos[i]))
                except BaseException as err:  # noqa: BLE001 -- raised once every world has stopped
                    state["error"] = err

        def resets() -> None:
            for i in range(self.num_envs):
                if resetting[i]:
                    pool.submit(self._reset_job(i), ("reset", i), here=i in here)
                    state["pending"] += 1

        with self._short_turns():
            if batched:
                try:
                    self._step_together(stepping, mapped, end_world)
                except BaseException as err:  # noqa: BLE001 -- every period has ended: the resets still run
                    state["error"] = err
                try:
                    resets()
                except BaseException as err:  # noqa: BLE001 -- raised once the jobs handed out are done
                    state["error"] = state["error"] or err
                drain()
            else:
                try:
                    if split is None:
                        for i in stepping:
                            pool.submit(self._whole_step_job(i, actions[i]), ("whole", i), here=i in here)
                            state["pending"] += 1
                    else:
                        for i, action in zip(stepping, mapped):
                            base = split[i][0]
                            base.begin_step(action)
                            pool.submit(base.physics, ("physics", i))
                            state["pending"] += 1
                    resets()
                except BaseException as err:  # noqa: BLE001 -- raised once the jobs handed out are done
                    state["error"] = err
                drain()
        error = state["error"]
        if error is not None:
            self._fail(f"{type(error).__name__}: {error}")
            raise error
        np.logical_or(terms, truncs, out=autoreset)

    def _step_together(self, stepping: list, mapped: list, end_world) -> None:
        """The stepping worlds' steps ending together (:attr:`batched_end`), through the back-end seam
        (:class:`~snake_gym.physics.Physics`, here :class:`~snake_gym.physics.ThreadedMujoco`): each world's
        command law and ``begin`` (its period starts on the threads at once), then, as each period ends, the
        world's Python up to its filter (:meth:`GaitControlLoop.read_feedback
        <snake_gym.control_loop.GaitControlLoop.read_feedback>`); then every filter as one stack
        (:func:`~snake_gym.control_loop.end_steps`) and each world's reward, observation and info
        (``finish_step``).  Whatever is raised, every period begun has ended before this raises it."""
        split, physics = self._split, self._physics
        bases = [split[i][0] for i in stepping]
        feedback: dict[int, object] = {}
        error = None
        try:
            for i, base, action in zip(stepping, bases, mapped):
                alpha = base.begin_command(action)
                _timed(base, lambda i=i, alpha=alpha: physics.begin(i, alpha), part="begin")
        except BaseException as err:  # noqa: BLE001 -- raised once the periods begun have ended
            error = err

        def on_end(i: int) -> None:
            base = split[i][0]
            feedback[i] = _timed(base, lambda: base.loop.read_feedback(physics.end_period(i)))

        try:
            physics.step(on_end if error is None else None)  # after a failed begin, only wait
        except BaseException as err:  # noqa: BLE001
            error = error or err
        if error is not None:
            raise error
        results = _timed_all(bases, lambda: end_steps([b.loop for b in bases], [feedback[i] for i in stepping]))
        for i, base, result in zip(stepping, bases, results):
            end_world(i, _timed(base, lambda b=base, r=result: b.finish_step(r)))

    def _fail(self, what: str) -> None:
        """Refuse to step until every world has been reset (all at once, or by masks)."""
        self._broken = what
        self._unreset = set(range(self.num_envs))

    def _here_set(self) -> frozenset:
        """The worlds whose resets and whole steps run in this thread: the one that renders, if any."""
        return frozenset((self.render_world,)) if self.render_mode is not None else frozenset()

    def queue_reset_options(self, i: int, options: dict | None) -> None:
        """The ``options`` of world ``i``'s next reset that this env makes itself (an autoreset, when its episode
        ends), then forgotten; None takes back what was queued.  A curriculum sets each world's next context
        this way (``{"context": c}``, :mod:`snake_gym.curriculum`).  A :meth:`reset` the caller makes is given
        its own options, not these (and keeps what is queued).

        Raises:
            IndexError: ``i`` is not a world's index.
            TypeError: ``options`` is neither a dict nor None.
        """
        if not 0 <= int(i) < self.num_envs:
            raise IndexError(f"world {i} of {self.num_envs}")
        if options is not None and not isinstance(options, dict):
            raise TypeError(f"options must be a dict or None, got {type(options).__name__}")
        self._queued[int(i)] = None if options is None else dict(options)

    def _reset_job(self, i: int, keep_step: bool = False) -> Callable[[], None]:
        """Reset world ``i`` into the buffers: as the step's result (NEXT_STEP), or after it (SAME_STEP: the
        step's reward and flags are kept); with its queued options (:meth:`queue_reset_options`), if any."""
        options, self._queued[i] = self._queued[i], None

        def reset() -> None:
            self._observations[i], self._infos[i] = (self.envs[i].reset() if options is None
                                                     else self.envs[i].reset(options=options))
            if not keep_step:
                self._rewards[i], self._terminations[i], self._truncations[i] = 0.0, False, False
        return reset

    def _whole_step_job(self, i: int, action) -> Callable[[], None]:
        def step() -> None:
            (self._observations[i], self._rewards[i], self._terminations[i], self._truncations[i],
             self._infos[i]) = self.envs[i].step(action)
        return step

    @contextlib.contextmanager
    def _short_turns(self):
        """Python's switch interval at :data:`SWITCH_INTERVAL_S` while workers run (restored when the last
        vector env stepping in this process is done)."""
        if self._pool.closed:
            raise RuntimeError("the vector env is closed")
        if not self._pool.n:
            yield
            return
        with _TURNS_LOCK:
            if _TURNS[0] == 0:
                _TURNS[1] = sys.getswitchinterval()
                sys.setswitchinterval(SWITCH_INTERVAL_S)
            _TURNS[0] += 1
        try:
            yield
        finally:
            with _TURNS_LOCK:
                _TURNS[0] -= 1
                if _TURNS[0] == 0:
                    sys.setswitchinterval(_TURNS[1])

    def render(self):
        """World ``render_world``'s frame (``render_mode="rgb_array"``) or viewer update (``"human"``)."""
        return self.envs[self.render_world].render()

    def close_extras(self, **kwargs) -> None:
        for env in self.envs:
            env.close()
        if self._pool is not None:
            self._pool.close()

    def __repr__(self) -> str:
        return f"SnakePoleVectorEnv({self.env_id!r}, num_envs={self.num_envs}, num_threads={self.num_threads})"


class VectorEntryPoint:
    """The vector entry point of one registered id: ``gym.make_vec(id, num_envs, **kwargs)`` calls it with the
    id's registered arguments and the caller's.  The ids register it by name (``"snake_gym.vector:make_PoleClimb_v2"``,
    :func:`snake_gym.vector_entry_name`), which this module's ``__getattr__`` resolves."""

    def __init__(self, env_id: str):
        self.env_id = env_id

    def __call__(self, num_envs: int = 1, **kwargs) -> SnakePoleVectorEnv:
        return SnakePoleVectorEnv(self.env_id, num_envs=num_envs, **kwargs)

    def __repr__(self) -> str:
        return f"VectorEntryPoint({self.env_id!r})"


def __getattr__(name: str) -> VectorEntryPoint:
    """The registered ids' vector entry points by name (``make_PoleClimb_v2``, ``make_PoleFamily_v1``, ...)."""
    import snake_gym

    for env_id in snake_gym.ENV_IDS:
        if snake_gym.vector_entry_name(env_id) == name:
            return VectorEntryPoint(env_id)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
