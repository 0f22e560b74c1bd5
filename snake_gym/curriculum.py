"""A curriculum over the family's contexts: Prioritized Level Replay (Jiang, Grefenstette & Rocktäschel, ICML
2021), with the replacement rule of its robust form (Jiang et al., NeurIPS 2021), for SB3's on-policy learners.

**Levels.**  A level is one context of a distribution (the family's ``train`` split), named by the seed of its
draw: level ``s`` is ``contexts.sample(np.random.default_rng(s))``, so a level is replayed exactly, and a list
of seeds names a curriculum's levels.

**Drawing** (:meth:`LevelReplay.draw`): with probability ``1 - replay_prob``, and always while no level has a
score, a *new* level (a fresh seed: the distribution's own shares of kinds and ranges, the uniform share that
keeps every context in reach); otherwise a *replayed* level of the buffer, drawn from

    P_replay = (1 - staleness_coef) P_S + staleness_coef P_C
    P_S(l_i) = h_i^(1/temperature) / sum_j h_j^(1/temperature),  h_i = 1 / rank(S_i)  (rank 1: the top score)
    P_C(l_i) = (c - C_i) / sum_j (c - C_j)

the paper's rank prioritisation of the scores ``S_i`` and its staleness term (``c``: the levels drawn so far;
``C_i``: the count when level ``i`` was last drawn; uniform when every level was drawn last).

**Scores** (:func:`episode_score`): of one episode from its steps' GAE advantages ``A_t``, the *positive
value loss* ``mean_t max(A_t, 0)`` (the robust form's, and the project's reference, ``../shared/docs/method.md``
§6) or ICML 2021's *L1 value loss* ``mean_t |A_t|`` (``score="l1_value_loss"``).  An episode's score replaces
its level's.  A new level's first score enters the buffer while it has room, or in place of the lowest-scored
level if it is higher; a replayed level's score is updated in place.

**Defaults.**  ``temperature`` 0.1 and ``staleness_coef`` 0.1, the paper's; ``replay_prob`` 0.5 (half the
episodes new draws) and a buffer of 256 levels are this project's choices, to be chosen on the validation split
(issue 38's screening).

**Training with it.**  :class:`LevelReplayCallback` is an SB3 callback, named in the hyperparameters'
``callback`` key (rl-zoo3's format, :mod:`snake_gym.zoo`)::

    callback:
      - snake_gym.curriculum.LevelReplayCallback:
          replay_prob: 0.5

It needs an on-policy learner (PPO, RecurrentPPO: the scores are its rollout's advantages) on
:class:`snake_gym.sb3.ThreadVecEnv` (a world's next context is queued for its autoreset,
:meth:`~snake_gym.vector.SnakePoleVectorEnv.queue_reset_options`).  Everything it does happens in the training's
thread in world order, from its own generator (seeded from the training's seed), so a seeded training is
reproduced.  A world's next level is drawn when its episode ends, before that episode's score is known (the
score comes with the rollout's advantages): a lag of one episode.  The first episode of each world is the
environment's own draw and is not scored.  It logs, at every rollout's end, the share of the episodes played so
far of each kind (``curriculum/share <kind>``), the replayed share of the draws and the buffer's size and mean
score.  Trained by :func:`snake_gym.training.train`, it writes its state (the kinds played over training, the
buffer, the generator) to the run's ``curriculum.json``, and with every checkpoint beside it, from which a
resumed run carries on (its worlds restart, so their first episodes are their own draws again); elsewhere it
writes nothing unless given a ``state_path``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

SCORES = ("positive_value_loss", "l1_value_loss")


def episode_score(advantages, score: str = "positive_value_loss") -> float:
    """The score of an episode from its steps' GAE advantages (module docstring)."""
    a = np.asarray(advantages, dtype=np.float64).reshape(-1)
    if a.size == 0:
        raise ValueError("an episode of no steps has no score")
    if score == "positive_value_loss":
        return float(np.maximum(a, 0.0).mean())
    if score == "l1_value_loss":
        return float(np.abs(a).mean())
    raise ValueError(f"score must be one of {SCORES}, got {score!r}")


