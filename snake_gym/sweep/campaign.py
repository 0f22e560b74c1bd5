"""Issue 38's campaign: the learners screened, then tuned, then run for the final table, as sweep trials that
resume across sittings (``scripts/campaign.py`` is the command line; the store is ``sweeps/learners``).

**Stages.**

* ``screen``: five variants (:data:`SCREEN`), three training seeds each, 1M steps, every one on the family's
  training split with contexts drawn uniformly: PPO with an MLP, PPO on 4 stacked frames, RecurrentPPO
  (``ppo_lstm``), TQC, each a residual on the family's fixed rho; and RecurrentPPO as a residual on the
  scheduled rho (``ppo_lstm_sched``: :data:`ON_SCHEDULED`).  Their hyperparameter files are
  ``snake_gym/hyperparams/campaign/`` (each says what it changes from the shipped generalist's and why).
  The fifth was added on 2026-12-24, after the first four's validation figures showed none at the
  scheduled rho's level (0.94; RecurrentPPO 0.87 over its seeds, on a base of 0.90): a residual on the
  better base starts where the learners have to arrive.  Its seeds hold the later choices back as any
  variant's do (:func:`best_variant`); the tuning of RecurrentPPO begun before it stays in the store, a
  tuning of the variant the screen chooses only if it still chooses RecurrentPPO.
* ``curriculum``: the screen's best on-policy variant again with Prioritized Level Replay
  (:mod:`snake_gym.curriculum`), the same seeds: whether the curriculum helps is a comparison of its own, made
  on the variant that would be kept (:func:`best_variant` reads the screen's validation figures, once every
  variant has every seed, or once the seeds still to run could not change the choice: no choice on part of
  the evidence).
* ``tune``: the best of the screen and the curriculum (every seed done, or the choice settled) tuned by
  Optuna's TPE sampler over :func:`tuning_space` (the exploration, the horizon, the hold-peak weight),
  :data:`TUNE_TRIALS` trials of :data:`TUNE_STEPS` steps on training seed 0, one process's one after
  another, or two processes' side by side (:func:`tune_next` asks for the next from a study rebuilt from the
  store's finished tuning trials and the settings of those under way, so the study resumes with the store;
  a process claims the trial it runs, :meth:`~snake_gym.sweep.store.TrialStore.claim`).  A successive
  halving of two rungs: the tuning's short trials, then the final runs at the full budget.
* ``final``: the tuning's best setting (its validation success, the return breaking ties) at 1M steps on
  training seeds 0-4 (:data:`FINAL_SEEDS`): the runs the protocol evaluates, and of which the validation rule
  ships one.

Every trial is evaluated on the family's validation split, its poles and pipes apart, 30 validation seeds each
(``eval_split="validation"``; :data:`snake_gym.comparison.validation.VALIDATION_TASKS`): nothing here reads an
evaluation seed.  The trials run seed by seed (every variant's seed 0 first), so that a sitting that ends
early leaves comparable variants; a trial cut short goes on from its newest checkpoint (every tenth of its
steps: 100k for 1M) at the next sitting (``resumable`` trials, :func:`snake_gym.sweep.run_sweep`).
:func:`status` is what ran, what is left (and how far a trial under way got) and the compute so far.

The trials finished before the worlds were seeded ``10 * seed + i`` (2026-12-24; SB3 seeds the model's
environment with the model's seed, over the seeds :func:`snake_gym.training.train` had given them) trained on
worlds seeded ``seed + i``: training seeds 0, 1 and 2 then had 7 of their 8 worlds' streams in common
(shifted by one world).  Those are the screen's first seven trials (PPO's three, PPO on stacked frames' three,
TQC's first); each later trial records its ``world_seeds`` in its training metadata.

RecurrentPPO's trials train with :class:`snake_gym.recurrent.SequenceLstmPolicy` since 2026-12-24 (the same
policy as sb3-contrib's, its updates' rounding apart, at 2.8x the speed): the screen's seed 0 trained with
sb3-contrib's policy, its seed 1 up to its 200k-step checkpoint too and then with the sequence policy (its
``training.segments`` give each part's code), every later one with the sequence policy.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

import snake_gym
from snake_gym.sweep.store import TrialStore
from snake_gym.sweep.trials import trial_id, training_trials

#: The campaign's hyperparameter files.
CONF = Path(__file__).resolve().parents[1] / "hyperparams" / "campaign"
#: The store, relative to the project (sweeps/ is where sweeps are kept; its trials are committed).
STORE = Path("sweeps") / "learners"
SEEDS = (0, 1, 2)
STEPS = 1_000_000
VALIDATION_EPISODES = 30
#: The curriculum's override (rl-zoo3's ``callback`` key; the sampler's defaults).
PLR = {"callback": [{"snake_gym.curriculum.LevelReplayCallback": {}}]}
#: The residual on the scheduled rho (the shipped law, ``baselines/scheduled_rho.json``) instead of the
#: family's fixed rho: :class:`snake_gym.wrappers.ResidualAction` on a law of the observation.
ON_SCHEDULED = {"env_wrapper": [{"snake_gym.wrappers.ResidualAction": {"baseline": "scheduled rho", "scale": 0.5}}]}
#: The screen's variants: name -> (algorithm, hyperparameter file, overrides).
SCREEN = {
    "ppo": ("ppo", "ppo.yml", {}),
    "ppo_stack4": ("ppo", "ppo.yml", {"frame_stack": 4}),
    "ppo_lstm": ("ppo_lstm", "ppo_lstm.yml", {}),
    "tqc": ("tqc", "tqc.yml", {}),
    "ppo_lstm_sched": ("ppo_lstm", "ppo_lstm.yml", ON_SCHEDULED),
}
ON_POLICY = ("ppo", "ppo_lstm")
TUNE_TRIALS = 16
TUNE_STEPS = 300_000
TUNE_SEED = 0
#: TPE's first trials are drawn at random (Optuna's n_startup_trials).
TUNE_STARTUP = 6
FINAL_SEEDS = (0, 1, 2, 3, 4)
#: The tuning's name for the shaping's weight (not a key of the entry: :func:`overrides` makes it one).
SHAPING = "shaping_weight"
STAGES = ("screen", "curriculum", "tune", "final")


def tuning_space(algo: str) -> dict[str, tuple[str, float, float]]:
    """The tuning's space for ``algo``: override key -> (``"log"`` or ``"float"``, low, high).  The entropy
    bonus and the initial action noise for PPO and RecurrentPPO (TQC learns its entropy's weight, SAC's way,
    and its ``log_std_init`` acts only with gSDE), gamma within 0.998-0.999, and the hold-peak weight that
    ``held_ppo`` learned with 3.0 (default 0.5), and the weight of potential-based shaping on the climb
    (:class:`snake_gym.sb3.VecPotentialShaping`, per m; 0: none), so that the tuning says whether it helps."""
    space = {"gamma": ("float", 0.998, 0.999), "env_kwargs.hold_peak_cost_weight": ("float", 0.5, 3.0),
             SHAPING: ("float", 0.0, 20.0)}
    if algo in ON_POLICY:
        space = {"ent_coef": ("log", 1e-4, 3e-2), "policy_kwargs.log_std_init": ("float", -1.5, 0.0), **space}
    return space


def overrides(params: dict) -> dict:
    """A tuning trial's settings as the entry's overrides: each as it is, but the shaping's weight, which
    becomes a ``vec_env_wrapper`` of :class:`~snake_gym.sb3.VecPotentialShaping` at the trial's gamma (none
    at weight 0)."""
    out = {k: v for k, v in params.items() if k != SHAPING}
    if params.get(SHAPING):
        out["vec_env_wrapper"] = [{"snake_gym.sb3.VecPotentialShaping": {
            "weight": float(params[SHAPING]), "gamma": float(params.get("gamma", 0.99))}}]
    return out


def _variants() -> dict[str, tuple[str, str, dict]]:
    """Every variant the screen and the curriculum stage can run: name -> (algorithm, file, overrides)."""
    return {**SCREEN, **{f"{n}_plr": (a, c, {**o, **PLR}) for n, (a, c, o) in SCREEN.items() if a in ON_POLICY}}


def variant_trials(name: str, algo: str, conf: str, settings: dict, seeds=SEEDS, steps: int = STEPS,
                   episodes: int = VALIDATION_EPISODES) -> list[dict]:
    """One variant's training trials (``settings``: its overrides of the entry), a trial per seed, each tagged
    with the variant's name."""
    trials = []
    for seed in seeds:
        (trial,) = training_trials([algo], [snake_gym.FAMILY_ID], [seed], steps,
                                   {k: [v] for k, v in settings.items()}, conf={algo: CONF / conf},
                                   eval_episodes=episodes, eval_split="validation")
        trials.append({**trial, "variant": name})
    return trials


