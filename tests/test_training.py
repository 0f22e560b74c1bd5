"""Training: the residual wrapper, the rl-zoo3 hyperparameter files, and scripts/train.py end to end (a tiny
run, resuming from a checkpoint, Ctrl-C), with the saved policy reloading and reproducing its actions."""

import importlib.util
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

import snake_gym
from baselines import PositionCompliance, best_fixed_offsets, family_fixed_offsets
from snake_gym import training as train
from snake_gym.learned import LearnedPolicy
from snake_gym.wrappers import ResidualAction, baseline_policy, residual_action

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "scripts" / "train.py"


def test_a_zero_residual_is_the_baseline_and_the_residual_is_scaled_and_clipped():
    env = ResidualAction(gym.make("SnakeGym/PoleHeld-v2", **PositionCompliance().env_kwargs), scale=0.5)
    assert np.array_equal(env.action(np.zeros(2)), PositionCompliance().action)
    np.testing.assert_allclose(env.action(np.array([0.2, -0.4])), PositionCompliance().action + [0.1, -0.2],
                               atol=1e-7)
    assert np.array_equal(env.action(np.array([5.0, -5.0])), np.clip(PositionCompliance().action + [2.5, -2.5],
                                                                      -1, 1))
    best = ResidualAction(gym.make("SnakeGym/PoleClimb-v2"), baseline="best fixed rho")
    assert np.array_equal(best.base, best_fixed_offsets("SnakeGym/PoleClimb-v2").action)
    assert residual_action(np.zeros(2, np.float32), np.ones((3, 2)), 0.5).shape == (3, 2)


def test_the_residual_wrapper_refuses_an_environment_its_baseline_does_not_fit():
    with pytest.raises(ValueError, match="phase_reference='command'"):
        ResidualAction(gym.make("SnakeGym/PoleClimb-v2"), baseline="IV-A curvature compliance")
    with pytest.raises(ValueError, match="unknown baseline"):
        baseline_policy("IV-C")
    with pytest.raises(ValueError, match="scale"):
        ResidualAction(gym.make("SnakeGym/PoleClimb-v2"), scale=0.0)


@pytest.mark.parametrize("algo", ["ppo"])
def test_the_hyperparameter_files_have_every_task_and_build_their_wrappers(algo):
    path = train.default_hyperparams(algo)
    conf = yaml.safe_load(path.read_text())
    assert set(conf) == set(snake_gym.ENV_IDS)  # the tasks and the family
    for env_id in conf:
        hp = train.load_hyperparams(path, env_id)
        assert isinstance(hp["policy_kwargs"], dict) and isinstance(hp["normalize"], dict)
        env = gym.make(env_id, **hp["env_kwargs"])
        wrapped = train.wrapper_class(hp["env_wrapper"])(env)
        assert isinstance(wrapped, ResidualAction)
    # The family's residual base is the family selections' pooled winner, one setting for every context.
    family = train.wrapper_class(train.load_hyperparams(path, snake_gym.FAMILY_ID)["env_wrapper"])(
        gym.make(snake_gym.FAMILY_ID, **family_fixed_offsets().env_kwargs))
    assert repr(family.baseline) == repr(family_fixed_offsets())
    assert train.literal_call("dict(a=1, b=[2, 3], c=dict(d='x'))") == {"a": 1, "b": [2, 3], "c": {"d": "x"}}
    with pytest.raises(ValueError):
        train.literal_call("__import__('os').system('true')")


def run_train(tmp_path, *extra, timeout=600):
    cmd = [sys.executable, str(SCRIPT), "--algo", "ppo", "--env", "SnakeGym/PoleClimb-v2", "--n-envs", "1",
           "--eval-freq", "256", "--eval-episodes", "1", "--checkpoint-freq", "256", "--run", str(tmp_path / "run"),
           *extra]
    return subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=timeout)


