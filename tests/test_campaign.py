"""Issue 38's campaign: its stages' trials (seed by seed, validated on the validation split only), the rule that
picks the screen's best, its status, and a training trial validated end to end through the sweep."""

import json

import pytest

import snake_gym
from snake_gym.evaluation import EVALUATION_SEED_START, VALIDATION_SEED_START
from snake_gym.sweep import run_sweep, training_trials
from snake_gym.sweep.campaign import PLR, SCREEN, best_variant, stage_trials, status, status_markdown
from snake_gym.sweep.store import TrialStore
from snake_gym.sweep.trials import trial_id


def test_the_screen_runs_every_variant_seed_by_seed_on_the_validation_split():
    trials = stage_trials("screen")
    assert [(t["variant"], t["seed"]) for t in trials[:len(SCREEN)]] == [(v, 0) for v in SCREEN]
    assert len(trials) == 3 * len(SCREEN) and len({trial_id(t) for t in trials}) == 3 * len(SCREEN)
    assert all(t["eval_split"] == "validation" and t["env_id"] == snake_gym.FAMILY_ID and t["steps"] == 1_000_000
               for t in trials)
    stacked = next(t for t in trials if t["variant"] == "ppo_stack4")
    assert stacked["hp"]["frame_stack"] == 4 and stacked["algo"] == "ppo"
    assert next(t for t in trials if t["variant"] == "ppo_lstm")["hp"]["policy"] == "MlpLstmPolicy"
    on_law = next(t for t in trials if t["variant"] == "ppo_lstm_sched")["hp"]
    assert on_law["policy"] == "MlpLstmPolicy" and on_law["env_wrapper"] == [
        {"snake_gym.wrappers.ResidualAction": {"baseline": "scheduled rho", "scale": 0.5}}]
    with pytest.raises(ValueError, match="needs the screen's validation figures"):
        stage_trials("curriculum", TrialStore("/nonexistent"))
    with pytest.raises(ValueError, match="stage must be"):
        stage_trials("anneal")


def fake_store(tmp_path, successes: dict) -> TrialStore:
    """A store whose screen trials finished with these validation successes ``{variant: [per seed]}``."""
    store = TrialStore(tmp_path)
    for config in stage_trials("screen"):
        values = successes.get(config["variant"])
        if values is None or config["seed"] >= len(values):
            continue
        v = values[config["seed"]]
        finish(store, config, v, 10 * v, wall_s=60.0)
    return store


def finish(store: TrialStore, config: dict, success: float, mean_return: float, wall_s: float) -> None:
    """Store ``config`` as a finished trial of these validation figures (the same on poles and pipes)."""
    validation = {"success": success, "mean_return": mean_return, "validation poles": {"success": success},
                  "validation pipes": {"success": success}}
    store.save(trial_id(config), config, "done", 1, [], {
        "host": "h", "wall_s": wall_s, "code": "c", "records": [], "validation": validation,
        "training": {"steps": config["steps"]}})