def stage_trials(stage: str, store: TrialStore | None = None, seeds=SEEDS, steps: int = STEPS,
                 episodes: int = VALIDATION_EPISODES) -> list[dict]:
    """A stage's trials in the order they run (seed by seed).

    Raises:
        ValueError: an unknown stage; ``curriculum`` before the screen has a best on-policy variant.
    """
    if stage == "screen":
        variants = dict(SCREEN)
    elif stage == "curriculum":
        best = best_variant(store, on_policy=True) if store is not None else None
        if best is None:
            raise ValueError("the curriculum stage needs the screen's validation figures first (run the screen)")
        algo, conf, extra = SCREEN[best]
        variants = {f"{best}_plr": (algo, conf, {**extra, **PLR})}
    elif stage == "final":
        tuned = best_tuned(store) if store is not None else None
        if tuned is None:
            raise ValueError(f"the final stage needs the tuning's {TUNE_TRIALS} trials first (run the tune stage)")
        variant, params = tuned
        algo, conf, base = _variants()[variant]
        trials = variant_trials(f"{variant}_final", algo, conf, {**base, **overrides(params)}, seeds=FINAL_SEEDS,
                                steps=steps, episodes=episodes)
        return [{**t, "tune_params": params} for t in trials]
    elif stage == "tune":
        nxt = tune_next(store) if store is not None else None
        return [] if nxt is None else [nxt]
    else:
        raise ValueError(f"stage must be one of {STAGES}, got {stage!r}")
    per_variant = [variant_trials(n, *v, seeds=seeds, steps=steps, episodes=episodes) for n, v in variants.items()]
    return [trials[k] for k in range(len(seeds)) for trials in per_variant]


