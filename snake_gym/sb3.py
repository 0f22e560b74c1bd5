"""stable-baselines3's ``VecEnv`` on the thread-stepped vector environment (:mod:`snake_gym.vector`).

    from snake_gym.sb3 import ThreadVecEnv
    venv = ThreadVecEnv("SnakeGym/PoleFamily-v1", n_envs=8, seed=0)
    model = PPO("MlpPolicy", venv).learn(100_000)

:class:`ThreadVecEnv` gives SB3 what its ``DummyVecEnv`` and ``SubprocVecEnv`` give, from one
:class:`~snake_gym.vector.SnakePoleVectorEnv` in Gymnasium's ``SAME_STEP`` autoreset mode: ``step_wait``
returns the observations after any reset, ``dones = terminated | truncated``, and per world an info dict with
``"TimeLimit.truncated"`` (``truncated and not terminated``) and, on the step an episode ends, its last
observation as ``"terminal_observation"``; the reset's info goes to ``reset_infos``.  Seeds follow SB3:
``seed(s)`` makes the next ``reset()`` seed world ``i`` with ``s + i``, as ``make_vec_env(..., seed=s)`` does,
so the worlds play the episodes that ``DummyVecEnv`` and ``SubprocVecEnv`` of the same seed play
(``tests/test_vector.py``).  Rewards are float64, as ``SubprocVecEnv`` returns them (``DummyVecEnv`` stores
float32).  It keeps the episode statistics SB3's ``Monitor`` keeps (``info["episode"]``: the return, the length,
the time since it was made), itself: a ``Monitor`` around each world would keep a step from being split between
the Python and the physics, and a ``VecMonitor`` around it would make the training's wrappers differ from an
evaluation environment's, which SB3's normalisation sync refuses.  (It counts the reward the worlds' wrappers
return, where ``make_vec_env`` puts its ``Monitor`` inside ``wrapper_class``: the two differ only for a wrapper
that changes the reward, which :class:`~snake_gym.wrappers.ResidualAction` does not.)

Importing this module imports stable-baselines3 (and torch).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvWrapper

from snake_gym.vector import SnakePoleVectorEnv


class ThreadVecEnv(VecEnv):
    """``n_envs`` worlds of ``env_id`` as an SB3 ``VecEnv``, stepped on ``num_threads`` threads.

    Args:
        env_id: a registered snake_gym id.
        n_envs: how many worlds.
        env_kwargs: the environment's arguments (``gym.make(env_id, **env_kwargs)``).
        wrapper_class: a Gymnasium wrapper (or callable ``env -> env``) for each world, as ``make_vec_env``'s
            ``wrapper_class``; action wrappers keep the split step (:mod:`snake_gym.vector`).
        num_threads: threads (default: the cores this process may use, at most ``n_envs``).
        seed: seed the first reset with ``seed + i`` (as :meth:`seed`); the action spaces too.
    """

    def __init__(self, env_id: str, n_envs: int = 1, *, env_kwargs: dict | None = None, wrapper_class=None,
                 num_threads: int | None = None, seed: int | None = None):
        self.venv = SnakePoleVectorEnv(env_id, n_envs, num_threads=num_threads,
                                       autoreset_mode=AutoresetMode.SAME_STEP,
                                       wrappers=() if wrapper_class is None else (wrapper_class,),
                                       **(env_kwargs or {}))
        super().__init__(n_envs, self.venv.single_observation_space, self.venv.single_action_space)
        self._actions: np.ndarray | None = None
        self._t_start = time.time()
        self._episode_returns = [0.0] * n_envs
        self._episode_lengths = [0] * n_envs
        if seed is not None:
            self.seed(seed)
            for i, env in enumerate(self.venv.envs):
                env.action_space.seed(seed + i)

    @property
    def num_threads(self) -> int:
        """How many threads step the worlds."""
        return self.venv.num_threads

    def reset(self):
        seeds = list(self._seeds)
        if all(o == self._options[0] for o in self._options):
            obs, _ = self.venv.reset(seed=seeds, options=self._options[0] or None)
        else:  # options per world (set_options with a list): one world at a time
            for i in range(self.num_envs):
                mask = np.zeros(self.num_envs, dtype=bool)
                mask[i] = True
                obs, _ = self.venv.reset(seed=seeds, options={**self._options[i], "reset_mask": mask})
        self._episode_returns = [0.0] * self.num_envs
        self._episode_lengths = [0] * self.num_envs
        self.reset_infos = [dict(info) for info in self.venv.world_infos]
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self):
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async()")
        actions, self._actions = self._actions, None
        venv = self.venv
        step = venv.step_each(actions.reshape(venv.action_space.shape))
        obs = step.observations.copy()
        dones = step.terminations | step.truncations
        infos = []
        returns, lengths, rewards = self._episode_returns, self._episode_lengths, step.rewards.tolist()
        for i in range(self.num_envs):
            returns[i] += rewards[i]  # Monitor's sum of the rewards, in order, as floats
            lengths[i] += 1
            final = step.finals[i]
            if final is not None:  # the episode ended at this step and the world was reset
                info = dict(final[1])
                info["terminal_observation"] = final[0]
                info["episode"] = {"r": round(returns[i], 6), "l": lengths[i],
                                   "t": round(time.time() - self._t_start, 6)}
                returns[i], lengths[i] = 0.0, 0
                self.reset_infos[i] = step.infos[i]
            else:
                info = dict(step.infos[i])
            info["TimeLimit.truncated"] = bool(step.truncations[i] and not step.terminations[i])
            infos.append(info)
        return obs, step.rewards.copy(), dones, infos

    def close(self) -> None:
        self.venv.close()

    def queue_reset_options(self, i: int, options: dict | None) -> None:
        """The options of world ``i``'s next autoreset (:meth:`SnakePoleVectorEnv.queue_reset_options
        <snake_gym.vector.SnakePoleVectorEnv.queue_reset_options>`): how a curriculum sets its next context."""
        self.venv.queue_reset_options(i, options)

    # ------------------------------------------------------------------------------------- attributes
    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [self.venv.envs[i].get_wrapper_attr(attr_name) for i in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        for i in self._get_indices(indices):
            self.venv.envs[i].set_wrapper_attr(attr_name, value)

    def env_method(self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs) -> list:
        return [self.venv.envs[i].get_wrapper_attr(method_name)(*method_args, **method_kwargs)
                for i in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        from stable_baselines3.common import env_util

        return [env_util.is_wrapped(self.venv.envs[i], wrapper_class) for i in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        raise NotImplementedError("ThreadVecEnv does not render; render one world with "
                                  "snake_gym.vector.SnakePoleVectorEnv(render_mode=...)")

    def __repr__(self) -> str:
        return f"ThreadVecEnv({self.venv.env_id!r}, n_envs={self.num_envs}, num_threads={self.num_threads})"


class VecPotentialShaping(VecEnvWrapper):
    """Potential-based shaping of the rewards (Ng, Harada & Russell, ICML 1999): each step's reward plus
    ``gamma * Phi(s') - Phi(s)``, with ``Phi = weight * climb`` (``info["climb_height"]``, m since the episode's
    start; ``weight`` per m).  ``Phi(s')`` is 0 on a step that terminates the episode (an absorbing state, as the
    invariance of the optimal policy needs) and the climb reached on a step that truncates it (the episode would
    go on).  ``gamma`` must be the learner's discount for the invariance to hold.

    The environments' own climb term is already ``w (h' - h)``, a potential difference at ``gamma = 1``; this adds
    the discounted form, which at ``gamma < 1`` credits holding height sooner, without changing the best policy.
    Named in the hyperparameters' ``vec_env_wrapper`` (rl-zoo3's format), it sits inside ``VecNormalize``::

        vec_env_wrapper:
          - snake_gym.sb3.VecPotentialShaping: {weight: 10.0, gamma: 0.998}

    It needs the info of each world's reset (``reset_infos``, which :class:`ThreadVecEnv` and SB3's vector envs
    keep) and of the step that ends an episode (SB3's: the ended episode's last info).
    """

    def __init__(self, venv: VecEnv, weight: float = 10.0, gamma: float = 0.99):
        super().__init__(venv)
        if not (np.isfinite(weight) and 0.0 < gamma <= 1.0):
            raise ValueError(f"weight must be finite and gamma in (0, 1], got {weight!r}, {gamma!r}")
        self.weight, self.gamma = float(weight), float(gamma)
        self._phi = np.zeros(self.num_envs)

    def _potential(self, infos) -> np.ndarray:
        return np.array([self.weight * float(info.get("climb_height", 0.0)) for info in infos])

    def reset(self):
        obs = self.venv.reset()
        self._phi = self._potential(getattr(self.venv, "reset_infos", [{}] * self.num_envs))
        return obs

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        phi_next = self._potential(infos)
        ended = np.array([bool(d) and not info.get("TimeLimit.truncated", False) for d, info in zip(dones, infos)])
        phi_next[ended] = 0.0
        shaped = rewards + self.gamma * phi_next - self._phi
        restarted = self._potential(getattr(self.venv, "reset_infos", [{}] * self.num_envs))
        self._phi = np.where(dones, restarted, phi_next)
        return obs, shaped.astype(rewards.dtype, copy=False), dones, infos
