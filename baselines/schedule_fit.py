"""Fitting the scheduled rho (:mod:`baselines.scheduled`) by CMA-ES on the training family's draws (issue 36).

A fit is one run of CMA-ES (Hansen's covariance matrix adaptation evolution strategy, as the ``cmaes``
package implements it: the library that Optuna's CMA-ES sampler is built on, pure numpy, with a generator
of its own that the fit seeds) over the law's 12 parameters, from the best single fixed rho
(:meth:`~baselines.scheduled.ScheduledRho.constant`).  Each generation draws ``population`` laws and plays
every one on the same ``draws`` draws of ``PoleFamily-v1``'s ``train`` split (common seeds: the ranking
within a generation is not made by the draws), seeds of the fit and generation of their own
(:func:`fit_seeds`: 20000 up, a block of 5000 a fit, below the validation seeds).  The objective is the
success rate, with the mean return breaking ties (:func:`score`).

A fit is resumable: after every generation it writes ``<folder>/fit-<k>/fit.json`` (``scripts/fit_schedule.py``:
``docs/sweeps/schedule_fits/``, outside the packages, whose JSON files the code digest reads), its configuration,
provenance and every generation's candidates with their scores (small: the record to commit).  That record
is the fit's whole state: run again with the same configuration, the fit makes the strategy again by telling
it each recorded generation (the candidates played and their scores; JSON keeps every float exactly) and
goes on.  CMA-ES's generator is reseeded before each generation's draws from the fit's seeds, so an
interrupted fit ends where an uninterrupted one does, bit for bit (``tests/test_scheduled.py``).  Asked
for more generations than it holds, a finished fit goes on in the same way: a fit of 11 generations extended
to 20 is the fit of 20.  The law a fit gives is its distribution's final mean (``fit.json``'s
``final``); which fit's law ships is chosen on the validation split, as every other choice.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from baselines.scheduled import FEATURES, N_PARAMETERS, OFFSETS, ScheduledRho
from snake_gym.atomic_files import write_text
from snake_gym.evaluation import VALIDATION_SEED_START

#: The fits' seeds: fit ``k`` draws from ``FIT_SEED_START + FIT_SEED_STRIDE k`` up (above the fixed rho's
#: selection runs, 1000-5999, and the feature probe's 19000 up; below the validation seeds).
FIT_SEED_START, FIT_SEED_STRIDE = 20000, 5000
#: The return that the tie-break's tanh scales, and the tie-break's half-width in episodes' worth of success
#: (below 1/2: the best tie-break less the worst stays below one success).
RETURN_SCALE, TIE_BREAK = 200.0, 0.45


def fit_seeds(fit: int, generation: int, draws: int) -> list[int]:
    """The ``draws`` seeds of generation ``generation`` of fit ``fit``.

    Raises:
        ValueError: a negative fit or generation, fewer than one draw, a fit's block of seeds overrun, or
            the validation seeds reached.
    """
    if fit < 0 or generation < 0 or draws < 1:
        raise ValueError(f"need fit >= 0, generation >= 0 and draws >= 1, got {fit!r}, {generation!r}, {draws!r}")
    if (generation + 1) * draws > FIT_SEED_STRIDE:
        raise ValueError(f"{generation + 1} generations of {draws} draws overrun a fit's {FIT_SEED_STRIDE} seeds")
    start = FIT_SEED_START + FIT_SEED_STRIDE * fit + generation * draws
    if start + draws > VALIDATION_SEED_START:
        raise ValueError(f"fit {fit} would reach the validation seeds ({VALIDATION_SEED_START} up)")
    return list(range(start, start + draws))


def score(successes, returns) -> float:
    """A candidate's score over its episodes: the success rate, plus a tie-break of the mean return that is
    always less than one episode's success is worth (``TIE_BREAK / n * tanh(mean return / RETURN_SCALE)``,
    within +-0.45 / n, so that two of them differ by less than 1 / n): one more success beats any return.

    Raises:
        ValueError: no episode, or successes and returns of different lengths.
    """
    s, r = np.asarray(successes, dtype=float), np.asarray(returns, dtype=float)
    if s.size < 1 or s.shape != r.shape:
        raise ValueError(f"need as many successes as returns, at least one; got {s.shape} and {r.shape}")
    return float(s.mean() + TIE_BREAK / s.size * math.tanh(r.mean() / RETURN_SCALE))


@dataclass(frozen=True)
class FitConfig:
    """One fit's settings: which fit (its seeds), how long, how wide, and where it starts."""

    #: The fit's index: its seeds' block (:func:`fit_seeds`) and CMA-ES's reseeding.
    fit: int
    generations: int
    #: Family draws per candidate and generation, the same for every candidate of a generation.
    draws: int
    #: Candidates per generation (CMA-ES's lambda; its default for 12 parameters is 11).
    population: int
    #: CMA-ES's initial step size, in the law's parameters (a tanh's argument).  0.02: on fit 0's first 12
    #: draws, where the start succeeds on 8, a first generation's 11 laws succeeded on 2 %, 8 %, 14 %, 27 % and
    #: 56 % of them on average at 0.5, 0.2, 0.1, 0.05 and 0.02, the best law on 25 %, 33 %, 42 %, 58 % and 83 %
    #: (docs/scheduled-rho.md, "A pilot").  CMA-ES widens the step where the steps agree.
    sigma: float = 0.02
    phase_reference: str = "command"
    #: The initial mean, the law's parameters flat (default: the best single fixed rho's, as a constant law).
    start: tuple = field(default=())

    def __post_init__(self):
        if self.generations < 1 or self.population < 2 or self.sigma <= 0:
            raise ValueError(f"need generations >= 1, population >= 2 and sigma > 0, got {self}")
        fit_seeds(self.fit, self.generations - 1, self.draws)  # the whole fit within its block
        if self.start and len(self.start) != N_PARAMETERS:
            raise ValueError(f"start must be {N_PARAMETERS} numbers, got {len(self.start)}")

    @property
    def episodes(self) -> int:
        """The fit's budget in episodes."""
        return self.generations * self.population * self.draws