def _tuned_variant(store: TrialStore) -> str:
    best = best_variant(store, curriculum=True)
    if best is None:
        raise ValueError("the tune stage needs the screen's and the curriculum's choice first: every seed of their "
                         "variants, or enough of them to settle it (run the screen and the curriculum)")
    return best


def tuning_history(store: TrialStore) -> tuple[str, list[dict]]:
    """The variant tuned and its finished tuning trials' entries (oldest first)."""
    variant = _tuned_variant(store)
    entries = finished(store).get(f"{variant}_tune", [])
    return variant, sorted(entries, key=lambda e: e["finished"])


def pending_tuning(store: TrialStore) -> list[dict]:
    """The tuning trials claimed and not done (:meth:`TrialStore.claims`: under way in a live process, or cut
    short), of the variant tuned, in the order they were claimed: each ``{"id", "config", "held"}``.  The
    claims and their locks are read before the entries: a trial another process finishes meanwhile (its entry
    saved, then its folder removed) is then either pending and not yet done, or done."""
    claims = store.claims()
    held = {tid: store.held(tid) for tid in claims}
    variant = _tuned_variant(store)
    done = {tid for tid, e in store.entries().items() if e.get("status") == "done"}
    out = []
    for tid, c in claims.items():
        if tid in done or c["config"].get("variant") != f"{variant}_tune":
            continue
        try:
            if trial_id(c["config"]) != tid:
                continue
        except (KeyError, TypeError, ValueError):  # not a whole trial's configuration
            continue
        out.append({"id": tid, "config": c["config"], "held": held[tid]})
    return out


