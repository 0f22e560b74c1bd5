"""Hand-designed baselines for the snake_gym tasks: the paper's fixed-offset controllers as policies with
stable-baselines3's ``predict`` (``baselines/policies.py`` is the manual).

    >>> import gymnasium as gym, snake_gym
    >>> from baselines import PositionCompliance
    >>> policy = PositionCompliance()                       # the paper's IV-B: rho_A = 0.1, rho_phi = 0.05 rad
    >>> env = gym.make("SnakeGym/PoleHeld-v2", **policy.env_kwargs)
    >>> obs, info = env.reset(seed=0)
    >>> action, _ = policy.predict(obs)
"""

import json
from functools import lru_cache
from pathlib import Path

from baselines.policies import CurvatureCompliance, FixedOffsets, OpenLoopPolicy, PositionCompliance

#: The grid search's result (``scripts/tune_fixed_offsets.py``), shipped with the package.
TUNED_FIXED_OFFSETS = Path(__file__).with_name("fixed_offsets.json")
#: The fair selections (``scripts/fixed_baselines.py select``, :mod:`baselines.selection`), shipped with the package.
FIXED_SELECTION = Path(__file__).with_name("fixed_selection.json")
#: The scheduled rho's shipped law (``scripts/fit_schedule.py ship``, :mod:`baselines.schedule_fit`), once fitted.
SCHEDULED_RHO = Path(__file__).with_name("scheduled_rho.json")

#: The paper's three controllers at their defaults, by name.
PAPER_BASELINES = {
    "open loop": OpenLoopPolicy,
    "IV-A curvature compliance": CurvatureCompliance,
    "IV-B position compliance": PositionCompliance,
}

#: The fixed-offset grid searched (rad): ``rho_a`` with every ``rho_phi`` of either phase reference (a phase
#: offset with ``"estimate"``, a phase step per 50 ms period with ``"command"``: 0.5-4 rad/s).
#: ``scripts/tune_fixed_offsets.py`` searches it in one process, ``scripts/sweep.py --grid`` as Ray trials.
#: 0.15 in rho_a and 0.125, 0.15 in rho_phi were added when fixed offsets between the first grid's points
#: (0.1, 0.2) got over the widening step and taper in time where every grid point missed it.
TUNING_GRID = {"rho_a": (0.0, 0.05, 0.1, 0.15, 0.2, 0.3),
               "rho_phi": {"estimate": (0.02, 0.05, 0.1, 0.125, 0.15, 0.2, 0.314, 0.4),
                           "command": (0.025, 0.05, 0.1, 0.2)}}


def tuning_grid():
    """The grid points of :data:`TUNING_GRID` as ``(phase_reference, rho_a, rho_phi)``, in the search's order."""
    for reference, values in TUNING_GRID["rho_phi"].items():
        for rho_a in TUNING_GRID["rho_a"]:
            for rho_phi in values:
                yield reference, rho_a, rho_phi


def grid_winners(rows: list[dict]) -> tuple[dict, dict]:
    """``(best, most_successful)`` of one task's grid rows (each with ``mean_return`` and ``success_rate``): the
    highest mean return, and the highest success rate with the higher return breaking ties.  The one rule the
    tuning script and the sweeps' grid record both pick by."""
    return (max(rows, key=lambda r: r["mean_return"]),
            max(rows, key=lambda r: (r["success_rate"], r["mean_return"])))


@lru_cache(maxsize=1)
def tuned_fixed_offsets() -> dict:
    """The grid search's record: every grid point's mean return per task, the winners, seeds, command, commit."""
    return json.loads(TUNED_FIXED_OFFSETS.read_text())


def best_fixed_offsets(task_id: str, by: str = "return") -> FixedOffsets:
    """The fixed-offset policy that won the shipped grid search on ``task_id`` (a registered id at its
    defaults); the policy's ``env_kwargs`` set the task up for it.

    Args:
        by: ``"return"``: the highest mean return (the baseline a learned policy is compared with);
            ``"success"``: the highest success rate on the tuning seeds, the higher return breaking ties.

    Raises:
        KeyError: a task the search did not cover (the message lists those it did).
        ValueError: an unknown ``by``.
    """
    keys = {"return": "best", "success": "most_successful"}
    if by not in keys:
        raise ValueError(f"by must be 'return' or 'success', got {by!r}")
    tasks = tuned_fixed_offsets()["tasks"]
    if task_id not in tasks:
        raise KeyError(f"no tuned fixed offsets for {task_id!r}; tuned: {sorted(tasks)}")
    best = tasks[task_id][keys[by]]
    return FixedOffsets(best["rho_a"], best["rho_phi"], phase_reference=best["phase_reference"])


def most_successful_fixed_offsets(task_id: str) -> FixedOffsets:
    """``best_fixed_offsets(task_id, by="success")``, as a factory :func:`snake_gym.evaluation.evaluate` takes."""
    return best_fixed_offsets(task_id, by="success")


@lru_cache(maxsize=1)
def fixed_selection() -> dict:
    """The fair selections' record (:data:`FIXED_SELECTION`): every run's searched points, seeds and winner."""
    return json.loads(FIXED_SELECTION.read_text())


