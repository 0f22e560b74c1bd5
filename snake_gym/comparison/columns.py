"""The columns of a comparison: named contexts, their variants and the family's splits, each a task on seeds.

A column is one :class:`snake_gym.evaluation.Task` on a list of evaluation seeds, with the named context it
belongs to (None for a family split) and its group.  The groups, in the tables' order:

* ``named``: the named contexts at their defaults;
* ``named x2``: each at twice its duration (:func:`scaled_task`, the duration from
  :meth:`snake_gym.envs.context.ContextDistribution.scaled`): a policy that reaches the goal and lets go
  later fails there;
* ``physics step 1.25 ms`` and ``domain randomisation``: each with MuJoCo's step at 1.25 ms instead of 2.5,
  and under domain randomisation;
* the family's splits (``train``, ``test_interpolation``, ``test_extrapolation``, ``test_pipe``), drawn per
  episode.
"""

from __future__ import annotations

from dataclasses import dataclass

import snake_gym
from snake_gym.envs.context import NAMED_CONTEXTS
from snake_gym.evaluation import Task, evaluation_seeds

#: The variants of a named context: group -> (the suffix of its columns' names, the task's arguments; None:
#: twice the duration).
VARIANTS = {"named x2": (" x2", None), "physics step 1.25 ms": (" (physics step 1.25 ms)", {"physics_dt": 0.00125}),
            "domain randomisation": (" (domain randomisation)", {"domain_randomization": True})}
#: The family's splits, in the tables' order.
SPLITS = ("train", "test_interpolation", "test_extrapolation", "test_pipe")
#: Every group, in the tables' order.
GROUPS = ("named", *VARIANTS, *SPLITS)


@dataclass(frozen=True)
class Column:
    """One column of a score matrix: ``task`` on ``seeds``, of named context ``context`` (None: a split)."""

    name: str
    task: Task
    seeds: tuple[int, ...]
    context: str | None
    group: str


def scaled_task(task: Task, factor: float = 2.0) -> Task:
    """``task`` (a named task) with every episode ``factor`` times as long, named ``"<name> x<factor>"``: its
    context's :meth:`~snake_gym.envs.context.ContextDistribution.scaled` duration as ``episode_duration``."""
    worlds = NAMED_CONTEXTS[snake_gym.task_name(task.env_id)].scaled(factor).fixed_worlds()
    return Task(f"{task.name} x{factor:g}", task.env_id, {**task.kwargs, "episode_duration": worlds[0].duration_s})


def main_job_tasks() -> tuple[list[Task], list[Task]]:
    """The main job's tasks (``scripts/evaluate.py``): ``(named, every)``, the named tasks at their defaults
    (``PoleClimb-v2``, ...), and those followed by each pole task at twice its duration (``PoleClimb-v2 x2``;
    the pipe tasks have no such row, to keep the job's time: a pipe's step costs 1.75x a pole's)."""
    named = [Task(env_id.split("/")[1], env_id) for env_id in snake_gym.TASK_IDS]
    twice = [scaled_task(t) for t in named
             if not NAMED_CONTEXTS[snake_gym.task_name(t.env_id)].fixed_worlds()[0].pole.inside]
    return named, named + twice


def columns(contexts, *, named_seeds: int, variants=tuple(VARIANTS), variant_seeds: int = 0, splits=(),
            split_seeds: int = 0) -> list[Column]:
    """The columns: each of ``contexts`` (named contexts) on ``named_seeds`` evaluation seeds, then each of
    ``variants`` (groups of :data:`VARIANTS`) of every context on ``variant_seeds``, then each of ``splits``
    on ``split_seeds`` draws."""
    named = [Task(name, snake_gym.task_id(name)) for name in contexts]
    out = [Column(t.name, t, tuple(evaluation_seeds(named_seeds)), t.name, "named") for t in named]
    for group in variants:
        suffix, kwargs = VARIANTS[group]
        for t in named:
            task = scaled_task(t) if kwargs is None else Task(t.name + suffix, t.env_id, dict(kwargs))
            out.append(Column(task.name, task, tuple(evaluation_seeds(variant_seeds)), t.name, group))
    for split in splits:
        task = Task(split, snake_gym.FAMILY_ID, {"contexts": split})
        out.append(Column(split, task, tuple(evaluation_seeds(split_seeds)), None, split))
    return out


def by_seeds(cols: list[Column]) -> dict[tuple[int, ...], list[Column]]:
    """The columns grouped by their seeds (one evaluation per group), in order of first appearance."""
    out: dict[tuple[int, ...], list[Column]] = {}
    for c in cols:
        out.setdefault(c.seeds, []).append(c)
    return out


def indices(cols, group: str) -> list[int]:
    """The indices of the columns of ``group`` (``cols``: columns, or a record's ``{name: group}``)."""
    groups = [c.group for c in cols] if not isinstance(cols, dict) else list(cols.values())
    return [j for j, g in enumerate(groups) if g == group]