def tune_next(store: TrialStore, n_trials: int = TUNE_TRIALS, steps: int = TUNE_STEPS) -> dict | None:
    """The next tuning trial (None once ``n_trials`` are done or under way): a claimed trial that no live
    process holds (cut short: it goes on), else a new one from Optuna's TPE sampler, seeded with the number of
    trials done and under way, asked from a study rebuilt from the finished tuning trials' settings and
    validation successes and the settings of those under way (running trials, with Optuna's ``constant_liar``
    (its default in Optuna 5): each counts as the worst so far, so that two processes tuning side by side do
    not ask for the same region), so that the same store asks for the same next trial.  With nothing under
    way, this is the sequential study's next trial (the liar acts on running trials only); with trials under
    way, TPE's random start (:data:`TUNE_STARTUP` finished trials) may last a trial or two longer.

    Raises:
        ValueError: the variant to tune is not settled yet (:func:`best_variant`).
    """
    import optuna

    pending = pending_tuning(store)
    variant, history = tuning_history(store)  # read after the claims (pending_tuning)
    pending = [p for p in pending if p["id"] not in {e["id"] for e in history}]  # finished meanwhile
    for p in pending:
        if not p["held"]:
            return p["config"]
    if len(history) + len(pending) >= n_trials:
        return None
    algo, conf, base = _variants()[variant]
    space = tuning_space(algo)
    distributions = {k: optuna.distributions.FloatDistribution(lo, hi, log=kind == "log")
                     for k, (kind, lo, hi) in space.items()}
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(direction="maximize", sampler=optuna.samplers.TPESampler(
        seed=len(history) + len(pending), n_startup_trials=TUNE_STARTUP, constant_liar=True))
    for e in history:
        study.add_trial(optuna.trial.create_trial(params=e["config"]["tune_params"], distributions=distributions,
                                                  value=e["validation"]["success"]))
    for p in pending:
        study.add_trial(optuna.trial.create_trial(params=p["config"]["tune_params"], distributions=distributions,
                                                  state=optuna.trial.TrialState.RUNNING))
    params = {k: float(v) for k, v in study.ask(distributions).params.items()}
    (trial,) = variant_trials(f"{variant}_tune", algo, conf, {**base, **overrides(params)}, seeds=[TUNE_SEED],
                              steps=steps)
    return {**trial, "tune_params": params}


def best_tuned(store: TrialStore, n_trials: int = TUNE_TRIALS) -> tuple[str, dict] | None:
    """The tuned variant and its best tuning trial's settings (validation success, then return), once
    ``n_trials`` are done; else None."""
    try:
        variant, history = tuning_history(store)
    except ValueError:
        return None
    if len(history) < n_trials:
        return None
    best = max(history, key=lambda e: (e["validation"]["success"], e["validation"]["mean_return"]))
    return variant, dict(best["config"]["tune_params"])


def _regenerated(config: dict) -> dict | None:
    """The trial the campaign's files and code make today for a stored trial's variant, seed and (tuning)
    settings: the same id means the stored trial is still the campaign's."""
    name, seed, variants = config.get("variant"), config.get("seed"), _variants()
    head, _, stage = name.rpartition("_") if name else ("", "", "")
    if name in variants:
        return variant_trials(name, *variants[name], seeds=[seed])[0]
    if stage in ("tune", "final") and head in variants and "tune_params" in config:
        algo, conf, base = variants[head]
        trial = variant_trials(name, algo, conf, {**base, **overrides(config["tune_params"])}, seeds=[seed],
                               steps=TUNE_STEPS if stage == "tune" else STEPS)[0]
        return {**trial, "tune_params": config["tune_params"]}
    return None


def finished(store: TrialStore) -> dict[str, list[dict]]:
    """The store's finished trials by variant: ``{variant: [entry, ...]}`` in seed order; only those the
    campaign's files still make (a trial of an edited file, or of a variant no longer run, is left out)."""
    out: dict[str, list[dict]] = {}
    for entry in store.entries().values():
        config = entry.get("config", {})
        if config.get("variant") is None or entry.get("status") != "done" or not entry.get("validation"):
            continue
        again = _regenerated(config)
        if again is not None and trial_id(again) == entry["id"]:
            out.setdefault(config["variant"], []).append(entry)
    return {v: sorted(es, key=lambda e: e["config"]["seed"]) for v, es in sorted(out.items())}