def test_a_tiny_training_run_end_to_end_and_its_policy_reloads_with_the_same_actions(tmp_path):
    proc = run_train(tmp_path, "--steps", "512", "--ship", str(tmp_path / "models" / "tiny"))
    assert proc.returncode == 0, proc.stderr[-3000:]
    # stderr is not a terminal: the progress comes as lines, from the start to the last step
    lines = [line for line in proc.stderr.splitlines() if line.startswith("training steps: ")]
    assert lines[0].startswith("training steps: 0/512 (0 %)") and lines[-1].startswith("training steps: 512/512")
    assert 2 <= len(lines) <= 11
    run, ship = tmp_path / "run", tmp_path / "models" / "tiny"
    for name in ("model.zip", "vecnormalize.pkl", "metadata.json", "learning_curve.csv", "learning_curve.png",
                 "best_model.zip", "checkpoints/rl_model_256_steps.zip",
                 "checkpoints/rl_model_vecnormalize_256_steps.pkl", "logs/progress.csv"):
        assert (run / name).is_file(), name
    meta = json.loads((ship / "metadata.json").read_text())
    assert meta["steps"] == 512 and meta["seed"] == 0 and meta["algorithm"] == "PPO" and meta["commit"]
    assert meta["residual"]["scale"] == 0.5 and meta["last_evaluation"]["timesteps"] == 512
    import stable_baselines3  # what made it: the versions and the BLAS kernel (snake_gym.provenance)
    assert meta["stack"]["packages"]["stable_baselines3"] == stable_baselines3.__version__
    assert meta["stack"]["blas"] and all(b["kernel"] for b in meta["stack"]["blas"])
    # the policy reloads: the same actions from two loads, and the model's own on normalised observations
    a, b = LearnedPolicy(ship), LearnedPolicy(ship)
    env = gym.make("SnakeGym/PoleClimb-v2", **a.env_kwargs)
    obs = np.stack([env.reset(seed=s)[0] for s in (1, 2, 3)])
    act_a, act_b = a.predict(obs, deterministic=True)[0], b.predict(obs, deterministic=True)[0]
    assert np.array_equal(act_a, act_b)
    raw, _ = a.model.predict(a.obs_normalizer.normalize_obs(obs), deterministic=True)
    np.testing.assert_allclose(act_a, residual_action(best_fixed_offsets("SnakeGym/PoleClimb-v2").action, raw, 0.5))
    assert not np.allclose(a.obs_normalizer.obs_rms.mean, 0.0)  # statistics were learned and saved
    # a loaded policy pickles (as its folder) into an evaluation worker and acts the same there
    import pickle

    assert np.array_equal(pickle.loads(pickle.dumps(a)).predict(obs, deterministic=True)[0], act_a)


def test_training_resumes_from_a_checkpoint_with_its_step_count(tmp_path):
    assert run_train(tmp_path, "--steps", "512").returncode == 0
    proc = run_train(tmp_path, "--steps", "768", "--resume",
                     str(tmp_path / "run" / "checkpoints" / "rl_model_256_steps.zip"))
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "resuming from" in proc.stdout and "at 256 steps" in proc.stdout
    meta = json.loads((tmp_path / "run" / "metadata.json").read_text())
    assert meta["steps"] == 768
    curve = np.genfromtxt(tmp_path / "run" / "learning_curve.csv", delimiter=",", names=True)
    assert list(curve["timesteps"]) == [256, 512, 768]  # the curve up to the checkpoint, then the new part


def test_ctrl_c_saves_a_usable_model(tmp_path):
    cmd = [sys.executable, str(SCRIPT), "--algo", "ppo", "--env", "SnakeGym/PoleClimb-v2", "--n-envs", "1",
           "--steps", "100000", "--eval-freq", "100000", "--run", str(tmp_path / "run")]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    deadline, progress = time.time() + 120, tmp_path / "run" / "logs" / "progress.csv"
    # The CSV logger creates the file when it is configured and writes its first row after the first
    # rollout: wait for the row (on a loaded machine the empty file exists well before any step).
    while not (progress.is_file() and progress.stat().st_size > 0) and time.time() < deadline:
        time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err[-3000:]
    meta = json.loads((tmp_path / "run" / "metadata.json").read_text())
    assert meta["interrupted"] and 0 < meta["steps"] < 100000
    policy = LearnedPolicy(tmp_path / "run")
    assert policy.predict(np.zeros(18), deterministic=True)[0].shape == (2,)


