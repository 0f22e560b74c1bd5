"""The scheduled rho (baselines.scheduled) and its CMA-ES fit (baselines.schedule_fit)."""

import json
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from baselines import FixedOffsets, family_fixed_offsets
from baselines.schedule_fit import (
    FIT_SEED_START,
    FIT_SEED_STRIDE,
    FitConfig,
    family_start,
    final_law,
    fit_seeds,
    run_fit,
    score,
)
from baselines.scheduled import FEATURES, N_PARAMETERS, ScheduledRho, features
from snake_gym.envs.outputs import OBSERVATION_ELEMENTS, WALL_INDEX
from snake_gym.evaluation import VALIDATION_SEED_START

ROOT = Path(__file__).resolve().parents[1]
N_OBS = len(OBSERVATION_ELEMENTS)


def observation(A=1.1, nu=0.28, phi_dot=0.9, A_dot=0.0, wall=0.0):
    obs = np.zeros(N_OBS)
    obs[2], obs[3], obs[4], obs[5], obs[WALL_INDEX] = A, nu, phi_dot, A_dot, wall
    return obs


# ------------------------------------------------------------------------------------------------- the law
def test_the_features_are_the_documented_centres_and_scales():
    f = features(observation(A=1.35, nu=0.36, phi_dot=1.0, A_dot=0.03))
    assert f == pytest.approx([1, 0, 1.0, 1.0, np.tanh(1.0), np.tanh(1.0)])
    inside = features(observation(A=0.85, nu=0.2, phi_dot=-1.0, A_dot=-0.03, wall=1.0))
    # inside a pipe it rolls the other way: -1 rad/s there reads as 1 rad/s the way it climbs
    assert inside == pytest.approx([1, 1, -1.0, -1.0, -np.tanh(1.0), np.tanh(1.0)])
    assert features(np.stack([observation(), observation(wall=1.0)])).shape == (2, len(FEATURES))
    with pytest.raises(ValueError, match="observation must be"):
        features(np.zeros(N_OBS - 1))  # the 17 elements before the wall element: no wall to read


def test_a_constant_law_is_the_fixed_rho_it_was_made_from():
    best = family_fixed_offsets()
    law = ScheduledRho.constant(best.rho_a, best.rho_phi, phase_reference=best.env_kwargs["phase_reference"])
    assert law.env_kwargs == best.env_kwargs
    for obs in (observation(), observation(A=0.9, A_dot=0.05, wall=1.0, phi_dot=-0.5)):
        assert law.action(obs) == pytest.approx(best.action, abs=1e-7)
        assert law.offsets(obs) == pytest.approx([best.rho_a, best.rho_phi])
    batch = np.stack([observation()] * 3)
    action, state = law.predict(batch, state="kept")
    assert action.shape == (3, 2) and action.dtype == np.float32 and state == "kept"
    with pytest.raises(ValueError, match="strictly within"):
        ScheduledRho.constant(0.3, 0.05)  # at the bound: tanh never reaches it


def test_the_law_moves_its_offsets_with_what_it_reads_and_stays_within_the_bounds():
    theta = np.zeros((2, len(FEATURES)))
    theta[0, 1] = 1.0  # rho_A up inside a pipe
    theta[1, 4] = -2.0  # rho_phi down while the wrap loosens... up while it tightens the other way
    law = ScheduledRho(theta)
    pole, pipe = law.offsets(observation()), law.offsets(observation(wall=1.0, phi_dot=-0.9))
    assert pole[0] == 0 and pipe[0] == pytest.approx(0.3 * np.tanh(1.0))
    assert law.offsets(observation(A_dot=0.03))[1] == pytest.approx(-0.4 * np.tanh(2 * np.tanh(1.0)))
    wild = ScheduledRho(np.full(N_PARAMETERS, 50.0))
    rng = np.random.default_rng(0)
    offsets = wild.offsets(rng.normal(0, 10, size=(100, N_OBS)))
    assert np.all(np.abs(offsets) <= wild.max_offsets)
    with pytest.raises(ValueError, match="12 finite numbers"):
        ScheduledRho(np.zeros(11))
    with pytest.raises(ValueError, match="12 finite numbers"):
        ScheduledRho([np.nan] * 12)