def stale_trials(store: TrialStore) -> set[str]:
    """The ids of the store's finished trials of a variant the campaign runs that its files no longer make (an
    edited hyperparameter file, changed settings): left out of every choice and table, as :func:`finished`
    leaves them out.  Trials of variants the campaign does not know are not its to judge, and are not listed."""
    out = set()
    for tid, entry in store.entries().items():
        config = entry.get("config", {})
        if config.get("variant") is None or entry.get("status") != "done":
            continue
        again = _regenerated(config)
        if again is not None and trial_id(again) != tid:
            out.add(tid)
    return out


#: Mean successes closer than this are a tie (a float sum's rounding is not evidence).
TIE = 1e-9


def best_variant(store: TrialStore, on_policy: bool = False, curriculum: bool = False) -> str | None:
    """The variant of the highest mean validation success over its seeds of :data:`SEEDS` (mean validation
    return breaking ties), among the screen's (``on_policy``: PPO's and RecurrentPPO's only; ``curriculum``:
    and the curriculum stage's, the best on-policy variant's with PLR, begun or not, and any other begun),
    once the seeds still to run cannot change it; None before (a choice among the finished ones only would
    select on part of the evidence).

    The choice is made when every one of them has every seed done, or earlier when it is already determined:
    a variant whose mean success is bound to be above every other's, whatever its and their seeds still to
    run score (a success lies in [0, 1]: a variant's mean is at least its done seeds' sum over len(SEEDS), at
    most that plus its missing seeds' share).  A variant not begun can still score 1 on every seed, so it
    holds every choice back; bounds within :data:`TIE` of each other wait (the return breaks ties only between
    complete variants), so an early choice is the one all the seeds would make."""
    variants = _variants() if curriculum else SCREEN
    considered = [v for v in SCREEN if not on_policy or variants[v][0] in ON_POLICY]
    done = finished(store)
    if curriculum:  # the curriculum's variant of the best on-policy one, whether begun or not, and any begun
        base = best_variant(store, on_policy=True)
        if base is None:
            return None
        considered += [v for v in variants if v not in SCREEN and (v == f"{base}_plr" or v in done)]
    scored, bounds, complete = [], {}, True
    for variant in considered:
        by_seed = {e["config"]["seed"]: e for e in done.get(variant, []) if e["config"]["seed"] in SEEDS}
        total = sum(e["validation"]["success"] for e in by_seed.values())
        missing = len(SEEDS) - len(by_seed)
        bounds[variant] = (total / len(SEEDS), (total + missing) / len(SEEDS))
        if missing:
            complete = False
            continue
        scored.append((round(total / len(SEEDS) / TIE),
                       np.mean([e["validation"]["mean_return"] for e in by_seed.values()]), variant))
    if complete:
        return max(scored)[2] if scored else None
    for variant, (low, _) in bounds.items():
        if all(low > high + TIE for other, (_, high) in bounds.items() if other != variant):
            return variant
    return None