def rank_weights(scores, temperature: float) -> np.ndarray:
    """The paper's rank prioritisation: ``h_i^(1/temperature)`` normalised, ``h_i = 1 / rank(S_i)`` (rank 1 the
    highest score; ties ranked in the order given)."""
    s = np.asarray(scores, dtype=np.float64)
    order = np.argsort(-s, kind="stable")
    ranks = np.empty(s.size)
    ranks[order] = np.arange(1, s.size + 1)
    w = (1.0 / ranks) ** (1.0 / temperature)
    return w / w.sum()


def staleness_weights(last_drawn, count: int) -> np.ndarray:
    """The paper's staleness term: ``(c - C_i) / sum_j (c - C_j)``; uniform where every ``C_i`` is ``c``."""
    age = count - np.asarray(last_drawn, dtype=np.float64)
    total = age.sum()
    return age / total if total > 0 else np.full(age.size, 1.0 / age.size)


@dataclass
class Level:
    """A level of the buffer: the seed of its draw, its kind, its latest score, and when it was last drawn."""

    seed: int
    kind: str
    score: float = math.nan
    last_drawn: int = 0


@dataclass
class LevelReplay:
    """Prioritized Level Replay's sampler over ``contexts`` (module docstring).

    Args:
        contexts: a :class:`~snake_gym.envs.context.ContextDistribution` or its name (``"train"``).
        seed: the sampler's generator's seed.
        replay_prob: the chance of replaying a level once any has a score.
        temperature: the rank prioritisation's (``beta``).
        staleness_coef: the staleness term's weight (``rho``).
        buffer_size: the most levels kept.
        score: ``"positive_value_loss"`` or ``"l1_value_loss"``.
    """

    contexts: object = "train"
    seed: int = 0
    replay_prob: float = 0.5
    temperature: float = 0.1
    staleness_coef: float = 0.1
    buffer_size: int = 256
    score: str = "positive_value_loss"
    levels: list = field(default_factory=list)
    drawn: int = 0
    replayed: int = 0
    kind_counts: dict = field(default_factory=dict)

    def __post_init__(self):
        from snake_gym.envs.context import context_distribution

        if not 0.0 <= self.replay_prob <= 1.0:
            raise ValueError(f"replay_prob must be in [0, 1], got {self.replay_prob!r}")
        if not self.temperature > 0:
            raise ValueError(f"temperature must be > 0, got {self.temperature!r}")
        if not 0.0 <= self.staleness_coef <= 1.0:
            raise ValueError(f"staleness_coef must be in [0, 1], got {self.staleness_coef!r}")
        if int(self.buffer_size) < 1:
            raise ValueError(f"buffer_size must be >= 1, got {self.buffer_size!r}")
        episode_score([0.0], self.score)  # the score's name checked
        self.distribution = context_distribution(self.contexts)
        self.rng = np.random.default_rng(self.seed)

    def context(self, seed: int):
        """Level ``seed``'s context."""
        return self.distribution.sample(np.random.default_rng(int(seed)))

    def replay_distribution(self) -> np.ndarray:
        """``P_replay`` over the buffer's levels, in their order."""
        scores = [lv.score for lv in self.levels]
        p_s = rank_weights(scores, self.temperature)
        p_c = staleness_weights([lv.last_drawn for lv in self.levels], self.drawn)
        return (1.0 - self.staleness_coef) * p_s + self.staleness_coef * p_c

    def draw(self) -> tuple[int, object, bool]:
        """The next episode's level: ``(seed, context, replayed)``; :attr:`drawn` is then the draw's number
        (the staleness counts in draws: pass it to :meth:`update` as ``drawn_at``)."""
        self.drawn += 1
        if self.levels and self.rng.random() < self.replay_prob:
            level = self.levels[int(self.rng.choice(len(self.levels), p=self.replay_distribution()))]
            level.last_drawn = self.drawn
            self.replayed += 1
            seed, replayed = level.seed, True
        else:
            seed, replayed = int(self.rng.integers(2**63 - 1)), False
        context = self.context(seed)
        self.kind_counts[context.kind] = self.kind_counts.get(context.kind, 0) + 1
        return seed, context, replayed

    def update(self, seed: int, score: float, kind: str = "", drawn_at: int | None = None) -> None:
        """Level ``seed``'s latest score: in place if it is in the buffer, else into it (while it has room, or in
        place of the lowest score if this one is higher).  ``drawn_at``: the number of the draw that gave the
        episode scored (the paper's ``C_i`` is set when a level is sampled; default: the draws so far)."""
        score = float(score)
        if not math.isfinite(score):
            return
        for level in self.levels:
            if level.seed == seed:
                level.score = score
                return
        new = Level(int(seed), kind, score, self.drawn if drawn_at is None else int(drawn_at))
        if len(self.levels) < self.buffer_size:
            self.levels.append(new)
            return
        low = min(range(len(self.levels)), key=lambda k: self.levels[k].score)
        if score > self.levels[low].score:
            self.levels[low] = new

    def shares(self) -> dict[str, float]:
        """Each kind's share of the levels drawn so far."""
        total = sum(self.kind_counts.values())
        return {k: n / total for k, n in sorted(self.kind_counts.items())} if total else {}

    def state(self) -> dict:
        """Everything needed to carry on (JSON): the settings, the buffer, the counts and the generator."""
        return {"replay_prob": self.replay_prob, "temperature": self.temperature,
                "staleness_coef": self.staleness_coef, "buffer_size": self.buffer_size, "score": self.score,
                "seed": self.seed, "drawn": self.drawn, "replayed": self.replayed, "kind_counts": self.kind_counts,
                "levels": [vars(lv) for lv in self.levels], "rng": self.rng.bit_generator.state}

    def load_state(self, state: dict) -> None:
        """Carry on from :meth:`state`'s output (the settings are this sampler's own)."""
        self.drawn, self.replayed = int(state["drawn"]), int(state["replayed"])
        self.kind_counts = dict(state["kind_counts"])
        self.levels = [Level(**lv) for lv in state["levels"]]
        self.rng.bit_generator.state = state["rng"]