def test_the_law_round_trips_through_its_record_and_pickles():
    law = ScheduledRho(np.arange(N_PARAMETERS) / 10, phase_reference="estimate", max_rho_a=0.2)
    again = ScheduledRho.from_record(json.loads(json.dumps(law.record())))
    assert np.array_equal(again.theta, law.theta) and again.env_kwargs == law.env_kwargs
    assert np.array_equal(pickle.loads(pickle.dumps(law)).theta, law.theta)
    broken = law.record()
    del broken["theta"]["rho_A"]["1"]
    with pytest.raises(ValueError, match="needs the offsets"):
        ScheduledRho.from_record(broken)


def test_the_law_runs_an_episode_as_any_policy_does():
    from snake_gym.evaluation import evaluate

    best = family_fixed_offsets()
    law = ScheduledRho.constant(best.rho_a, best.rho_phi, phase_reference=best.env_kwargs["phase_reference"])
    as_law, as_fixed = evaluate({"law": law, "fixed": best}, ["SnakeGym/PoleClimb-v2"], [FIT_SEED_START])
    assert isinstance(best, FixedOffsets)
    # the same actions to float32, so the same episode
    assert as_law.record.episode_return == as_fixed.record.episode_return
    assert as_law.record.success == as_fixed.record.success


# ---------------------------------------------------------------------------------------------- the fit
def test_fit_seeds_are_blocks_of_their_own_below_the_validation_seeds():
    assert fit_seeds(0, 0, 3) == [20000, 20001, 20002] and fit_seeds(1, 2, 3) == [25006, 25007, 25008]
    seen = [s for k in range(5) for g in range(20) for s in fit_seeds(k, g, 12)]
    assert len(set(seen)) == len(seen) and max(seen) < VALIDATION_SEED_START and min(seen) >= 19000 + 1000
    with pytest.raises(ValueError, match="overrun"):
        fit_seeds(0, FIT_SEED_STRIDE // 10, 10)
    with pytest.raises(ValueError, match="validation seeds"):
        fit_seeds((VALIDATION_SEED_START - FIT_SEED_START) // FIT_SEED_STRIDE, 0, 1)
    with pytest.raises(ValueError, match="need fit"):
        fit_seeds(-1, 0, 1)


def test_one_more_success_beats_any_return():
    assert score([1, 0, 0, 0], [-1e9] * 4) > score([0, 0, 0, 0], [1e9] * 4)
    assert score([1, 0], [100, 100]) > score([1, 0], [50, 50]) > score([1, 0], [-50, -50])
    assert score([1, 0], [0, 0]) == 0.5 and score([1, 0], [1e9, 1e9]) == pytest.approx(0.5 + 0.45 / 2)
    with pytest.raises(ValueError, match="as many"):
        score([1], [1, 2])


def test_the_config_checks_its_budget_and_states_it():
    config = FitConfig(fit=0, generations=20, draws=12, population=11)
    assert config.episodes == 2640
    with pytest.raises(ValueError, match="population >= 2"):
        FitConfig(fit=0, generations=2, draws=1, population=1)
    with pytest.raises(ValueError, match="overrun"):
        FitConfig(fit=0, generations=600, draws=10, population=4)
    with pytest.raises(ValueError, match="start must be"):
        FitConfig(fit=0, generations=2, draws=1, population=2, start=(0.0,))


def test_the_fit_starts_from_the_best_single_fixed_rho():
    best = family_fixed_offsets()
    start = ScheduledRho(family_start(best.env_kwargs["phase_reference"]),
                         phase_reference=best.env_kwargs["phase_reference"])
    assert start.offsets(observation()) == pytest.approx([best.rho_a, best.rho_phi])
    other = "estimate" if best.env_kwargs["phase_reference"] == "command" else "command"
    assert np.count_nonzero(family_start(other)) == 2  # a constant law of the other reference


TARGET = np.linspace(-0.5, 0.5, N_PARAMETERS)


def made_up(laws, seeds, workers):
    """Episodes made up from the law's distance to TARGET (no physics): each seed succeeds with a probability
    that grows as the law nears it, the same seed drawing the same uniform number for every law."""
    out = {}
    for name, law in laws.items():
        p = float(np.exp(-np.sum((law.theta.ravel() - TARGET) ** 2)))
        out[name] = ([((s * 7919) % 1000) / 1000 < p for s in seeds], [100 * p] * len(seeds))
    return out


def test_the_fit_climbs_the_objective_and_records_every_generation(tmp_path):
    config = FitConfig(fit=2, generations=8, draws=10, population=8, start=tuple(np.zeros(N_PARAMETERS)))
    record = run_fit(config, tmp_path, evaluate_population=made_up, log=lambda line: None)
    assert record["done"] and len(record["generations"]) == 8
    assert record["budget"]["episodes"] == 8 * 8 * 10 and record["features"] == list(FEATURES)
    assert [g["seeds"] for g in record["generations"][:2]] == [[30000, 30009], [30010, 30019]]
    assert all(len(g["candidates"]) == 8 for g in record["generations"])
    distance = lambda theta: float(np.sum((np.asarray(theta) - TARGET) ** 2))  # noqa: E731
    assert distance(record["final"]["theta"]) < distance(np.zeros(N_PARAMETERS))
    assert json.loads((tmp_path / "fit-2" / "fit.json").read_text()) == record
    assert isinstance(final_law(record), ScheduledRho)


def test_an_interrupted_fit_resumes_from_its_record_to_the_same_last_bit(tmp_path):
    config = FitConfig(fit=1, generations=6, draws=8, population=6)
    whole = run_fit(config, tmp_path / "whole", evaluate_population=made_up, log=lambda line: None)
    calls = []

    def interrupted(laws, seeds, workers):
        calls.append(seeds[0])
        if len(calls) == 4:
            raise KeyboardInterrupt
        return made_up(laws, seeds, workers)

    with pytest.raises(KeyboardInterrupt):
        run_fit(config, tmp_path / "cut", evaluate_population=interrupted, log=lambda line: None)
    cut = json.loads((tmp_path / "cut" / "fit-1" / "fit.json").read_text())
    assert len(cut["generations"]) == 3 and not cut["done"]
    resumed = run_fit(config, tmp_path / "cut", evaluate_population=made_up, log=lambda line: None)
    assert resumed["generations"] == whole["generations"] and resumed["final"] == whole["final"]
    assert len(resumed["made_by"]) == 2
    before = (tmp_path / "cut" / "fit-1" / "fit.json").read_bytes()
    again = run_fit(config, tmp_path / "cut", evaluate_population=made_up, log=lambda line: None)
    assert again["done"] and (tmp_path / "cut" / "fit-1" / "fit.json").read_bytes() == before  # nothing written
    other = FitConfig(fit=1, generations=6, draws=8, population=7)
    with pytest.raises(ValueError, match="is a fit of"):
        run_fit(other, tmp_path / "cut", evaluate_population=made_up, log=lambda line: None)


def test_a_finished_fit_given_more_generations_goes_on_as_the_longer_fit(tmp_path):
    long = run_fit(FitConfig(fit=3, generations=5, draws=6, population=5), tmp_path / "long",
                   evaluate_population=made_up, log=lambda line: None)
    short = run_fit(FitConfig(fit=3, generations=2, draws=6, population=5), tmp_path / "short",
                    evaluate_population=made_up, log=lambda line: None)
    assert short["done"] and short["final"] != long["final"]
    extended = run_fit(FitConfig(fit=3, generations=5, draws=6, population=5), tmp_path / "short",
                       evaluate_population=made_up, log=lambda line: None)
    assert extended["generations"] == long["generations"] and extended["final"] == long["final"]
    assert extended["config"] == long["config"] and extended["budget"] == long["budget"] and extended["done"]
    with pytest.raises(ValueError, match="5 generations, more than the 4"):
        run_fit(FitConfig(fit=3, generations=4, draws=6, population=5), tmp_path / "short",
                evaluate_population=made_up, log=lambda line: None)


def test_the_command_line_fits_validates_ships_and_draws_the_law(tmp_path):
    """Two fits of two laws, one draw and one generation of the real family each (four episodes), the two laws
    on the validation split (four), the ship and the figure."""
    script = ROOT / "scripts" / "fit_schedule.py"

    def command(*args, timeout=600):
        return subprocess.run([sys.executable, str(script), *args], capture_output=True, text=True,
                              timeout=timeout, cwd=ROOT)

    run = command("fit", "--fits", "3", "4", "--generations", "1", "--draws", "1", "--population", "2", "--workers",
                  "1", "--out", str(tmp_path))
    assert run.returncode == 0, run.stderr[-3000:]
    assert "1 generations x 2 laws x 1 draws = 2 episodes" in run.stdout
    record = json.loads((tmp_path / "fit-3" / "fit.json").read_text())
    (generation,) = record["generations"]
    assert generation["seeds"] == [35000, 35000] and len(generation["candidates"]) == 2
    assert all(c["success_rate"] in (0.0, 1.0) for c in generation["candidates"])
    assert record["made_by"][0]["stack"]["packages"]["mujoco"]
    refused = command("ship", "--out", str(tmp_path), "--to", str(tmp_path / "law.json"))
    assert refused.returncode != 0 and "run `validate` first" in refused.stderr
    validated = command("validate", "--episodes", "1", "--workers", "1", "--out", str(tmp_path))
    assert validated.returncode == 0, validated.stderr[-3000:]
    validation = json.loads((tmp_path / "validation.json").read_text())
    assert [f["fit"] for f in validation["fits"]] == [3, 4]
    assert all(f["validation poles"]["episodes"] == f["validation pipes"]["episodes"] == 1 for f in validation["fits"])
    shipped = command("ship", "--out", str(tmp_path), "--to", str(tmp_path / "law.json"))
    assert shipped.returncode == 0, shipped.stderr[-3000:]
    law = json.loads((tmp_path / "law.json").read_text())
    best = max(validation["fits"], key=lambda f: (f["success"], f["mean_return"]))
    assert law["chosen_fit"] == best["fit"] and law["budget"]["episodes"] == 4
    assert np.array_equal(ScheduledRho.from_record(law).theta.ravel(), best["theta"])
    figure = command("figure", str(tmp_path / "fit-3" / "fit.json"), "--to", str(tmp_path / "law.png"), timeout=300)
    assert figure.returncode == 0, figure.stderr[-3000:]
    assert (tmp_path / "law.png").stat().st_size > 10_000
    drawn = command("figure", str(tmp_path / "law.json"), "--to", str(tmp_path / "shipped.png"), timeout=300)
    assert drawn.returncode == 0, drawn.stderr[-3000:]
    assert (tmp_path / "shipped.png").stat().st_size > 10_000


def test_the_ship_rule_reads_the_validation_figures_and_refuses_other_fits():
    from baselines.schedule_fit import chosen_fit, shipped_law

    scores = [{"success": 0.8, "mean_return": 10.0}, {"success": 0.9, "mean_return": 1.0},
              {"success": 0.9, "mean_return": 2.0}]
    assert chosen_fit(scores) == 2 and chosen_fit(scores[:2]) == 1
    with pytest.raises(ValueError, match="no validated fit"):
        chosen_fit([])
    record = {"config": {"fit": 0, "phase_reference": "command"}, "final": {"theta": [0.0] * N_PARAMETERS}}
    validation = {"fits": [{"fit": 0, "theta": [0.1] * N_PARAMETERS, "success": 1.0, "mean_return": 0.0}]}
    with pytest.raises(ValueError, match="other fits"):
        shipped_law([record], validation)


def test_no_shipped_law_says_how_to_make_one(monkeypatch, tmp_path):
    import baselines

    monkeypatch.setattr(baselines, "SCHEDULED_RHO", tmp_path / "scheduled_rho.json")
    with pytest.raises(FileNotFoundError, match="fit_schedule.py fit, then validate, then ship"):
        baselines.scheduled_rho()
    law = ScheduledRho(np.arange(N_PARAMETERS) / 100)
    (tmp_path / "scheduled_rho.json").write_text(json.dumps(law.record()))
    assert np.array_equal(baselines.scheduled_rho("SnakeGym/PoleClimb-v2").theta, law.theta)


def test_the_shipped_law_joins_the_main_job_the_headline_and_the_resolver_and_none_before(monkeypatch, tmp_path):
    import baselines
    from snake_gym.comparison.names import headline_policies, main_job_policies
    from snake_gym.comparison.paired import headline_pairs

    monkeypatch.setattr(baselines, "SCHEDULED_RHO", tmp_path / "scheduled_rho.json")
    assert "scheduled rho" not in main_job_policies(tmp_path / "no_models")
    with pytest.raises(ValueError, match="unknown baseline"):
        baselines.resolve_baseline("scheduled rho")
    law = ScheduledRho.constant(0.1, 0.05)
    (tmp_path / "scheduled_rho.json").write_text(json.dumps(law.record()))
    models = ROOT / "models"
    names = list(headline_policies(models))
    assert names[:2] == ["learned: ppo_lstm_final", "scheduled rho"] and "fixed rho (family)" in names
    assert "scheduled rho" in main_job_policies(models)
    resolved = baselines.resolve_baseline("scheduled rho", "SnakeGym/PipeClimb-v1")
    assert np.array_equal(resolved.theta, law.theta)
    assert ("scheduled rho", "fixed rho (family)") in headline_pairs()
    assert ("learned: ppo_lstm_final", "scheduled rho") in headline_pairs()


def test_a_residual_on_the_scheduled_rho_adds_to_the_law_s_action_for_the_observation_and_zero_is_the_law():
    import gymnasium as gym

    from snake_gym.evaluation import run_episode
    from snake_gym.wrappers import ResidualAction, residual_action

    law = ScheduledRho(np.linspace(-0.3, 0.4, N_PARAMETERS))  # its offsets change with the estimate

    class Zero:  # an agent that outputs zeros
        env_kwargs: dict = {}

        def predict(self, observation, state=None, episode_start=None, deterministic=False):
            return np.zeros(2, dtype=np.float32), state

    def make():
        return gym.make("SnakeGym/PoleClimb-v2", episode_duration=2.0, **law.env_kwargs)

    wrapped = ResidualAction(make(), baseline=law, scale=0.5)
    assert wrapped.base is None
    assert run_episode(wrapped, Zero(), 3) == run_episode(make(), law, 3)  # the law's episode, to the bit
    obs, _ = wrapped.reset(seed=4)
    agent = np.array([0.6, -1.0], dtype=np.float32)
    expected = residual_action(law.action(obs), agent, 0.5)
    assert np.array_equal(wrapped.action(agent), expected) and not np.array_equal(expected, law.action(obs))
    obs, *_ = wrapped.step(agent)  # the next step's base is the law's for the new observation
    assert np.array_equal(wrapped.action(agent), residual_action(law.action(obs), agent, 0.5))
    with pytest.raises(ValueError, match="neither a constant action nor a law"):
        ResidualAction(make(), baseline=type("Nothing", (), {"action": 1.0, "env_kwargs": {}})())


def test_a_policy_trained_on_the_scheduled_rho_keeps_its_law_and_acts_on_it_when_reloaded(tmp_path, monkeypatch):
    import baselines
    from snake_gym.learned import LearnedPolicy
    from snake_gym.training import train
    from snake_gym.wrappers import residual_action

    law = ScheduledRho(np.linspace(-0.3, 0.4, N_PARAMETERS))
    monkeypatch.setattr(baselines, "SCHEDULED_RHO", tmp_path / "scheduled_rho.json")
    (tmp_path / "scheduled_rho.json").write_text(json.dumps(law.record()))
    hp = {"policy": "MlpPolicy", "n_steps": 32, "batch_size": 32, "n_epochs": 1, "normalize": True,
          "env_kwargs": {"phase_reference": "command", "episode_duration": 1.0},
          "env_wrapper": [{"snake_gym.wrappers.ResidualAction": {"baseline": "scheduled rho", "scale": 0.5}}]}
    meta = train("SnakeGym/PoleClimb-v2", "ppo", hp, tmp_path / "run", total_steps=64, n_envs=2, eval_freq=10**6,
                 progress=False)
    assert meta["residual"]["scale"] == 0.5 and "theta" not in meta["env_kwargs"]
    (tmp_path / "scheduled_rho.json").write_text(json.dumps(ScheduledRho.constant(0.1, 0.1).record()))  # shipped anew
    policy = LearnedPolicy(tmp_path / "run")  # acts on the law it learned on, not on the one shipped now
    obs = np.stack([np.asarray(o) for o in _observations(policy.env_kwargs)])
    act = policy.predict(obs, deterministic=True)[0]
    raw = policy.model.predict(policy.obs_normalizer.normalize_obs(obs), deterministic=True)[0]
    np.testing.assert_allclose(act, residual_action(law.action(obs), raw, 0.5), atol=1e-6)


def _observations(env_kwargs: dict) -> list:
    import gymnasium as gym

    env = gym.make("SnakeGym/PoleClimb-v2", **env_kwargs)
    try:
        out = [env.reset(seed=s)[0] for s in (1, 2)]
        out.append(env.step(np.array([0.3, -0.2], dtype=np.float32))[0])  # an estimate under way
        return out
    finally:
        env.close()