def status(store: TrialStore, stages=STAGES) -> dict:
    """What ran (each variant's seeds, validation success and return, steps, wall time), what is left (the
    stages' trials not finished), and the compute so far (s, on whatever machine each trial ran: its host is
    kept)."""
    done = finished(store)
    variants = {}
    for variant, entries in done.items():
        variants[variant] = {
            "seeds": [e["config"]["seed"] for e in entries],
            **{f"validation_{k}": [_figures(e)[k] for e in entries] for k in ("success", "poles", "pipes")},
            "validation_return": [_figures(e)["mean_return"] for e in entries],
            "steps": [e["training"]["steps"] for e in entries],
            "wall_s": [round(e["wall_s"], 1) for e in entries],
            "hosts": sorted({e["host"] for e in entries}), "codes": sorted({e["code"] for e in entries}),
            # the residual bases its seeds trained on (a trial names its base, "fixed rho (family)" or "scheduled
            # rho"; one shipped anew between seeds would pool seeds of different bases): their number
            "residual_bases": len({json.dumps((e.get("training") or {}).get("residual"), sort_keys=True)
                                   for e in entries}),
        }
    left = []
    stored = {tid for tid, e in store.entries().items() if e.get("status") == "done"}
    for stage in stages:
        try:  # the tuning's trials are asked for one at a time: those under way, and how many more are left
            if stage == "tune":
                pending = pending_tuning(store)
                history = tuning_history(store)[1]  # read after the claims (pending_tuning)
                pending = [p for p in pending if p["id"] not in {e["id"] for e in history}]
                done_tuning = len(history)
                left += [{"stage": stage, "variant": p["config"]["variant"], "seed": p["config"]["seed"],
                          "id": p["id"]} for p in pending]
                more = TUNE_TRIALS - done_tuning - len(pending)
                if more > 0:
                    nxt = tune_next(store) if all(p["held"] for p in pending) else None  # else: it resumes one
                    left.append({"stage": stage, "waiting": f"{more} more of {TUNE_TRIALS} tuning trials",
                                 **({"id": trial_id(nxt)} if nxt is not None else {})})
                continue
            trials = stage_trials(stage, store)
        except ValueError as err:
            left.append({"stage": stage, "waiting": str(err)})
            continue
        left += [{"stage": stage, "variant": t["variant"], "seed": t["seed"], "id": trial_id(t)} for t in trials
                 if trial_id(t) not in stored]
    under_way = store.partial()
    for item in left:  # a trial cut short shows how far it got (its newest checkpoint)
        if item.get("id") in under_way:
            item["partial"] = under_way[item["id"]]
    # every trial under way counts in the compute, also one that no stage lists now (a tuning trial of a
    # variant the screen's new seeds may yet unseat)
    listed = {x.get("id") for x in left}
    elsewhere = [{"id": tid, "partial": part} for tid, part in sorted(under_way.items())
                 if tid not in stored and tid not in listed]
    wall = sum(sum(v["wall_s"]) for v in variants.values())
    wall += sum(part["wall_s"] for tid, part in under_way.items() if tid not in stored)
    return {"variants": variants, "left": left, "under_way_elsewhere": elsewhere,
            "trials_done": sum(len(v["seeds"]) for v in variants.values()),
            "compute_s": round(wall, 1), "best_screened": best_variant(store),
            "best_on_policy": best_variant(store, on_policy=True), "best_tuned": best_tuned(store),
            "discarded": discarded(store), "tuning": tuning_table(store)}


def tuning_table(store: TrialStore) -> list[dict]:
    """The tuning's finished trials in the order they finished (:func:`tuning_history`), or, while the variant
    to tune is not settled (again), every tuning trial in the store: each ``{"variant", "params", "success",
    "poles", "pipes", "mean_return", "wall_s"}`` (validation figures)."""
    try:
        _, history = tuning_history(store)
    except ValueError:
        history = sorted((e for variant, entries in finished(store).items() if variant.endswith("_tune")
                          for e in entries), key=lambda e: e["finished"])
    return [{"variant": e["config"]["variant"], "params": dict(e["config"]["tune_params"]), **_figures(e),
             "wall_s": round(e["wall_s"], 1)} for e in history]


def _figures(entry: dict) -> dict:
    """A finished trial's validation figures as the status shows them: ``{"success", "poles", "pipes",
    "mean_return"}`` (the successes share-weighted, then on the poles and the pipes apart)."""
    v = entry["validation"]
    return {"success": round(v["success"], 4), "poles": round(v["validation poles"]["success"], 4),
            "pipes": round(v["validation pipes"]["success"], 4), "mean_return": round(v["mean_return"], 2)}


def _tuned_names(tuning: list[dict]) -> str:
    """The variants the tuning's trials tuned (one, once the choice is settled)."""
    return ", ".join(sorted({t["variant"].removesuffix("_tune") for t in tuning}))