def _callback_base():
    from stable_baselines3.common.callbacks import BaseCallback

    return BaseCallback


class LevelReplayCallback(_callback_base()):
    """Prioritized Level Replay during an SB3 training (module docstring).  Its arguments are
    :class:`LevelReplay`'s but ``contexts`` (default: the training worlds' own distribution) and ``seed``
    (default: the training's seed, plus 7919 so the sampler's stream is not the policy's)."""

    #: The name of its state's files: the run's ``curriculum.json``, each checkpoint's
    #: ``rl_model_curriculum_<steps>_steps.json`` (:func:`snake_gym.training.train` writes and reads them).
    state_name = "curriculum"

    def __init__(self, contexts=None, seed: int | None = None, save_every_rollouts: int = 10, verbose: int = 0,
                 **sampler_kwargs):
        super().__init__(verbose)
        self._contexts, self._seed, self._kwargs = contexts, seed, sampler_kwargs
        self.save_every_rollouts = int(save_every_rollouts)
        self.sampler: LevelReplay | None = None
        self.history: list[dict] = []
        #: Where its state is written at every ``save_every_rollouts`` rollouts and at the end (None: nowhere;
        #: :func:`~snake_gym.training.train` sets the run's).
        self.state_path: Path | None = None
        #: A :meth:`checkpoint_state` to carry on from (a resumed run's, from beside its checkpoint).
        self.resume_state: dict | None = None
        #: The kinds of the episodes played (scored or not), as the worlds began them.
        self.played: dict[str, int] = {}

    # ------------------------------------------------------------------ set-up
    def _init_callback(self) -> None:
        from snake_gym.sb3 import ThreadVecEnv

        if not hasattr(self.model, "rollout_buffer"):
            raise TypeError(f"LevelReplayCallback scores levels by an on-policy rollout's advantages: "
                            f"{type(self.model).__name__} has none (PPO and RecurrentPPO have)")
        venv = self.training_env
        while not isinstance(venv, ThreadVecEnv) and hasattr(venv, "venv"):
            venv = venv.venv
        if not isinstance(venv, ThreadVecEnv):
            raise TypeError("LevelReplayCallback queues each world's next context on snake_gym.sb3.ThreadVecEnv "
                            f"(vec_env 'thread'); this training runs on {type(venv).__name__}")
        self.venv, self.n = venv, venv.num_envs
        contexts = self._contexts if self._contexts is not None else venv.venv.envs[0].unwrapped.contexts
        seed = self._seed if self._seed is not None else 7919 + int(self.model.seed or 0)
        self.sampler = LevelReplay(contexts, seed=seed, **self._kwargs)
        if self.resume_state is not None:  # the worlds restart: their next episodes are their own draws again
            self.sampler.load_state(self.resume_state["sampler"])
            self.history = list(self.resume_state.get("history", []))
            self.played = dict(self.resume_state.get("played", {}))
        self.current: list[int | None] = [None] * self.n  # the episode each world plays
        self.pending = [self._queue(i) for i in range(self.n)]  # the level its next episode plays
        self.episodes: dict[int, dict] = {}  # episode number -> its level, kind, advantages so far, ended
        self._next_episode = 0
        self._steps: list[list] = []  # per rollout step, each world's episode number (None: unscored)
        self._rollouts = 0

    def _queue(self, i: int) -> tuple[int, str, int]:
        seed, context, _ = self.sampler.draw()
        self.venv.queue_reset_options(i, {"context": context})
        return seed, context.kind, self.sampler.drawn

    # ------------------------------------------------------------------ training
    def _on_rollout_start(self) -> None:
        self._steps = []

    def _on_step(self) -> bool:
        self._steps.append(list(self.current))
        for i, done in enumerate(self.locals["dones"]):
            if not done:
                continue
            if self.current[i] is not None:
                self.episodes[self.current[i]]["ended"] = True
            seed, kind, drawn_at = self.pending[i]
            self.current[i] = self._next_episode
            self.episodes[self._next_episode] = {"seed": seed, "kind": kind, "drawn_at": drawn_at,
                                                 "advantages": [], "ended": False}
            self.played[kind] = self.played.get(kind, 0) + 1
            self._next_episode += 1
            self.pending[i] = self._queue(i)
        return True

    def _on_rollout_end(self) -> None:
        advantages = np.asarray(self.model.rollout_buffer.advantages)[:len(self._steps)].reshape(-1, self.n)
        for t, row in enumerate(self._steps):
            for i, episode in enumerate(row):
                if episode is not None:
                    self.episodes[episode]["advantages"].append(float(advantages[t, i]))
        for number in [k for k, e in self.episodes.items() if e["ended"]]:
            e = self.episodes.pop(number)
            if e["advantages"]:
                self.sampler.update(e["seed"], episode_score(e["advantages"], self.sampler.score), e["kind"],
                                    drawn_at=e["drawn_at"])
        s = self.sampler
        total = sum(self.played.values())
        for kind, n in sorted(self.played.items()):
            self.logger.record(f"curriculum/share {kind}", n / total)
        self.logger.record("curriculum/replayed share", s.replayed / max(s.drawn, 1))
        self.logger.record("curriculum/buffer", len(s.levels))
        if s.levels:
            self.logger.record("curriculum/mean score", float(np.mean([lv.score for lv in s.levels])))
        self._rollouts += 1
        if self._rollouts % max(self.save_every_rollouts, 1) == 0:
            self._mark()
            self._save()

    def _on_training_end(self) -> None:
        self._mark()
        self._save()

    def _mark(self) -> None:
        s = self.sampler
        if self.history and self.history[-1]["timesteps"] == int(self.num_timesteps):
            return  # the end of a training that its last rollout's mark already has
        self.history.append({"timesteps": int(self.num_timesteps), "drawn": s.drawn, "replayed": s.replayed,
                             "played": dict(self.played)})

    def checkpoint_state(self) -> dict:
        """What a checkpoint keeps to carry on from (:attr:`resume_state`): the sampler's state, the history
        and the kinds played.  The episodes under way are not kept: a resumed run's worlds start afresh."""
        return {"sampler": self.sampler.state(), "history": self.history, "played": dict(self.played),
                "timesteps": int(self.model.num_timesteps)}

    def _save(self) -> None:
        if self.state_path is None:
            return
        from snake_gym.atomic_files import write_text

        write_text(Path(self.state_path), json.dumps(self.checkpoint_state()) + "\n")


__all__ = ["Level", "LevelReplay", "LevelReplayCallback", "SCORES", "episode_score", "rank_weights",
           "staleness_weights"]