def test_a_checkpoint_ships_with_its_own_statistics_and_the_best_is_chosen_by_the_training_evaluation(tmp_path):
    proc = run_train(tmp_path, "--steps", "768")
    assert proc.returncode == 0, proc.stderr[-3000:]
    run, ship = tmp_path / "run", tmp_path / "models" / "early"
    script = [sys.executable, str(ROOT / "scripts" / "ship_checkpoint.py"), str(run), "--ship", str(ship)]
    proc = subprocess.run(script, capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert proc.returncode == 0, proc.stderr[-3000:]
    data = np.load(run / "evaluations.npz")
    returns = dict(zip(data["timesteps"].tolist(), data["results"].mean(axis=1).tolist()))
    meta = json.loads((ship / "metadata.json").read_text())
    chosen = meta["shipped_checkpoint"]
    assert chosen["evaluation_return"] == max(returns[s] for s in (256, 512, 768))
    assert returns[chosen["steps"]] == chosen["evaluation_return"] and meta["steps"] == chosen["steps"]
    assert meta["run_steps"] == json.loads((run / "metadata.json").read_text())["steps"] >= 768
    # the shipped policy is the checkpoint, normalised with the checkpoint's statistics
    import pickle

    from stable_baselines3 import PPO

    policy = LearnedPolicy(ship)
    with open(run / "checkpoints" / f"rl_model_vecnormalize_{chosen['steps']}_steps.pkl", "rb") as f:
        stats = pickle.load(f)
    model = PPO.load(run / "checkpoints" / f"rl_model_{chosen['steps']}_steps.zip", device="cpu")
    env = gym.make("SnakeGym/PoleClimb-v2", **policy.env_kwargs)
    obs = np.stack([env.reset(seed=s)[0] for s in (1, 2)])
    raw, _ = model.predict(stats.normalize_obs(obs), deterministic=True)
    np.testing.assert_allclose(policy.predict(obs, deterministic=True)[0],
                               residual_action(best_fixed_offsets("SnakeGym/PoleClimb-v2").action, raw, 0.5))
    # a step count without a checkpoint is refused, naming those there are
    proc = subprocess.run(script + ["--checkpoint", "300"], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert proc.returncode != 0 and "256" in proc.stderr and "768" in proc.stderr


def test_a_run_killed_outright_resumes_from_its_latest_checkpoint_with_nothing_torn(tmp_path):
    """SIGKILL (no chance to save) after the second checkpoint, then ``--resume latest``: the run carries on from
    the newest checkpoint to the total, its learning curve keeps the evaluations before the kill, the earlier
    CSV log is kept, and no temporary file is left."""
    run = tmp_path / "run"
    cmd = [sys.executable, str(SCRIPT), "--algo", "ppo", "--env", "SnakeGym/PoleClimb-v2", "--n-envs", "1",
           "--eval-freq", "256", "--eval-episodes", "1", "--checkpoint-freq", "256", "--run", str(run),
           "--steps", "100000"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=ROOT,
                            start_new_session=True)
    deadline = time.time() + 300
    try:
        while not (run / "checkpoints" / "rl_model_512_steps.zip").is_file() and time.time() < deadline:
            time.sleep(0.2)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=60)
    assert proc.returncode == -signal.SIGKILL
    assert not (run / "model.zip").exists()  # nothing was saved at the end: it never got there
    saved = sorted(int(p.name.split("_")[2]) for p in (run / "checkpoints").glob("rl_model_*_steps.zip"))
    assert saved[:2] == [256, 512]
    latest = saved[-1]
    proc = run_train(tmp_path, "--steps", str(latest + 512), "--resume", "latest")
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert f"at {latest} steps" in proc.stdout
    meta = json.loads((run / "metadata.json").read_text())
    assert meta["steps"] >= latest + 512 and not meta["interrupted"]  # PPO stops at a whole rollout
    steps = list(np.genfromtxt(run / "learning_curve.csv", delimiter=",", names=True)["timesteps"])
    assert steps[:latest // 256] == [*range(256, latest + 1, 256)]  # the evaluations before the kill, kept
    assert steps == sorted(set(steps)) and steps[-1] >= latest + 256
    assert (run / "logs" / f"progress_until_{latest}.csv").stat().st_size > 0
    assert not [p for p in run.rglob(".*tmp*")] and not list((run / ".saving").iterdir())
    LearnedPolicy(run)  # the result loads


def test_the_library_raises_errors_and_leaves_ctrl_c_as_it_found_it(tmp_path):
    """Only the command lines exit: the library raises TrainingError (a ValueError), and train() puts the
    caller's SIGINT handler back."""
    with pytest.raises(train.TrainingError, match="has no entry for SnakeGym/Unknown-v0"):
        train.load_hyperparams(train.default_hyperparams("ppo"), "SnakeGym/Unknown-v0")
    with pytest.raises(train.TrainingError, match="no checkpoint"):
        train.latest_checkpoint(tmp_path)
    assert issubclass(train.TrainingError, ValueError) and not issubclass(train.TrainingError, SystemExit)

    def handler(signum, frame):  # the caller's own
        pass

    before = signal.signal(signal.SIGINT, handler)
    try:
        hp = train.load_hyperparams(train.default_hyperparams("ppo"), "SnakeGym/PoleClimb-v2")
        train.train("SnakeGym/PoleClimb-v2", "ppo", {**hp, "n_steps": 64, "batch_size": 64, "n_epochs": 1},
                    tmp_path / "run", total_steps=64, n_envs=1, vec_env="dummy", eval_freq=10**6,
                    checkpoint_freq=10**6, progress=False)
        assert signal.getsignal(signal.SIGINT) is handler
    finally:
        signal.signal(signal.SIGINT, before)


def test_a_training_that_fails_closes_its_worlds(tmp_path, monkeypatch):
    made = []
    real = train.make_envs

    def spy(*args, **kwargs):
        vec = real(*args, **kwargs)
        made.append(vec)
        close = vec.close
        vec.closed = False

        def closing():
            vec.closed = True
            close()

        vec.close = closing
        return vec

    def broken(self, *args, **kwargs):
        raise RuntimeError("learn broke")

    from stable_baselines3 import PPO

    monkeypatch.setattr(train, "make_envs", spy)
    monkeypatch.setattr(PPO, "learn", broken)
    hp = train.load_hyperparams(train.default_hyperparams("ppo"), "SnakeGym/PoleClimb-v2")
    with pytest.raises(RuntimeError, match="learn broke"):
        train.train("SnakeGym/PoleClimb-v2", "ppo", {**hp, "n_steps": 64, "batch_size": 64, "n_epochs": 1},
                    tmp_path / "run", total_steps=64, n_envs=1, vec_env="dummy", eval_freq=10**6,
                    checkpoint_freq=10**6, progress=False)
    assert len(made) == 2 and all(vec.closed for vec in made)  # the training worlds and the evaluation's


def test_a_non_editable_install_makes_every_task_loads_a_model_and_trains_with_the_shipped_hyperparameters(
        tmp_path):
    """``pip install .`` (here into a folder, without dependencies: the test's environment has them), then from a
    folder outside the checkout: every id made, a shipped model loaded, 256 steps trained with the defaults."""
    source, target = tmp_path / "source", tmp_path / "site"  # a clean copy: no build/ left by an earlier install
    ignore = shutil.ignore_patterns("__pycache__", "*.egg-info")
    for name in ("snake_gym", "baselines"):
        shutil.copytree(ROOT / name, source / name, ignore=ignore)
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(ROOT / name, source / name)
    isolation = [] if importlib.util.find_spec("setuptools") is None else ["--no-build-isolation"]
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", *isolation, "--target",
                    str(target), str(source)], check=True, capture_output=True, timeout=600)
    script = f"""
import gymnasium as gym, snake_gym
from pathlib import Path
from snake_gym import training
from snake_gym.learned import find_learned_policies
assert Path(snake_gym.__file__).resolve().is_relative_to({str(target.resolve())!r}), snake_gym.__file__
assert training.default_hyperparams("ppo").is_file(), training.HYPERPARAMS
for env_id in snake_gym.TASK_IDS:
    gym.make(env_id).reset(seed=0)
policy = find_learned_policies({str(ROOT / "models")!r})["climb_ppo"]("SnakeGym/PoleClimb-v2")
env = gym.make("SnakeGym/PoleClimb-v2", **policy.env_kwargs)
obs, _ = env.reset(seed=0)
policy.predict(obs)
hp = training.load_hyperparams(training.default_hyperparams("ppo"), "SnakeGym/PoleClimb-v2")
meta = training.train("SnakeGym/PoleClimb-v2", "ppo", {{**hp, "n_steps": 128, "batch_size": 64}}, Path("run"),
                      total_steps=256, n_envs=1, vec_env="dummy", eval_freq=10**6, checkpoint_freq=10**6,
                      progress=False)
assert meta["steps"] >= 256 and Path("run/model.zip").is_file()
print("ok")
"""
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = {**os.environ, "PYTHONPATH": str(target)}
    out = subprocess.run([sys.executable, "-c", script], cwd=work, env=env, capture_output=True, text=True,
                         timeout=600)
    assert out.returncode == 0 and out.stdout.strip().endswith("ok"), out.stderr[-3000:]