def discarded(store: TrialStore) -> list[dict]:
    """The variants tried and discarded, once the choice they lost is made (the screen's and the
    curriculum's, each against the variant tuned, :func:`best_variant` with the curriculum's).  Each
    ``{"variant", "stage", "lost_to", "seeds", "mean_success"}`` over its seeds of :data:`SEEDS` done (a
    variant the bounds discarded early has fewer; ``mean_success`` None with none)."""
    done, out = finished(store), []
    tuned = best_variant(store, curriculum=True)
    if tuned is None:
        return out
    for variant in [*SCREEN, *(v for v in _variants() if v not in SCREEN and v in done)]:
        if variant == tuned:
            continue
        entries = [e for e in done.get(variant, []) if e["config"]["seed"] in SEEDS]
        out.append({"variant": variant, "stage": "screen" if variant in SCREEN else "curriculum", "lost_to": tuned,
                    "seeds": [e["config"]["seed"] for e in entries],
                    "mean_success": round(float(np.mean([e["validation"]["success"] for e in entries])), 4)
                    if entries else None})
    return out


#: The bar a learner must clear, played on the same validation episodes (:func:`reference_scores`).
REFERENCES = ("fixed rho (family)", "IV-A curvature compliance", "scheduled rho")


def reference_scores(episodes: int = VALIDATION_EPISODES, n_workers: int = 1) -> dict[str, dict]:
    """The fixed baselines :data:`REFERENCES` on the validation split's parts, on the seeds the trials are
    validated on: ``{name: run_scores}`` (:func:`snake_gym.comparison.validation.run_scores`)."""
    from baselines import resolve_baseline
    from snake_gym.comparison.validation import VALIDATION_TASKS, run_scores
    from snake_gym.evaluation import evaluate, validation_seeds

    policies = {name: resolve_baseline(name, snake_gym.FAMILY_ID) for name in REFERENCES}
    results = evaluate(policies, [t for t, _ in VALIDATION_TASKS.values()], validation_seeds(episodes),
                       n_workers=n_workers)
    by_cell: dict = {}
    for r in results:
        by_cell.setdefault((r.policy, r.task), []).append(r.record)
    return {name: run_scores(by_cell, name) for name in REFERENCES}


def status_markdown(state: dict, references: dict | None = None) -> str:
    """:func:`status` as the generalist page's campaign section, with the references' rows
    (``{"scores": reference_scores(), "machine": ...}``) where given."""
    lines = ["| variant | seeds | validation success (poles, pipes) | validation return | steps | wall time |",
             "|---|---|---|---|---|---|"]
    for name, r in (references or {}).get("scores", {}).items():
        lines.append(f"| reference: {name} | - | {r['success']:.2f} ({r['validation poles']['success']:.2f}, "
                     f"{r['validation pipes']['success']:.2f}) | {r['mean_return']:.1f} | - | - |")
    for variant, v in state["variants"].items():
        cells = ", ".join(f"{s:.2f} ({p:.2f}, {q:.2f})" for s, p, q in
                          zip(v["validation_success"], v["validation_poles"], v["validation_pipes"]))
        mixed = (f" (its seeds trained on {v['residual_bases']} different residual bases)"
                 if v.get("residual_bases", 1) > 1 else "")
        lines.append(f"| {variant}{mixed} | {', '.join(map(str, v['seeds']))} | {cells} | "
                     f"{', '.join(f'{r:.1f}' for r in v['validation_return'])} | "
                     f"{', '.join(f'{s / 1e6:.2f}M' for s in v['steps'])} | "
                     f"{', '.join(f'{w / 60:.0f} min' for w in v['wall_s'])} |")
    def under_way(x):
        p = x.get("partial")
        return f" (under way: {p['steps'] / 1e6:.2f}M steps, {p['wall_s'] / 60:.0f} min)" if p else ""

    left = [f"{x['variant']} seed {x['seed']}{under_way(x)}" if "variant" in x
            else f"{x['stage']}: {x['waiting']}{under_way(x)}" for x in state["left"]]
    lines += ["", f"Trials done: {state['trials_done']}; compute so far {state['compute_s'] / 3600:.1f} h.  "
              f"Left: {'; '.join(left) if left else 'nothing'}."]
    if state.get("under_way_elsewhere"):
        lines[-1] += "  Also under way (no stage asks for it now): " + "; ".join(
            f"{x['id']}{under_way(x)}" for x in state["under_way_elsewhere"]) + "."
    if state.get("tuning"):
        keys = sorted({k for t in state["tuning"] for k in t["params"]})
        best = state.get("best_tuned")
        lines += ["", f"The tuning of {_tuned_names(state['tuning'])} ({len(state['tuning'])} of {TUNE_TRIALS} "
                      f"trials of {TUNE_STEPS // 1000}k steps, training seed {TUNE_SEED}, in the order they "
                      "finished; the best in bold once all are done):", "",
                  "| trial | " + " | ".join(keys) + " | validation success (poles, pipes) | validation return | "
                  "wall time |", "|---" * (len(keys) + 4) + "|"]
        for i, t in enumerate(state["tuning"]):
            mark = "**" if best is not None and dict(best[1]) == t["params"] else ""
            lines.append(f"| {mark}{i}{mark} | " + " | ".join(f"{t['params'][k]:.4g}" if k in t["params"] else "-"
                                                             for k in keys)
                         + f" | {t['success']:.2f} ({t['poles']:.2f}, {t['pipes']:.2f}) | {t['mean_return']:.1f} | "
                           f"{t['wall_s'] / 60:.0f} min |")
    if state.get("discarded"):
        lines += ["", "Tried and discarded (mean validation success over the seeds done; the variant tuned is "
                      f"{state['discarded'][0]['lost_to']}): " + "; ".join(
                          f"{d['variant']} ({d['stage']}, seeds {', '.join(map(str, d['seeds']))}: "
                          f"{d['mean_success']:.2f})" if d["seeds"] else f"{d['variant']} ({d['stage']}, not run)"
                          for d in state["discarded"]) + "."]
    if references:
        lines += ["", f"The references: {references['episodes']} validation episodes per part, the trials' own "
                      f"seeds, on {references['machine']}."]
    return "\n".join(lines) + "\n"