def family_start(phase_reference: str = "command") -> tuple:
    """The best single fixed rho (:func:`baselines.family_fixed_offsets`) as a constant law's parameters, where
    its phase reference is ``phase_reference``; else the constant law of the middle of the fixed grid's
    offsets for that reference (rho_A 0.1 rad, rho_phi 0.05 rad with ``"command"``, 0.15 with ``"estimate"``)."""
    from baselines import family_fixed_offsets

    best = family_fixed_offsets()
    if best.env_kwargs["phase_reference"] == phase_reference:
        law = ScheduledRho.constant(best.rho_a, best.rho_phi, phase_reference=phase_reference)
    else:
        law = ScheduledRho.constant(0.1, 0.05 if phase_reference == "command" else 0.15,
                                    phase_reference=phase_reference)
    return tuple(float(v) for v in law.theta.ravel())


def family_population(laws: dict, seeds, workers: int) -> dict:
    """``{name: (successes, returns)}``: each law of ``laws`` on the family's ``train`` draws of ``seeds``."""
    import snake_gym
    from snake_gym.evaluation import Task, evaluate

    task = Task("PoleFamily train", snake_gym.FAMILY_ID)
    out: dict[str, tuple[list, list]] = {name: ([], []) for name in laws}
    for r in evaluate(laws, [task], list(seeds), n_workers=workers):
        out[r.policy][0].append(bool(r.record.success))
        out[r.policy][1].append(float(r.record.episode_return))
    return out


def run_fit(config: FitConfig, folder, *, workers: int = 1, evaluate_population=None, log=print) -> dict:
    """Run (or resume) the fit ``config`` in ``folder/fit-<k>/`` and return its record (``fit.json``).

    Args:
        evaluate_population: ``(laws, seeds, workers) -> {name: (successes, returns)}``; default
            :func:`family_population` (the family's ``train`` draws).  Tests pass a cheaper one.

    Raises:
        ValueError: the folder holds a fit of another configuration (start another folder or fit).
    """
    from cmaes import CMA

    from snake_gym.provenance import commit, stack

    evaluate_population = evaluate_population or family_population
    start = config.start or family_start(config.phase_reference)
    settings = {**asdict(config), "start": list(start)}
    where = Path(folder) / f"fit-{config.fit}"
    where.mkdir(parents=True, exist_ok=True)
    record_path = where / "fit.json"
    es = CMA(mean=np.array(start, dtype=float), sigma=config.sigma, population_size=config.population,
             seed=FIT_SEED_START + FIT_SEED_STRIDE * config.fit)
    if record_path.exists():
        record = json.loads(record_path.read_text())
        same = {k: v for k, v in record["config"].items() if k != "generations"}
        if same != {k: v for k, v in settings.items() if k != "generations"}:
            raise ValueError(f"{record_path} is a fit of {record['config']}, not of {settings}")
        if len(record["generations"]) > config.generations:
            raise ValueError(f"{record_path} has {len(record['generations'])} generations, more than the "
                             f"{config.generations} asked for")
        # more generations than the record's: the fit goes on, as the longer fit would have (its seeds and
        # CMA-ES's reseeding depend on the generation only)
        record["config"]["generations"] = config.generations
        record["budget"].update(generations=config.generations, episodes=config.episodes)
        for done in record["generations"]:  # the strategy again, from what each generation played
            es.tell([(np.array(c["theta"]), -c["score"]) for c in done["candidates"]])
    else:
        record = {"config": settings, "features": list(FEATURES), "offsets": list(OFFSETS), "generations": [],
                  "budget": {"generations": config.generations, "population": config.population,
                             "draws": config.draws, "episodes": config.episodes}}
    if len(record["generations"]) < config.generations:  # a finished fit run again writes nothing
        record.setdefault("made_by", []).append({"commit": commit(), "stack": stack(),
                                                 "date": time.strftime("%Y-%m-%d")})
    for generation in range(len(record["generations"]), config.generations):
        started = time.perf_counter()
        seeds = fit_seeds(config.fit, generation, config.draws)
        es.reseed_rng(seeds[0])  # what it draws depends on the fit and generation only, not on a resume
        thetas = [es.ask() for _ in range(es.population_size)]
        laws = {f"candidate {i}": ScheduledRho(t, phase_reference=config.phase_reference) for i, t in enumerate(thetas)}
        played = evaluate_population(laws, seeds, workers)
        candidates = [{"theta": [float(v) for v in t], "success_rate": float(np.mean(played[n][0])),
                       "mean_return": float(np.mean(played[n][1])), "score": score(*played[n])}
                      for n, t in zip(laws, thetas)]
        es.tell([(t, -c["score"]) for t, c in zip(thetas, candidates)])
        best = max(candidates, key=lambda c: c["score"])
        record["generations"].append({"generation": generation, "seeds": [seeds[0], seeds[-1]],
                                      "candidates": candidates, "mean_after": [float(v) for v in es.mean],
                                      "wall_s": round(time.perf_counter() - started, 1)})
        record["final"] = {"theta": [float(v) for v in es.mean], "generation": generation}
        record["done"] = generation + 1 == config.generations
        write_text(record_path, json.dumps(record, indent=1) + "\n")
        log(f"fit {config.fit} generation {generation}: best {best['success_rate']:.0%} "
            f"(return {best['mean_return']:.1f}), population mean success "
            f"{np.mean([c['success_rate'] for c in candidates]):.0%} ({record['generations'][-1]['wall_s']:.0f} s)")
    return record