def test_a_model_shipped_into_models_records_a_clean_commit(tmp_path):
    models = ROOT / "models" / "some_policy"
    with pytest.raises(train.TrainingError, match="clean commit"):
        train.check_shippable(models, "0123abc-dirty")
    with pytest.raises(train.TrainingError, match="clean commit"):
        train.check_shippable(models, "unknown")
    train.check_shippable(models, "0123abc")  # clean: shipped
    train.check_shippable(tmp_path / "scratch", "0123abc-dirty")  # elsewhere: anything goes


def test_every_residual_entry_is_made_with_its_baseline_s_references():
    """A residual entry of ppo.yml names its environment's references; they must be its baseline's (as
    tuned and selected now), or the training refuses the baseline."""
    import yaml

    from baselines import resolve_baseline

    entries = yaml.safe_load((Path(__file__).resolve().parents[1] / "snake_gym" / "hyperparams" / "ppo.yml")
                             .read_text())
    checked = 0
    for env_id, hp in entries.items():
        for wrapper in hp.get("env_wrapper") or []:
            if isinstance(wrapper, dict) and "snake_gym.wrappers.ResidualAction" in wrapper:
                base = resolve_baseline(wrapper["snake_gym.wrappers.ResidualAction"]["baseline"], env_id)
                for key, value in base.env_kwargs.items():
                    if key in (hp.get("env_kwargs") or {}):
                        assert hp["env_kwargs"][key] == value, (env_id, key)
                checked += 1
    assert checked >= 9


