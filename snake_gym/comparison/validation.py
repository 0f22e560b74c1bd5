"""Choices made on the validation split only: the training runs on the family's ``validation`` split, and the
rule that picks the run to ship from them.

The evaluation seeds (100000 up) are touched only by the final tables.  Whatever is chosen (a checkpoint, a
learner's hyperparameters or curriculum settings, which run ships) is chosen on the ``validation`` split
(:mod:`snake_gym.envs.family`: poles and pipes of its own) at the validation seeds
(:func:`snake_gym.evaluation.validation_seeds`, 50000 up).  Each run plays the split's poles and its pipes
apart (:data:`VALIDATION_TASKS`), each on ``episodes`` seeds, and its validation success is their mean
weighted by the split's shares (two thirds poles, one third pipes), so that the rule sees both.
"""

from __future__ import annotations

import numpy as np

import snake_gym
from snake_gym.comparison.runs import journalled, learned_run
from snake_gym.envs.family import FAMILY_KIND_SHARES, PIPE_KINDS, POLE_KINDS, FamilyDistribution
from snake_gym.evaluation import Task, validation_seeds
from snake_gym.learned import model_digest

#: Validation episodes per run and part (poles, pipes), by default.
VALIDATION_EPISODES = 30
#: The validation split's two parts, with their shares of its draws.
VALIDATION_TASKS = {
    "validation poles": (Task("validation poles", snake_gym.FAMILY_ID,
                              {"contexts": FamilyDistribution("validation", kinds=POLE_KINDS)}),
                         sum(FAMILY_KIND_SHARES["validation"][k] for k in POLE_KINDS)),
    "validation pipes": (Task("validation pipes", snake_gym.FAMILY_ID,
                              {"contexts": FamilyDistribution("validation", kinds=PIPE_KINDS)}),
                         sum(FAMILY_KIND_SHARES["validation"][k] for k in PIPE_KINDS)),
}
#: How ``scripts/generalist.py ship`` picks the run it ships, in the shipped metadata's words.
SHIP_RULE = ("the run of the median validation success over the training runs (the family's validation split, "
             "poles and pipes weighted by its shares, on the validation seeds 50000 up), the mean validation "
             "return breaking ties; no evaluation seed is read (scripts/generalist.py validate, then ship)")


def run_scores(episodes: dict, name: str) -> dict:
    """One run's validation figures from ``{(policy, task): [records]}``: success and mean return on each part,
    and the share-weighted ``success`` and ``mean_return``."""
    out = {}
    for part, (_, share) in VALIDATION_TASKS.items():
        records = episodes[(name, part)]
        out[part] = {"success": float(np.mean([r.success for r in records])),
                     "mean_return": float(np.mean([r.episode_return for r in records])), "episodes": len(records)}
    out["success"] = sum(out[p]["success"] * s for p, (_, s) in VALIDATION_TASKS.items())
    out["mean_return"] = sum(out[p]["mean_return"] * s for p, (_, s) in VALIDATION_TASKS.items())
    return out


def validation_record(command: str, scores: list[dict], key: str, episodes: int, wall_s: float) -> dict:
    """A validation record as ``validate`` writes it: the command, provenance, episodes per part, the scored
    entries under ``key`` (``"runs"``, ``"fits"``) and the wall time (s)."""
    from snake_gym.provenance import commit, stack

    return {"command": command, "commit": commit(), "stack": stack(), "episodes_per_part": episodes, key: scores,
            "wall_s": wall_s}


def summary_line(label: str, scores: dict) -> str:
    """One entry's validation figures in a line: ``"<label>: validation success 0.833 (poles 0.90, pipes 0.70)"``."""
    return (f"{label}: validation success {scores['success']:.3f} (poles {scores['validation poles']['success']:.2f}, "
            f"pipes {scores['validation pipes']['success']:.2f})")


def evaluate_validation(runs, episodes: int = VALIDATION_EPISODES, *, journals, workers: int,
                        label: str = "validation", row: str | None = None) -> list[dict]:
    """Every training run (:func:`snake_gym.comparison.runs.training_runs`) on the validation split's two
    parts, ``episodes`` validation seeds each (journalled, so an interrupted evaluation resumes; ``label``
    begins the journals' names: another set of runs, another label; ``row``: the runs' row, which names each
    run's policy, default the generalist's): a list of ``{"seed", "trial", "model_digest", **run_scores}``."""
    from snake_gym.comparison.names import GENERALIST, run_name

    seeds = validation_seeds(episodes)
    tasks = [task for task, _ in VALIDATION_TASKS.values()]
    out = []
    for run in runs:
        name = run_name(run["seed"], row or GENERALIST)
        digest = model_digest(run["model"])
        results = journalled(f"{label}-seed{run['seed']}-{episodes}", {name: learned_run(run)}, tasks, seeds,
                             folder=journals, workers=workers, extra=digest)
        by_cell: dict[tuple[str, str], list] = {}
        for r in results:
            by_cell.setdefault((r.policy, r.task), []).append(r.record)
        out.append({"seed": run["seed"], "trial": run["trial"], "model_digest": digest,
                    **run_scores(by_cell, name)})
    return out


def median_run(scores: list[dict]) -> int:
    """The index of the run :data:`SHIP_RULE` ships from :func:`evaluate_validation`'s list: the (lower) median
    validation success, the mean validation return breaking ties, then the order."""
    from snake_gym.comparison.scores import median_run as median

    if not scores:
        raise ValueError("no validated runs to choose from")
    return median([s["success"] for s in scores], [s["mean_return"] for s in scores])


def same_runs(runs, record: dict) -> bool:
    """Whether ``runs`` (:func:`snake_gym.comparison.runs.training_runs`) are the runs and models a validation
    record was made from."""
    return [(r["seed"], r["trial"], model_digest(r["model"])) for r in runs] == [
        (r["seed"], r["trial"], r["model_digest"]) for r in record["runs"]]


#: What the shipped generalist's tuning was (``family_ppo``: none).
UNTUNED = "none: the PoleFamily entry of snake_gym/hyperparams/ppo.yml as written, one configuration"


def shipped_record(record: dict, runs, chosen: int, file: str = "docs/evaluation/generalist_validation.json",
                   tuning: str = UNTUNED) -> dict:
    """What a shipped generalist's metadata says of its choice (under ``"generalist"``): the rule, the run
    chosen, every run's validation figures, the training budget (``tuning``: how its configuration was
    chosen), and the validation record's provenance (``file``: where it is)."""
    return {"rule": SHIP_RULE, "chosen_seed": runs[chosen]["seed"], "trial": runs[chosen]["trial"],
            "runs": record["runs"],
            "budget": {"steps_per_run": [r["training"].get("steps") for r in runs],
                       "wall_s_per_run": [r["training"].get("wall_s") for r in runs],
                       "hyperparameter_tuning": tuning},
            "validation": {"file": file, "commit": record["commit"], "command": record["command"]}}


__all__ = ["summary_line", "validation_record", "same_runs", "shipped_record", "SHIP_RULE", "VALIDATION_EPISODES", "VALIDATION_TASKS", "evaluate_validation", "median_run", "run_scores"]