def status_plot(state: dict, references: dict | None, path) -> None:
    """The status as a figure, saved to ``path``: each variant's validation success per seed (dots) and over
    its seeds (a bar), the references' (:func:`reference_scores`) as lines across; beside it the tuning's
    trials in the order they finished.  Nothing is drawn from an evaluation seed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from snake_gym.atomic_files import save_figure

    variants = {n: v for n, v in state["variants"].items() if not n.endswith("_tune")}
    tuning = state.get("tuning") or []
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), width_ratios=[max(len(variants), 1), 2 + len(tuning) / 4])
    ax = axes[0]
    for i, (name, v) in enumerate(variants.items()):
        ax.bar(i, float(np.mean(v["validation_success"])), color="0.85", edgecolor="0.4")
        ax.plot([i] * len(v["seeds"]), v["validation_success"], "o", color="C0")
    for k, (name, r) in enumerate((references or {}).get("scores", {}).items()):
        for a in axes:
            a.axhline(r["success"], color=f"C{k + 1}", linestyle="--", label=f"{name} {r['success']:.2f}")
    ax.set_xticks(range(len(variants)), list(variants), rotation=30, ha="right")
    ax.set_ylabel("validation success (share-weighted)")
    ax.set_title("screen and curriculum: seeds (dots), their mean (bars)", fontsize=10)
    ax = axes[1]
    ax.plot(range(len(tuning)), [t["success"] for t in tuning], "o-", color="C0")
    ax.set_xlim(-0.5, max(len(tuning), 1) - 0.5)
    ax.set_xlabel("tuning trial (in the order finished)")
    tuned = _tuned_names(tuning)
    ax.set_title(f"tuning{' of ' + tuned if tuned else ''}: {len(tuning)} of {TUNE_TRIALS} "
                 f"({TUNE_STEPS // 1000}k steps)", fontsize=10)
    for a in axes:
        a.set_ylim(0, 1.02)
    if references:
        axes[1].legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=100)
    plt.close(fig)


__all__ = ["CONF", "FINAL_SEEDS", "ON_SCHEDULED", "PLR", "REFERENCES", "SCREEN", "SEEDS", "SHAPING", "STAGES",
           "STEPS", "STORE", "TUNE_STEPS", "TUNE_TRIALS", "best_tuned", "best_variant", "discarded", "finished",
           "overrides", "pending_tuning", "reference_scores", "stage_trials", "stale_trials", "status",
           "status_markdown", "status_plot", "tune_next", "tuning_history", "tuning_space", "tuning_table",
           "variant_trials"]