def _tiny_hp():
    hp = train.load_hyperparams(train.default_hyperparams("ppo"), "SnakeGym/PoleClimb-v2")
    return {**hp, "n_steps": 128}


def _recording_resets(monkeypatch):
    """Each reset of a ThreadVecEnv: the seeds it is given, each world's generator state before it, and the
    global numpy and torch generators' states then."""
    import torch

    from snake_gym.sb3 import ThreadVecEnv

    seen, reset = [], ThreadVecEnv.reset

    def recorded(self):
        seen.append((list(self._seeds), [g.bit_generator.state for g in self.venv.np_random],
                     np.random.get_state(legacy=False)["state"]["key"].tolist(), torch.get_rng_state().tolist()))
        return reset(self)

    monkeypatch.setattr(ThreadVecEnv, "reset", recorded)
    return seen


def test_the_training_worlds_are_seeded_ten_times_the_seed_plus_their_index_not_sb3s_seed_plus_index(
        tmp_path, monkeypatch):
    """SB3's model seeds its environment with ``seed + i`` when it is built; ``train`` seeds the worlds again
    with ``10 * seed + i``, so that training seeds 1 and 2 share no world's stream."""
    seen = _recording_resets(monkeypatch)
    meta = train.train("SnakeGym/PoleClimb-v2", "ppo", _tiny_hp(), tmp_path / "run", total_steps=256, seed=1,
                       n_envs=2, vec_env="thread", num_threads=1, eval_freq=10 ** 6, progress=False)
    assert seen[0][0] == [10, 11] == meta["world_seeds"]
    with pytest.raises(ValueError, match="n_envs"):
        train.train("SnakeGym/PoleClimb-v2", "ppo", _tiny_hp(), tmp_path / "other", total_steps=256, seed=1,
                    n_envs=11, progress=False)