def test_the_best_variant_waits_for_every_seed_of_every_variant_and_the_curriculum_follows_the_best_on_policy_one(
        tmp_path):
    partial = {"ppo": [0.5, 0.6, 0.7], "ppo_lstm": [0.8, 0.8], "tqc": [0.9, 0.9, 0.9]}
    store = fake_store(tmp_path / "partial", partial)
    # ppo_lstm lacks a seed and ppo_stack4 has none: no choice on part of the evidence
    assert best_variant(store) is None and best_variant(store, on_policy=True) is None
    with pytest.raises(ValueError, match="screen"):
        stage_trials("curriculum", store)
    state = status(store)
    assert state["trials_done"] == 8 and state["compute_s"] == 480.0
    left = [(x["variant"], x["seed"]) for x in state["left"] if "variant" in x]
    assert ("ppo_lstm", 2) in left and ("ppo_stack4", 0) in left
    assert len(left) == 7  # the screen's seven; the curriculum's wait for them
    assert "| tqc | 0, 1, 2 | 0.90 (0.90, 0.90)" in status_markdown(state)
    # seeds of one variant on different residual bases (a law shipped anew between them) are flagged
    for tid, entry in store.entries().items():
        if entry["config"]["variant"] == "ppo":
            entry["training"]["residual"] = {"baseline": {"rho_a": 0.05 * (1 + entry["config"]["seed"])}}
            store.save(tid, entry["config"], "done", 1, [], {k: entry[k] for k in (
                "host", "wall_s", "code", "records", "validation", "training")})
    assert "| ppo (its seeds trained on 3 different residual bases) |" in status_markdown(status(store))
    assert "| tqc | 0, 1, 2 |" in status_markdown(status(store))
    # a trial cut short shows how far its newest whole checkpoint got, and its time counts in the compute
    lstm2 = next(t for t in stage_trials("screen") if t["variant"] == "ppo_lstm" and t["seed"] == 2)
    checkpoints = store.workdir(trial_id(lstm2)) / "run" / "checkpoints"
    checkpoints.mkdir(parents=True)
    for steps, wall in ((300_000, 1500.0), (400_000, 2000.0)):
        (checkpoints / f"rl_model_run_{steps}_steps.json").write_text(json.dumps({"wall_s": wall}))
    (checkpoints / "rl_model_300000_steps.zip").write_text("x")  # 400k's .zip not written yet: 300k is the newest
    state = status(store)
    assert state["compute_s"] == 480.0 + 1500.0
    assert "ppo_lstm seed 2 (under way: 0.30M steps, 25 min)" in status_markdown(state)
    # a trial under way that no stage lists now still counts, and is named
    stray = store.workdir("ppo_stray") / "run" / "checkpoints"
    stray.mkdir(parents=True)
    (stray / "rl_model_run_100000_steps.json").write_text(json.dumps({"wall_s": 600.0}))
    (stray / "rl_model_100000_steps.zip").write_text("x")
    assert status(store)["compute_s"] == 480.0 + 1500.0 + 600.0
    assert "Also under way (no stage asks for it now): ppo_stray (under way: 0.10M steps, 10 min)" in \
        status_markdown(status(store))
    import shutil

    shutil.rmtree(store.workdir("ppo_stray"))
    bar = {"scores": {"scheduled rho": {"success": 0.94, "mean_return": 345.3, "validation poles": {"success": 0.93},
                                        "validation pipes": {"success": 0.97}}}, "episodes": 30, "machine": "m"}
    text = status_markdown(state, bar)
    assert "| reference: scheduled rho | - | 0.94 (0.93, 0.97) | 345.3 |" in text and "30 validation episodes" in text
    full = fake_store(tmp_path / "full", {**partial, "ppo_lstm": [0.8] * 3, "ppo_stack4": [0.4] * 3,
                                          "ppo_lstm_sched": [0.3] * 3})
    assert best_variant(full) == "tqc" and best_variant(full, on_policy=True) == "ppo_lstm"
    curriculum = stage_trials("curriculum", full)
    assert {t["variant"] for t in curriculum} == {"ppo_lstm_plr"} and curriculum[0]["hp"]["callback"] == PLR["callback"]
    assert len([x for x in status(full)["left"] if x.get("variant") == "ppo_lstm_plr"]) == 3
    assert best_variant(full, curriculum=True) is None  # the curriculum not begun could score 1 everywhere
    finish(full, curriculum[0], 0.95, 9.5, wall_s=60.0)  # begun: it waits for its other seeds
    assert best_variant(full, curriculum=True) is None
    for trial in curriculum[1:]:
        finish(full, trial, 0.5, 5.0, wall_s=60.0)
    assert best_variant(full, curriculum=True) == "tqc"  # 0.9 against the curriculum's 0.65