def family_fixed_offsets(task_id: str | None = None) -> FixedOffsets:
    """The best single fixed rho as one setting: the point of the highest success rate (the higher mean return
    breaking ties) over the family selection runs' draws pooled, among the points every run searched (every
    run searches the whole grid: 5 runs x 16 draws = 80 episodes a point).  One setting for every context,
    so ``task_id`` is ignored; the residual base of the family's learned policies.

    Each selection run's own winner is a run of the baseline "fixed rho (family)" in the tables over runs;
    this pooled point is what one would ship if asked for one setting.
    """
    # baselines.selection imports this module, so it is imported here, not at the top
    from baselines.selection import point_key, policy_of, winner

    runs = fixed_selection()["family"]["runs"]
    pooled: dict[tuple, list] = {}
    for run in runs:
        for row in run["rows"]:
            pooled.setdefault(point_key(row), []).append(row)
    rows = []
    for key, searched in pooled.items():
        if len(searched) == len(runs):
            successes = [s for row in searched for s in row["successes"]]
            returns = [r for row in searched for r in row["returns"]]
            rows.append({"key": key, "success_rate": sum(successes) / len(successes),
                         "mean_return": sum(returns) / len(returns)})
    return policy_of(winner(rows)["key"])


def scheduled_rho(task_id: str | None = None):
    """The shipped scheduled rho (:class:`baselines.scheduled.ScheduledRho`, :data:`SCHEDULED_RHO`): one law for
    every context, so ``task_id`` is ignored.

    Raises:
        FileNotFoundError: no law shipped yet (the message says how to fit and ship one).
    """
    from baselines.scheduled import ScheduledRho

    if not SCHEDULED_RHO.is_file():
        raise FileNotFoundError(f"{SCHEDULED_RHO} does not exist: no scheduled rho is shipped yet (python "
                                "scripts/fit_schedule.py fit, then validate, then ship)")
    return ScheduledRho.from_record(json.loads(SCHEDULED_RHO.read_text()))


#: The scheduled rho's name in every table (the shipped law; in the tables over runs, each fit's law a run).
SCHEDULED_NAME = "scheduled rho"


def scheduled_baselines() -> dict:
    """``{"scheduled rho": scheduled_rho}`` once a law is shipped (:data:`SCHEDULED_RHO`), else empty: the
    comparisons that name the baselines (the main job, the headline, a residual's base) take the scheduled rho
    from the moment it exists, and none is asked for a law that does not."""
    return {SCHEDULED_NAME: scheduled_rho} if SCHEDULED_RHO.is_file() else {}


#: The tuned fixed offsets by the names the evaluation's tables give them: factories ``task_id -> policy``.
TUNED_BASELINES = {"best fixed rho": best_fixed_offsets, "most successful fixed rho": most_successful_fixed_offsets}
#: Baselines a name resolves to (:func:`resolve_baseline`: a residual's base, a sweep's row) that the main job
#: does not evaluate as rows of its own: the family's single setting (its runs are in ``scripts/fixed_baselines.py``).
#: The best single fixed rho's name in every table (the family's selection, :func:`family_fixed_offsets`).
FAMILY_RHO = "fixed rho (family)"
SELECTED_BASELINES = {FAMILY_RHO: family_fixed_offsets}


def named_baselines() -> dict:
    """Every baseline by its name in the evaluation's tables, as :func:`snake_gym.evaluation.evaluate` takes
    them: the paper's three controllers (policies at their defaults) and the tuned fixed offsets (factories
    that pick per task).  The one resolver of these names: the evaluation, the sweeps, the robustness table,
    the cross-kernel runs and :class:`snake_gym.wrappers.ResidualAction` use it."""
    return {**{name: make() for name, make in PAPER_BASELINES.items()}, **TUNED_BASELINES}


def resolve_baseline(name: str, env_id: str | None = None) -> FixedOffsets:
    """The baseline named ``name`` (a key of :func:`named_baselines`) for task ``env_id``.

    Raises:
        ValueError: an unknown name, or a tuned one without a task the tuning covered.
    """
    entries = named_baselines() | SELECTED_BASELINES | scheduled_baselines()
    if name not in entries:
        raise ValueError(f"unknown baseline {name!r}; the names are {sorted(entries)}")
    entry = entries[name]
    if name in SELECTED_BASELINES or name == SCHEDULED_NAME:
        return entry(env_id)
    if name not in TUNED_BASELINES:
        return entry
    if env_id is None:
        raise ValueError(f"baseline {name!r} needs the task's id")
    try:
        return entry(env_id)
    except KeyError as err:
        raise ValueError(str(err)) from None


__all__ = ["FAMILY_RHO", "PAPER_BASELINES", "SELECTED_BASELINES", "TUNED_BASELINES", "TUNING_GRID", "CurvatureCompliance", "FixedOffsets", "OpenLoopPolicy",
           "PositionCompliance", "best_fixed_offsets", "family_fixed_offsets", "fixed_selection", "grid_winners", "most_successful_fixed_offsets", "named_baselines",
           "resolve_baseline", "scheduled_baselines", "scheduled_rho", "SCHEDULED_NAME", "tuned_fixed_offsets", "tuning_grid"]
