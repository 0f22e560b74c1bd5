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
    assert [(t["variant"], t["seed"]) for t in trials[:4]] == [(v, 0) for v in SCREEN]
    assert len(trials) == 12 and len({trial_id(t) for t in trials}) == 12
    assert all(t["eval_split"] == "validation" and t["env_id"] == snake_gym.FAMILY_ID and t["steps"] == 1_000_000
               for t in trials)
    stacked = next(t for t in trials if t["variant"] == "ppo_stack4")
    assert stacked["hp"]["frame_stack"] == 4 and stacked["algo"] == "ppo"
    assert next(t for t in trials if t["variant"] == "ppo_lstm")["hp"]["policy"] == "MlpLstmPolicy"
    with pytest.raises(ValueError, match="needs the screen's validation figures"):
        stage_trials("curriculum", TrialStore("/nonexistent"))
    with pytest.raises(ValueError, match="stage must be"):
        stage_trials("tune")


def fake_store(tmp_path, successes: dict) -> TrialStore:
    """A store whose screen trials finished with these validation successes ``{variant: [per seed]}``."""
    store = TrialStore(tmp_path)
    for config in stage_trials("screen"):
        values = successes.get(config["variant"])
        if values is None or config["seed"] >= len(values):
            continue
        v = values[config["seed"]]
        validation = {"success": v, "mean_return": 10 * v, "validation poles": {"success": v},
                      "validation pipes": {"success": v}}
        store.save(trial_id(config), config, "done", 1, [], {
            "host": "h", "wall_s": 60.0, "code": "c", "records": [], "validation": validation,
            "training": {"steps": config["steps"]}})
    return store


def test_the_best_variant_needs_every_seed_and_the_curriculum_follows_the_best_on_policy_one(tmp_path):
    store = fake_store(tmp_path, {"ppo": [0.5, 0.6, 0.7], "ppo_lstm": [0.8, 0.8], "tqc": [0.9, 0.9, 0.9]})
    assert best_variant(store) == "tqc"  # ppo_lstm lacks a seed
    assert best_variant(store, on_policy=True) == "ppo"
    curriculum = stage_trials("curriculum", store)
    assert {t["variant"] for t in curriculum} == {"ppo_plr"} and curriculum[0]["hp"]["callback"] == PLR["callback"]
    state = status(store)
    assert state["trials_done"] == 8 and state["compute_s"] == 480.0
    left = [(x["variant"], x["seed"]) for x in state["left"] if "variant" in x]
    assert ("ppo_lstm", 2) in left and ("ppo_stack4", 0) in left and ("ppo_plr", 0) in left
    assert len(left) == 4 + 3  # the screen's four, the curriculum's three
    assert "| tqc | 0, 1, 2 | 0.90 (0.90, 0.90)" in status_markdown(state)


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