def test_the_best_variant_is_chosen_early_only_when_the_seeds_left_cannot_change_it(tmp_path):
    screen = {"ppo": [0.5, 0.6, 0.7], "ppo_stack4": [0.4] * 3, "ppo_lstm": [0.9] * 3, "ppo_lstm_sched": [0.3] * 3}
    # TQC at 0.0 on its first seed: at most (0 + 1 + 1) / 3 = 0.67 whatever its other two score, below 0.9
    settled = fake_store(tmp_path / "settled", {**screen, "tqc": [0.0]})
    assert best_variant(settled) == "ppo_lstm" and best_variant(settled, curriculum=True) is None  # PLR to come
    with pytest.raises(ValueError, match="the tune stage needs"):
        stage_trials("tune", settled)
    # at 0.7 it could still reach (0.7 + 2) / 3 = 0.9: a tie of the bounds waits for its seeds
    assert best_variant(fake_store(tmp_path / "tie", {**screen, "tqc": [0.7]})) is None
    # a tie of the bounds waits, however the floats round: (34 + 88 + 74) / 270 against (16 + 90 + 90) / 270
    tied = fake_store(tmp_path / "ulp", {**screen, "ppo_lstm": [34 / 90, 88 / 90, 74 / 90], "tqc": [16 / 90]})
    assert best_variant(tied) is None
    # a variant not begun could score 1 everywhere: it holds the choice back
    assert best_variant(fake_store(tmp_path / "unbegun", {k: v for k, v in screen.items() if k != "ppo"}
                                   | {"tqc": [0.0]})) is None
    # the best one itself need not be complete when its lowest mean is above every other's highest
    early = fake_store(tmp_path / "early", {**screen, "ppo_lstm": [1.0, 1.0], "tqc": [0.0, 0.0]})
    assert best_variant(early) == "ppo_lstm"  # at least 2/3, against 0.6, 0.4 and TQC's at most 1/3
    assert best_variant(fake_store(tmp_path / "close", {**screen, "ppo_lstm": [1.0, 1.0], "tqc": [0.0]})) is None
    # the curriculum's variant, once begun, is held to the same bounds
    (plr0,) = [t for t in stage_trials("curriculum", settled) if t["seed"] == 0]
    finish(settled, plr0, 0.8, 8.0, wall_s=60.0)  # could still reach (0.8 + 2) / 3 = 0.93
    assert best_variant(settled) == "ppo_lstm" and best_variant(settled, curriculum=True) is None
    with pytest.raises(ValueError, match="the tune stage needs"):
        stage_trials("tune", settled)
    lower = fake_store(tmp_path / "lower", {**screen, "tqc": [0.0]})
    finish(lower, plr0, 0.6, 6.0, wall_s=60.0)  # at most 0.87
    assert best_variant(lower, curriculum=True) == "ppo_lstm"
    (tune,) = stage_trials("tune", lower)
    assert tune["variant"] == "ppo_lstm_tune"
    # the seeds that could not change the choice are still the screen's to run
    left = [(x.get("variant"), x.get("seed")) for x in status(lower)["left"]]
    assert ("tqc", 1) in left and ("tqc", 2) in left and ("ppo_lstm_plr", 1) in left
    # what was tried and discarded, each against the variant tuned
    gone = {d["variant"]: d for d in status(lower)["discarded"]}
    assert set(gone) == {"ppo", "ppo_stack4", "tqc", "ppo_lstm_sched", "ppo_lstm_plr"}
    assert gone["tqc"]["seeds"] == [0] and gone["tqc"]["mean_success"] == 0.0 and gone["tqc"]["lost_to"] == "ppo_lstm"
    assert gone["ppo_lstm_plr"]["stage"] == "curriculum" and gone["ppo"]["mean_success"] == pytest.approx(0.6)
    assert "Tried and discarded" in status_markdown(status(lower)) and status(settled)["discarded"] == []


def test_a_training_trial_validated_reads_only_validation_seeds_and_keeps_its_figures(tmp_path):
    (trial,) = training_trials(["ppo"], [snake_gym.FAMILY_ID], [0], 64, {"n_steps": [32], "batch_size": [32],
                                                                        "n_epochs": [1], "n_envs": [1]},
                               eval_episodes=1, eval_freq=10**6, eval_split="validation")
    result = run_sweep([trial], tmp_path, backend="serial", progress=False, log=lambda _: None)
    entry = result["entries"][trial_id(trial)]
    assert entry["status"] == "done", entry["errors"]
    assert set(entry["record_tasks"]) == {"validation poles", "validation pipes"}
    assert all(VALIDATION_SEED_START <= r["seed"] < EVALUATION_SEED_START for r in entry["records"])
    v = entry["validation"]
    assert v["validation poles"]["episodes"] == v["validation pipes"]["episodes"] == 1
    assert 0.0 <= v["success"] <= 1.0
    stored = json.loads(TrialStore(tmp_path).path(trial_id(trial)).read_text())
    assert stored["validation"] == v
    assert "validation episodes (seeds 50000-50000" in (tmp_path / "summary.md").read_text()


def test_a_curriculum_trial_keeps_the_kinds_it_played_over_its_training_in_the_store(tmp_path):
    (trial,) = training_trials(["ppo"], [snake_gym.FAMILY_ID], [0], 128, {
        "n_steps": [32], "batch_size": [32], "n_epochs": [1], "n_envs": [2],
        "callback": [[{"snake_gym.curriculum.LevelReplayCallback": {"buffer_size": 4, "save_every_rollouts": 1}}]]},
        eval_episodes=1, eval_freq=10**6, eval_split="validation")
    result = run_sweep([trial], tmp_path, backend="serial", progress=False, log=lambda _: None)
    entry = result["entries"][trial_id(trial)]
    assert entry["status"] == "done", entry["errors"]
    kept = json.loads((tmp_path / entry["model"] / "curriculum.json").read_text())
    assert kept["history"][-1]["timesteps"] == 128 and kept["sampler"]["drawn"] >= 2  # a level drawn per world
    assert len(kept["history"]) == 128 // (32 * 2)  # one line a rollout (save_every_rollouts 1)