def test_a_resumed_run_goes_on_with_the_random_streams_clock_and_checkpoints_it_saved(tmp_path, monkeypatch):
    """With one checkpoint kept, only the newest is left; beside it, the run's state: its steps, its clock and
    every stream.  Resumed from it, the worlds reset unseeded from the saved generator states, and the
    metadata records the resume and counts the earlier time."""
    run, hp = tmp_path / "run", _tiny_hp()
    train.train("SnakeGym/PoleClimb-v2", "ppo", hp, run, total_steps=256, seed=2, n_envs=2, vec_env="thread",
                num_threads=1, eval_freq=10 ** 6, checkpoint_freq=64, keep_checkpoints=1, progress=False)
    names = sorted(p.name for p in (run / "checkpoints").iterdir())
    assert names == ["rl_model_256_steps.zip", "rl_model_run_256_steps.json", "rl_model_vecnormalize_256_steps.pkl"]
    saved = json.loads((run / "checkpoints" / "rl_model_run_256_steps.json").read_text())
    assert saved["steps"] == 256 and saved["resumed_at"] == [] and saved["wall_s"] > 0
    assert set(saved["random"]) == {"worlds", "evaluation_worlds", "action_space", "numpy", "python", "torch"}
    assert len(saved["random"]["worlds"]) == 2
    seen = _recording_resets(monkeypatch)
    meta = train.train("SnakeGym/PoleClimb-v2", "ppo", hp, run, total_steps=512, seed=2, n_envs=2,
                       vec_env="thread", num_threads=1, eval_freq=10 ** 6, checkpoint_freq=64, keep_checkpoints=1,
                       resume="latest", progress=False)
    seeds, states, numpy_key, torch_state = seen[0]
    assert seeds == [None, None] and states == saved["random"]["worlds"]
    # nothing between the restore and the first reset reseeds or draws from the global generators
    assert numpy_key == saved["random"]["numpy"]["state"]["key"] and torch_state == saved["random"]["torch"]
    assert len(saved["random"]["evaluation_worlds"]) == 1 and "action_space" in saved["random"]
    assert states != [json.loads(json.dumps(np.random.default_rng(s).bit_generator.state)) for s in (20, 21)]
    assert meta["resumed_at"] == [256] and meta["earlier_wall_s"] == saved["wall_s"] < meta["wall_s"]
    assert [seg["steps"] for seg in meta["segments"]] == [0, 256]
    again = json.loads((run / "checkpoints" / "rl_model_run_512_steps.json").read_text())
    assert again["resumed_at"] == [256] and again["wall_s"] > saved["wall_s"]
    assert not (run / "checkpoints" / "rl_model_256_steps.zip").exists()


def test_pruning_keeps_the_newest_whole_checkpoints_and_leaves_one_being_written(tmp_path):
    for steps in (100, 200, 300):
        for name in ("rl_model_{}_steps.zip", "rl_model_vecnormalize_{}_steps.pkl", "rl_model_run_{}_steps.json",
                     "rl_model_replay_buffer_{}_steps.pkl", "rl_model_curriculum_{}_steps.json"):
            (tmp_path / name.format(steps)).write_text("x")
    (tmp_path / "rl_model_vecnormalize_400_steps.pkl").write_text("x")  # a checkpoint being written: no .zip yet
    (tmp_path / "notes.txt").write_text("x")
    gone = train.prune_checkpoints(tmp_path, 2)
    assert sorted(p.name for p in gone) == sorted(p.name for p in gone if "_100_" in p.name) and len(gone) == 5
    left = sorted(p.name for p in tmp_path.iterdir())
    assert "rl_model_vecnormalize_400_steps.pkl" in left and "notes.txt" in left
    assert not [n for n in left if "_100_" in n] and len([n for n in left if "_200_" in n]) == 5
    assert train.prune_checkpoints(tmp_path, 2) == []
    # a state whose name has digits, and a killed writer's temporary file, go too
    (tmp_path / "rl_model_plr2_200_steps.json").write_text("x")
    (tmp_path / ".rl_model_500_steps.zip.tmp-123.zip").write_text("x")
    gone = train.prune_checkpoints(tmp_path, 1)
    assert {p.name for p in gone} >= {"rl_model_plr2_200_steps.json", ".rl_model_500_steps.zip.tmp-123.zip"}
    # resumed from an older checkpoint, a run prunes only up to its own newest: the abandoned run's 300 stays
    for steps in (100, 150):
        (tmp_path / f"rl_model_{steps}_steps.zip").write_text("x")
    gone = train.prune_checkpoints(tmp_path, 1, newest=150)
    assert [p.name for p in gone] == ["rl_model_100_steps.zip"]
    assert (tmp_path / "rl_model_150_steps.zip").exists() and (tmp_path / "rl_model_300_steps.zip").exists()
    with pytest.raises(ValueError, match="keep"):
        train.prune_checkpoints(tmp_path, 0)