def final_law(record: dict) -> ScheduledRho:
    """The law a fit's record (``fit.json``) gives: its distribution's final mean."""
    return ScheduledRho(record["final"]["theta"], phase_reference=record["config"]["phase_reference"])


# ------------------------------------------------------------------------------------ validation and shipping
#: How ``scripts/fit_schedule.py ship`` picks the fit whose law ships, in the shipped file's words.
SHIP_RULE = ("the fit of the highest validation success (the family's validation split, poles and pipes weighted "
             "by its shares, on the validation seeds 50000 up), the mean validation return breaking ties; no "
             "evaluation seed is read (scripts/fit_schedule.py validate, then ship)")


def fit_records(folder) -> list[dict]:
    """The finished fits' records under ``folder`` (``fit-<k>/fit.json`` with ``done``), by fit; none if
    there is none."""
    records = [json.loads(p.read_text()) for p in sorted(Path(folder).glob("fit-*/fit.json"))]
    return sorted((r for r in records if r.get("done")), key=lambda r: r["config"]["fit"])


def validate_fits(records: list[dict], episodes: int, *, workers: int = 1) -> list[dict]:
    """Each fit's final law (:func:`final_law`) on the validation split's poles and pipes apart, ``episodes``
    validation seeds each: ``[{"fit", "theta", **run_scores}]`` (:func:`snake_gym.comparison.validation.run_scores`:
    each part's success and return, and their share-weighted ``success`` and ``mean_return``)."""
    from snake_gym.comparison.validation import VALIDATION_TASKS, run_scores
    from snake_gym.evaluation import evaluate, validation_seeds

    laws = {f"fit {r['config']['fit']}": final_law(r) for r in records}
    results = evaluate(laws, [task for task, _ in VALIDATION_TASKS.values()], validation_seeds(episodes),
                       n_workers=workers)
    cells: dict[tuple[str, str], list] = {}
    for r in results:
        cells.setdefault((r.policy, r.task), []).append(r.record)
    return [{"fit": r["config"]["fit"], "theta": r["final"]["theta"], **run_scores(cells, name)}
            for name, r in zip(laws, records)]


def chosen_fit(scores: list[dict]) -> int:
    """The index in ``scores`` (:func:`validate_fits`) of the fit :data:`SHIP_RULE` ships."""
    if not scores:
        raise ValueError("no validated fit to choose from")
    return max(range(len(scores)), key=lambda i: (scores[i]["success"], scores[i]["mean_return"], -i))


def shipped_law(records: list[dict], validation: dict) -> dict:
    """The shipped file's contents (``baselines/scheduled_rho.json``): the chosen fit's law
    (:meth:`ScheduledRho.record`), the rule, every fit's validation figures, the budget, and provenance.

    Raises:
        ValueError: the validation record was made from other fits than ``records``.
    """
    if [s["fit"] for s in validation["fits"]] != [r["config"]["fit"] for r in records] or any(
            s["theta"] != r["final"]["theta"] for s, r in zip(validation["fits"], records)):
        raise ValueError("the validation record was made from other fits: run `validate` again")
    k = chosen_fit(validation["fits"])
    law = final_law(records[k])
    return {**law.record(), "rule": SHIP_RULE, "chosen_fit": records[k]["config"]["fit"],
            "validation": {"commit": validation["commit"], "command": validation["command"],
                           "episodes_per_part": validation["episodes_per_part"], "fits": validation["fits"]},
            "budget": {"episodes_per_fit": [r["budget"]["episodes"] for r in records],
                       "episodes": sum(r["budget"]["episodes"] for r in records),
                       "wall_s_per_fit": [round(sum(g["wall_s"] for g in r["generations"]), 1) for r in records]},
            "fits": [{"fit": r["config"]["fit"], "config": r["config"], "made_by": r["made_by"]} for r in records]}