def fake_tuning(store: TrialStore, n: int) -> list[dict]:
    """Run ``n`` tuning trials on paper: each asked for as the campaign asks, its validation success a known
    function of its settings (the larger the entropy bonus, the better)."""
    from snake_gym.sweep.campaign import tune_next

    asked = []
    for _ in range(n):
        config = tune_next(store)
        asked.append(config)
        v = min(1.0, config["tune_params"].get("ent_coef", 0.0) * 30)
        finish(store, config, v, v, wall_s=10.0)
    return asked


def test_the_tuning_asks_within_its_space_resumes_with_the_store_and_the_final_runs_take_the_best(tmp_path):
    from snake_gym.sweep.campaign import (FINAL_SEEDS, TUNE_STEPS, TUNE_TRIALS, best_tuned, tune_next,
                                          tuning_space)

    full = {v: [0.5, 0.5, 0.5] for v in SCREEN}
    full["ppo_lstm"] = [0.7, 0.7, 0.7]

    def screened(where):  # the screen and the curriculum done, the curriculum below
        store = fake_store(where, full)
        for trial in stage_trials("curriculum", store):
            finish(store, trial, 0.3, 3.0, wall_s=60.0)
        return store

    store = screened(tmp_path / "a")
    with pytest.raises(ValueError, match="final stage needs"):
        stage_trials("final", store)
    first = tune_next(store)
    assert first["variant"] == "ppo_lstm_tune" and first["steps"] == TUNE_STEPS and first["seed"] == 0
    space = tuning_space("ppo_lstm")
    for key, (_, lo, hi) in space.items():
        assert lo <= first["tune_params"][key] <= hi
    assert first["hp"]["ent_coef"] == first["tune_params"]["ent_coef"]
    assert first["hp"]["policy_kwargs"]["log_std_init"] == first["tune_params"]["policy_kwargs.log_std_init"]
    assert first["hp"]["policy_kwargs"]["lstm_hidden_size"] == 64  # the rest of the entry's policy_kwargs kept
    assert first["hp"]["env_kwargs"]["hold_peak_cost_weight"] == first["tune_params"][
        "env_kwargs.hold_peak_cost_weight"]
    assert "ent_coef" not in tuning_space("tqc")
    asked = fake_tuning(store, TUNE_TRIALS)
    assert tune_next(store) is None and stage_trials("tune", store) == []
    # the same finished trials ask for the same next one: a second store replaying the first's 5
    other = screened(tmp_path / "b")
    replay = fake_tuning(other, 5)
    assert [c["tune_params"] for c in replay] == [c["tune_params"] for c in asked[:5]]
    variant, params = best_tuned(store)
    best = max(asked, key=lambda c: c["tune_params"]["ent_coef"])
    assert variant == "ppo_lstm" and params == best["tune_params"]
    final = stage_trials("final", store)
    assert [t["seed"] for t in final] == list(FINAL_SEEDS) and {t["variant"] for t in final} == {"ppo_lstm_final"}
    assert all(t["hp"]["ent_coef"] == params["ent_coef"] and t["steps"] == 1_000_000 for t in final)
    shaping = {"snake_gym.sb3.VecPotentialShaping": {"weight": params["shaping_weight"], "gamma": params["gamma"]}}
    assert final[0]["hp"]["vec_env_wrapper"] == [shaping] and "shaping_weight" not in final[0]["hp"]
    from snake_gym.sweep.campaign import overrides

    assert "vec_env_wrapper" not in overrides({"shaping_weight": 0.0, "gamma": 0.998})
    assert status(store)["best_tuned"] == ("ppo_lstm", params)
    # the tuning's table: every trial (in the order they finished: here all in the same second), its
    # settings and figures, the best in bold
    table = [t["params"] for t in status(store)["tuning"]]
    assert sorted(map(sorted, map(dict.items, table))) == sorted(sorted(c["tune_params"].items()) for c in asked)
    text = status_markdown(status(store))
    assert f"The tuning of ppo_lstm ({TUNE_TRIALS} of {TUNE_TRIALS} trials" in text
    assert f"| **{table.index(best['tune_params'])}** | {best['tune_params']['ent_coef']:.4g} |" in text
    assert text.count("| **") == 1 and len(status(other)["tuning"]) == 5
    assert "| **" not in status_markdown(status(other))  # 5 of 16: no best yet
    # a screen variant not run yet opens the choice again: the tuning's trials are still shown, by variant
    import shutil

    reopened = tmp_path / "reopened"
    shutil.copytree(tmp_path / "b", reopened)
    store_r = TrialStore(reopened)
    for extra in [t for t in stage_trials("screen") if t["variant"] == "ppo_lstm_sched"]:  # not run at all
        store_r.path(trial_id(extra)).unlink()
    assert best_variant(store_r, curriculum=True) is None and len(status(store_r)["tuning"]) == 5
    assert "The tuning of ppo_lstm (5 of" in status_markdown(status(store_r))
    bar = {"scores": {"scheduled rho": {"success": 0.94, "mean_return": 345.3, "validation poles": {"success": 0.93},
                                        "validation pipes": {"success": 0.97}}}, "episodes": 30, "machine": "m"}
    from snake_gym.sweep.campaign import status_plot

    status_plot(status(store_r), bar, tmp_path / "campaign.png")
    assert (tmp_path / "campaign.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_command_line_runs_only_the_seeds_asked_for_and_refuses_seeds_the_stage_has_not(tmp_path, capsys):
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location("campaign_script",
                                                  Path(__file__).resolve().parents[1] / "scripts" / "campaign.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    store = fake_store(tmp_path / "store", {"ppo": [0.5, 0.6]})  # seeds 0 and 1 done, seed 2 not
    where = ["--store", str(tmp_path / "store"), "--docs", str(tmp_path / "docs")]
    assert script.main(["run", "--stage", "screen", "--variant", "ppo", "--seeds", "0", "1", *where]) == 0
    assert "every trial is finished" in capsys.readouterr().out  # seed 2 left alone: nothing trained
    assert (tmp_path / "docs" / "campaign.md").is_file() and len(store.entries()) == 2
    assert "(campaign.png)" in (tmp_path / "docs" / "campaign.md").read_text()
    assert (tmp_path / "docs" / "campaign.png").is_file()
    with pytest.raises(SystemExit):
        script.main(["run", "--stage", "screen", "--seeds", "7", *where])
    assert "has no trial of seed 7" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        script.main(["run", "--stage", "tune", "--seeds", "0", *where])
    assert "asked for one at a time" in capsys.readouterr().err


def test_a_claim_is_held_while_its_process_lives_and_kept_on_record_after(tmp_path):
    import subprocess
    import sys

    from snake_gym.sweep.store import TrialHeld

    store = TrialStore(tmp_path / "store")
    config = {"variant": "ppo", "seed": 1}
    assert not store.held("t1") and store.claims() == {}
    with store.claim("t1", config) as folder:
        assert folder == store.workdir("t1") and store.held("t1")
        with pytest.raises(TrialHeld, match="t1"):  # a second claim, even of this process, is refused
            with store.claim("t1", config):
                pass
        assert list(store.claims()) == ["t1"] and store.claims()["t1"]["config"] == config
    assert not store.held("t1") and store.claims()["t1"]["config"] == config  # let go, kept on record
    # another process's claim holds until that process is gone (killed: the system lets the lock go)
    holder = subprocess.Popen([sys.executable, "-c", (
        "import sys, time; from snake_gym.sweep.store import TrialStore\n"
        f"with TrialStore({str(store.out)!r}).claim('t2', {{'seed': 2}}):\n"
        "    print('held', flush=True); time.sleep(60)")], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        assert store.held("t2")
        with pytest.raises(TrialHeld):
            with store.claim("t2", {"seed": 2}):
                pass
    finally:
        holder.kill()
        holder.wait()
    assert not store.held("t2") and list(store.claims()) == ["t1", "t2"]
    with store.claim("t2", {"seed": 2}):  # free again: this process may take it
        assert store.held("t2")
    store.discard_partial("t2")
    assert not store.held("t2") and list(store.claims()) == ["t1"]
    # what is not a whole claim of its folder's trial is left out
    for name, text in (("t3", "{not json"), ("t4", "[1, 2]"), ("t5", json.dumps({"id": "t1", "claimed": "x",
                       "config": {}})), ("t6", json.dumps({"id": "t6", "claimed": 7, "config": {}}))):
        store.workdir(name).mkdir(parents=True)
        (store.workdir(name) / "claim.json").write_text(text)
    assert list(store.claims()) == ["t1"] and store.claims()["t1"]["config"] == config


def test_two_tuning_processes_ask_for_different_trials_and_a_claim_cut_short_is_asked_for_again(tmp_path, capsys):
    from snake_gym.sweep.campaign import TUNE_STARTUP, TUNE_TRIALS, pending_tuning, tune_next

    full = {v: [0.5, 0.5, 0.5] for v in SCREEN}
    full["ppo_lstm"] = [0.7, 0.7, 0.7]

    def screened(where):
        store = fake_store(where, full)
        for trial in stage_trials("curriculum", store):
            finish(store, trial, 0.3, 3.0, wall_s=60.0)
        return store

    sequential = fake_tuning(screened(tmp_path / "seq"), 3)
    store = screened(tmp_path / "two")
    a = tune_next(store)
    assert a["tune_params"] == sequential[0]["tune_params"]  # nothing under way: the sequential study's trial
    with store.claim(trial_id(a), a):
        b = tune_next(store)  # a is under way in a live process: another trial, not a again
        assert trial_id(b) != trial_id(a) and [p["id"] for p in pending_tuning(store)] == [trial_id(a)]
        # in TPE's random start, the one asked beside a is the one the sequential study asks after a
        assert b["tune_params"] == sequential[1]["tune_params"]
        state = status(store)
        assert [x["id"] for x in state["left"] if x.get("stage") == "tune" and "variant" in x] == [trial_id(a)]
        assert f"{TUNE_TRIALS - 1} more of {TUNE_TRIALS} tuning trials" in status_markdown(state)
    # a's process gone, a not done: a is the next trial (it goes on from its checkpoint), before any new one
    assert tune_next(store) == a and stage_trials("tune", store) == [a]
    assert "more of" in status_markdown(status(store))
    finish(store, a, 0.5, 5.0, wall_s=10.0)
    assert pending_tuning(store) == [] and trial_id(tune_next(store)) == trial_id(b)
    # a claim of another variant's tuning, or of a configuration that is not its id's, is not pending
    other = {**b, "variant": "ppo_tune"}
    with store.claim(trial_id(other), other):
        pass
    with store.claim("ppo_lstm_PoleFamily_seed0_00000000", b):
        pass
    assert pending_tuning(store) == [] and "more of" in status_markdown(status(store))
    # past the random start: a trial under way is a running trial of the study, and the next is another
    fake_tuning(store, TUNE_STARTUP + 1)
    c = tune_next(store)
    with store.claim(trial_id(c), c):
        d = tune_next(store)
        assert trial_id(d) != trial_id(c)
        with store.claim(trial_id(d), d):
            assert trial_id(tune_next(store)) not in (trial_id(c), trial_id(d))
    # the budget counts the trials under way: none is asked for beyond it
    n_done = 1 + TUNE_STARTUP + 1
    last = fake_tuning(store, TUNE_TRIALS - n_done - 1)
    assert len(last) == TUNE_TRIALS - n_done - 1
    e = tune_next(store)
    with store.claim(trial_id(e), e):
        assert tune_next(store) is None and stage_trials("tune", store) == []
        assert "more of" not in status_markdown(status(store))
        script = _script()
        where = ["--store", str(store.out), "--docs", str(store.out / "docs")]
        assert script.main(["run", "--stage", "tune", *where]) == 0  # the last one is another process's
    assert "the 1 trial(s) left are under way in other processes" in capsys.readouterr().out
    assert tune_next(store) == e


def _script():
    """scripts/campaign.py as a module."""
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location("campaign_script",
                                                  Path(__file__).resolve().parents[1] / "scripts" / "campaign.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    return script


def test_the_command_line_takes_only_trials_no_other_process_holds(tmp_path, capsys):
    script = _script()
    store = fake_store(tmp_path / "store", {"ppo": [0.5, 0.6]})  # seed 2 left
    seed2 = next(t for t in stage_trials("screen") if t["variant"] == "ppo" and t["seed"] == 2)
    where = ["--store", str(tmp_path / "store"), "--docs", str(tmp_path / "docs")]
    with store.claim(trial_id(seed2), seed2):  # under way in another process: this one trains nothing
        assert script.main(["run", "--stage", "screen", "--variant", "ppo", *where]) == 0
    assert "the 1 trial(s) left are under way in other processes" in capsys.readouterr().out
    assert len(store.entries()) == 2
