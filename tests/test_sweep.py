"""Sweeps (snake_gym.sweep, scripts/sweep.py): trials, the result store, retries, and runs on a local Ray.

The Ray tests need the ``ray`` extra (part of ``dev``, which CI installs); without it they are skipped with
that reason.  Each starts a local Ray of 2 CPUs (about 5 s) and trains for 512 steps: the 2-trial sweep
took about 37 s and the interrupted one 30 s on 2 idle cores with the training's five evaluations of its own,
which they no longer run (``TINY``; 54 s and 71 s with ``-n 0`` beside other work, from 95 s and 86 s).  Ray runs its workers at nice 15, so beside
other work on the machine they take much longer (407 s for the first beside a run of the evaluation); the
suite runs them at nice 0 (``no_cluster``), since its other xdist worker is always beside them, and on one
worker (``needs_ray``).
"""

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from snake_gym.learned import LearnedPolicy
from snake_gym.sweep import (
    SweepError,
    baseline_trials,
    TrialStore,
    fixed_offsets_record,
    grid_trials,
    parse_hp,
    parse_points,
    policy_label,
    run_sweep,
    run_trial,
    trial_id,
    training_trials,
)

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "scripts" / "sweep.py"

#: A training as small as gives a model: 512 steps (one PPO update of 256 steps on each of the entry's 2
#: environments), two evaluation episodes after it, and none of the training's own evaluations (by default five,
#: of 5 episodes each: 25 episodes, most of a trial's time).
TINY = dict(steps=512, overrides={"n_steps": [256]}, eval_episodes=2, eval_freq=10 ** 6)
#: The same with two of the training's own evaluations (at 256 and 512 steps, through the command line's
#: ``--eval-freq 256``): a training that lasts long enough to be interrupted.
INTERRUPTIBLE = dict(TINY, eval_freq=256)
NO_RAY = "the Ray sweep tests need Ray: pip install -e '.[ray]' (the dev extra has it)"


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def ray_available() -> bool:
    try:
        import ray  # noqa: F401  (only whether it imports)
    except ImportError:
        return False
    return True


def needs_ray(test):
    """A test on a local Ray: skipped without Ray, and in the xdist group ``ray``, so that the suite's workers
    run these one after another on one worker (tests/conftest.py) rather than start two Rays at once."""
    return pytest.mark.xdist_group("ray")(pytest.mark.skipif(not ray_available(), reason=NO_RAY)(test))


@pytest.fixture
def no_cluster(monkeypatch):
    """No RAY_ADDRESS: the sweep starts its own local Ray; its workers at the tests' priority (Ray's
    ``worker_niceness`` config, 15 by default, starves them beside the suite's other xdist worker: a 512-step
    trial took 254 s there, and the interrupted sweep's 300 s timeout ran out)."""
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    monkeypatch.setenv("RAY_worker_niceness", "0")


# ---------------------------------------------------------------------------------------------- trials
def test_training_trials_cross_every_variant_and_name_each_by_its_whole_configuration():
    trials = training_trials(["ppo"], ["PoleClimb-v2", "SnakeGym/PoleHeld-v2"], [0, 1], 1000,
                             {"learning_rate": [1e-4, 3e-4], "env_kwargs.hold_peak_cost_weight": [2.0]})
    assert len(trials) == 2 * 2 * 2
    ids = [trial_id(t) for t in trials]
    assert len(set(ids)) == len(ids)
    held = [t for t in trials if t["env_id"] == "SnakeGym/PoleHeld-v2"]
    assert {t["hp"]["learning_rate"] for t in held} == {1e-4, 3e-4}
    assert all(t["hp"]["env_kwargs"]["hold_peak_cost_weight"] == 2.0 for t in held)
    assert all(t["hp"]["env_kwargs"]["phase_reference"] == "estimate" for t in held)  # the YAML's are kept
    assert policy_label(held[0]) == "PPO env_kwargs.hold_peak_cost_weight=2.0 learning_rate=0.0001"
    # The seed is part of the trial, not of the policy; any change of configuration is another trial.
    assert policy_label(held[0]) == policy_label(held[1]) and held[0]["seed"] != held[1]["seed"]
    changed = dict(trials[0], steps=1001)
    assert trial_id(changed) != trial_id(trials[0]) and trial_id(dict(trials[0])) == trial_id(trials[0])


@pytest.mark.parametrize("call, message", [
    (lambda: training_trials(["dqn"], ["PoleClimb-v2"], [0], 100), "unknown algorithm"),
    (lambda: training_trials(["ppo"], ["PoleSwim-v0"], [0], 100), "unknown task"),
    (lambda: training_trials(["ppo"], ["PoleClimb-v2"], [90], 100), "0-89"),
    (lambda: training_trials(["ppo"], ["PoleClimb-v2"], [0], 0), "steps"),
    (lambda: training_trials(["ppo"], ["PoleClimb-v2"], [0], 100, {"gamma": 0.9}), "list of values"),
    (lambda: training_trials(["ppo"], ["PoleClimb-v2"], [0], 100, {"n_timesteps": [5]}), "steps="),
    (lambda: training_trials(["ppo"], ["PoleClimb-v2"], [0], 100, conf="nowhere.yml"), "no hyperparameter file"),
    (lambda: grid_trials(["PoleClimb-v2"], 0), "at least one seed"),
    (lambda: baseline_trials(["best learned rho"], ["PoleClimb-v2"]), "unknown baseline"),
    (lambda: grid_trials(["PoleClimb-v2"], 1, [("sideways", 0.1, 0.1)]), "phase_reference"),
])
def test_bad_sweeps_are_refused_with_the_reason(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_the_grid_trials_are_the_tuning_scripts_grid_on_its_seeds():
    from baselines import tuning_grid

    trials = grid_trials(["PoleClimb-v2", "PoleHeld-v2"], 3)
    assert len(trials) == 2 * len(list(tuning_grid()))
    assert all(t["seeds"] == [1000, 1001, 1002] for t in trials)


def test_hp_and_grid_point_arguments_parse_lists_and_words():
    assert parse_hp(["policy_kwargs.net_arch=[64, 64],[128, 128]", "env_kwargs.phase_reference=estimate",
                                  "learning_rate=1e-4,3e-4"]) == {
        "policy_kwargs.net_arch": [[64, 64], [128, 128]], "env_kwargs.phase_reference": ["estimate"],
        "learning_rate": [1e-4, 3e-4]}
    with pytest.raises(ValueError, match="KEY=VALUE"):
        parse_hp(["learning_rate"])
    assert parse_points(["command:0.1:0.05"]) == [("command", 0.1, 0.05)]
    for bad in ("estimate:0.1", "estimate:x:0.1", "estimate:0.1:0.1:0.1"):
        with pytest.raises(ValueError, match="REF:RHO_A:RHO_PHI"):
            parse_points([bad])


# ---------------------------------------------------------------------------------------------- serial runs
POINTS = [("estimate", 0.1, 0.05), ("command", 0.1, 0.1)]


def test_a_failing_trial_is_retried_and_one_that_keeps_failing_is_reported_without_stopping_the_sweep(tmp_path):
    ok, flaky, broken = grid_trials(["PoleClimb-v2"], 1, POINTS + [("estimate", 0.0, 0.02)])
    flaky["fail_attempts"] = 1  # the first attempt fails, the second runs
    broken["fail_attempts"] = 99
    result = run_sweep([ok, flaky, broken], tmp_path, backend="serial", retries=2, progress=False, log=lambda _: None)
    entries = result["entries"]
    assert entries[trial_id(ok)]["status"] == "done" and entries[trial_id(ok)]["attempts"] == 1
    assert entries[trial_id(flaky)]["status"] == "done" and entries[trial_id(flaky)]["attempts"] == 2
    assert "InjectedFailure" in entries[trial_id(flaky)]["errors"][0]["error"]
    assert entries[trial_id(broken)]["status"] == "failed" and entries[trial_id(broken)]["attempts"] == 3
    assert [e["attempt"] for e in entries[trial_id(broken)]["errors"]] == [1, 2, 3]
    assert result["failed"] == [trial_id(broken)]
    rows = {r["trial"]: r for r in read_csv(tmp_path / "trials.csv")}
    assert rows[trial_id(broken)]["status"] == "failed" and "fails on purpose" in rows[trial_id(broken)]["error"]
    summary = (tmp_path / "summary.md").read_text()
    assert "## Failed trials" in summary and trial_id(broken) in summary
    # The grid's record has the two points that ran, and a failed trial is run again by the next call.
    record = json.loads((tmp_path / "fixed_offsets.json").read_text())
    assert record["stack"] == entries[trial_id(ok)]["stack"] and record["stack"]["packages"]["mujoco"]
    tuned = record["tasks"]["SnakeGym/PoleClimb-v2"]
    assert len(tuned["grid"]) == 2
    assert tuned["best"]["mean_return"] == max(r["mean_return"] for r in tuned["grid"])
    broken["fail_attempts"] = 0  # now it is another trial (its configuration changed): nothing is rerun but it
    again = run_sweep([ok, flaky, broken], tmp_path, backend="serial", progress=False, log=lambda _: None)
    assert again["ran"] == [trial_id(broken)] and sorted(again["skipped"]) == sorted([trial_id(ok), trial_id(flaky)])


def test_a_rerun_skips_finished_trials_refuses_other_codes_results_and_restart_discards_them(tmp_path):
    trials = grid_trials(["PoleClimb-v2"], 1, POINTS)
    first = run_sweep(trials, tmp_path, backend="serial", progress=False, log=lambda _: None)
    assert sorted(first["ran"]) == sorted(trial_id(t) for t in trials)
    store = TrialStore(tmp_path)
    before = store.path(trial_id(trials[0])).read_bytes()
    second = run_sweep(trials, tmp_path, backend="serial", progress=False, log=lambda _: None)
    assert second["ran"] == [] and len(second["skipped"]) == 2
    assert store.path(trial_id(trials[0])).read_bytes() == before
    # A torn entry is not a finished trial: it runs again.
    store.path(trial_id(trials[1])).write_text('{"id": "')
    third = run_sweep(trials, tmp_path, backend="serial", progress=False, log=lambda _: None)
    assert third["ran"] == [trial_id(trials[1])]
    # An entry another version of the code wrote is refused, and restart discards it.
    entry = json.loads(before)
    store.path(trial_id(trials[0])).write_text(json.dumps({**entry, "code": "0" * 16}))
    with pytest.raises(SweepError, match="other code"):
        run_sweep(trials, tmp_path, backend="serial", progress=False, log=lambda _: None)
    lines = []  # a campaign over sittings keeps it, and says so
    kept = run_sweep(trials, tmp_path, backend="serial", keep_other_code=True, progress=False, log=lines.append)
    assert kept["ran"] == [] and any("keeping 1 finished trial(s) that ran other code" in line for line in lines)
    assert json.loads(store.path(trial_id(trials[0])).read_text())["code"] == "0" * 16  # kept as it was
    fourth = run_sweep(trials, tmp_path, backend="serial", restart=True, progress=False, log=lambda _: None)
    assert len(fourth["ran"]) == 2


def test_a_serial_sweep_keeps_each_trial_as_it_finishes_so_an_interrupted_one_loses_only_the_running_trial(
        tmp_path, monkeypatch):
    from snake_gym.sweep import runners

    trials = grid_trials(["PoleClimb-v2"], 1, POINTS)
    calls = []

    def interrupted_second(config, *args):
        calls.append(trial_id(config))
        if len(calls) == 2:
            raise KeyboardInterrupt  # Ctrl-C (or a kill) during the second trial
        return run_trial(config, *args)

    monkeypatch.setattr(runners, "run_trial", interrupted_second)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(trials, tmp_path, backend="serial", progress=False, log=lambda _: None)
    assert calls == [trial_id(t) for t in trials]
    store = TrialStore(tmp_path)
    assert store.load(trial_id(trials[0]))["status"] == "done" and store.load(trial_id(trials[1])) is None
    monkeypatch.setattr(runners, "run_trial", run_trial)
    again = run_sweep(trials, tmp_path, backend="serial", progress=False, log=lambda _: None)
    assert again["ran"] == [trial_id(trials[1])] and again["skipped"] == [trial_id(trials[0])]


def test_baseline_trials_are_the_evaluations_episodes_and_a_row_of_the_tables(tmp_path):
    from baselines import PositionCompliance
    from snake_gym.evaluation import evaluate, evaluation_seeds

    trials = baseline_trials(["IV-B position compliance", "best fixed rho"], ["PoleClimb-v2"], eval_episodes=2)
    run_sweep(trials, tmp_path, backend="serial", progress=False, log=lambda _: None)
    direct = evaluate({"IV-B": PositionCompliance()}, ["SnakeGym/PoleClimb-v2"], evaluation_seeds(2))
    rows = [r for r in read_csv(tmp_path / "episodes.csv") if r["policy"] == "IV-B position compliance"]
    assert [float(r["episode_return"]) for r in rows] == [r.record.episode_return for r in direct]
    returns = {r["policy"] for r in read_csv(tmp_path / "summary.csv") if r["metric"] == "return"}
    assert returns == {"IV-B position compliance", "best fixed rho"}
    assert {r["policy"] for r in read_csv(tmp_path / "trials.csv")} == returns


def test_the_grid_record_picks_the_winners_as_the_tuning_script_does():
    def entry(ref, a, p, returns, successes):
        return {"config": {"kind": "fixed_rho", "env_id": "SnakeGym/PoleClimb-v2", "phase_reference": ref,
                           "rho_a": a, "rho_phi": p, "seeds": [1000, 1001]},
                "records": [{"episode_return": r, "success": s} for r, s in zip(returns, successes)]}

    record = fixed_offsets_record([entry("estimate", 0.1, 0.05, [10, 12], [False, False]),
                                   entry("estimate", 0.2, 0.05, [5, 6], [True, True]),
                                   entry("command", 0.1, 0.1, [4, 4], [True, True])], {})
    task = record["tasks"]["SnakeGym/PoleClimb-v2"]
    assert (task["best"]["rho_a"], task["best"]["mean_return"]) == (0.1, 11)
    assert (task["most_successful"]["rho_a"], task["most_successful"]["phase_reference"]) == (0.2, "estimate")
    assert record["grid"] == {"rho_a": [0.1, 0.2], "rho_phi": {"estimate": [0.05], "command": [0.1]}}
    assert record["stack"] == [] and record["commit"]  # these entries name no machine; a trial's do


def test_sweep_refuses_empty_repeated_and_unknown_backends(tmp_path):
    trials = grid_trials(["PoleClimb-v2"], 1, POINTS[:1])
    for call, message in [(lambda: run_sweep([], tmp_path), "at least one trial"),
                          (lambda: run_sweep(trials * 2, tmp_path), "repeats"),
                          (lambda: run_sweep(trials, tmp_path, backend="slurm"), "backend"),
                          (lambda: run_sweep(trials, tmp_path, backend="serial", cpus_per_trial=0), "cpus")]:
        with pytest.raises(SweepError, match=message):
            call()


# ---------------------------------------------------------------------------------------------- on Ray
@needs_ray
def test_a_two_trial_sweep_on_a_local_ray_merges_both_and_matches_a_run_in_this_process(tmp_path, no_cluster):
    trials = training_trials(["ppo"], ["PoleClimb-v2"], [0, 1], **TINY)
    trials[1]["fail_attempts"] = 1  # its first attempt fails on its worker: Ray gives the error back, it is retried
    result = run_sweep(trials, tmp_path, backend="ray", num_cpus=2, progress=False, log=lambda _: None)
    ids = [trial_id(t) for t in trials]
    assert result["ran"] and sorted(result["ran"]) == sorted(ids) and result["failed"] == []
    entries = result["entries"]
    assert entries[ids[0]]["attempts"] == 1 and entries[ids[1]]["attempts"] == 2
    assert "InjectedFailure" in entries[ids[1]]["errors"][0]["error"]
    # The merged table: one policy whose cell pools both trials' evaluation episodes.
    episodes = read_csv(tmp_path / "episodes.csv")
    assert sorted({row["trial"] for row in episodes}) == sorted(ids)
    assert {row["training_seed"] for row in episodes} == {"0", "1"} and len(episodes) == 4
    summary = read_csv(tmp_path / "summary.csv")
    ret = [row for row in summary if row["metric"] == "return"]
    assert [(r["policy"], r["task"], r["episodes"]) for r in ret] == [("PPO n_steps=256", "PoleClimb-v2", "4")]
    assert json.loads((tmp_path / "summary.json").read_text())["trials"][ids[0]]["config"]["seed"] == 0
    assert "PPO n_steps=256" in (tmp_path / "summary.md").read_text() and (tmp_path / "bars.png").stat().st_size
    assert [r["status"] for r in read_csv(tmp_path / "trials.csv")] == ["done", "done"]
    # Each trained model is a model folder the evaluation loads.
    policy = LearnedPolicy(tmp_path / "models" / ids[0])
    assert policy.metadata["seed"] == 0 and policy.metadata["vec_env"] == "ThreadVecEnv"
    # Where a trial runs does not change it: the same trial in this process gives the same episodes.
    here = run_trial(trials[0])
    assert [r.episode_return for r in here["records"]] == [r["episode_return"] for r in entries[ids[0]]["records"]]


@needs_ray
def test_an_interrupted_sweep_resumes_without_running_its_finished_trial_again(tmp_path, no_cluster):
    # Two trials at once on 2 CPUs: a grid point (a second or two) and a training with two evaluations of its own
    # (INTERRUPTIBLE: about 15 s); Ctrl-C once the grid point is kept, while the training runs.
    out = tmp_path / "sweep"
    command = [sys.executable, str(SCRIPT), "--out", str(out), "--algo", "ppo", "--tasks", "PoleClimb-v2",
               "--seeds", "0", "--steps", "512", "--hp", "n_steps=256", "--eval-episodes", "2", "--eval-freq",
               "256", "--grid", "--grid-points", "estimate:0.1:0.05", "--grid-seeds", "1", "--baselines",
               "--num-cpus", "2", "--no-progress"]
    grid_id = trial_id(grid_trials(["PoleClimb-v2"], 1, [("estimate", 0.1, 0.05)])[0])
    train_id = trial_id(training_trials(["ppo"], ["PoleClimb-v2"], [0], **INTERRUPTIBLE)[0])
    env = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}
    # Started with SIGINT ignored, as a background job of a non-interactive shell is (and as this suite is when
    # it runs in one): the sweep must still take Ctrl-C (kill -INT) as an interrupt.
    proc = subprocess.Popen(command, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    store = TrialStore(out)
    deadline = time.monotonic() + 120
    while store.load(grid_id) is None and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.2)
    assert store.load(grid_id) is not None, "the grid trial did not finish in time"
    assert store.load(train_id) is None, "the training finished before the interrupt: the test cannot interrupt it"
    proc.send_signal(signal.SIGINT)
    output, _ = proc.communicate(timeout=60)
    assert proc.returncode == 130, output
    assert "run the same command again to resume" in output
    assert store.load(train_id) is None  # the interrupted training left nothing behind as finished
    assert "# Sweep (partial" in (out / "summary.md").read_text()  # the tables of what had finished
    assert [r["trial"] for r in read_csv(out / "trials.csv")] == [grid_id]
    kept = store.path(grid_id).read_bytes()
    resumed = subprocess.run(command, cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stdout + resumed.stderr
    log = resumed.stdout + resumed.stderr
    assert "resuming: 1 of 2 trials already finished" in log and "running 1 trial(s)" in log
    assert f"done {train_id}" in log and f"done {grid_id}" not in log
    assert store.path(grid_id).read_bytes() == kept  # not run, not rewritten
    assert {r["trial"]: r["status"] for r in read_csv(out / "trials.csv")} == {train_id: "done", grid_id: "done"}
    assert (out / "fixed_offsets.json").is_file() and (out / "models" / train_id / "model.zip").is_file()


@needs_ray
def test_a_trial_that_fits_nowhere_on_the_local_ray_is_refused_not_left_waiting(tmp_path, no_cluster):
    trials = grid_trials(["PoleClimb-v2"], 1, POINTS[:1])
    with pytest.raises(SweepError, match="GPU"):
        run_sweep(trials, tmp_path, backend="ray", num_cpus=1, gpus_per_trial=1, progress=False, log=lambda _: None)


def test_a_result_from_other_code_than_the_drivers_is_flagged_and_refused_on_the_next_run(tmp_path, monkeypatch):
    import snake_gym.sweep.runners as runners  # where the serial back end finds run_trial

    real = runners.run_trial

    def stale_worker(*args, **kwargs):  # a node with another version installed
        return {**real(*args, **kwargs), "code": "f" * 16}

    monkeypatch.setattr(runners, "run_trial", stale_worker)
    trials = grid_trials(["PoleClimb-v2"], 1, POINTS[:1])
    lines = []
    run_sweep(trials, tmp_path, backend="serial", progress=False, log=lines.append)
    assert any("ran other code than the driver" in line for line in lines)
    monkeypatch.setattr(runners, "run_trial", real)
    with pytest.raises(SweepError, match="other code"):
        run_sweep(trials, tmp_path, backend="serial", progress=False, log=lambda _: None)


@needs_ray
def test_a_trial_whose_worker_process_dies_is_submitted_again(tmp_path, no_cluster):
    trial, = grid_trials(["PoleClimb-v2"], 1, POINTS[:1])
    trial["crash_attempts"] = 1  # the first attempt's worker exits without a word, as a crash or a lost node
    result = run_sweep([trial], tmp_path, backend="ray", num_cpus=1, progress=False, log=lambda _: None)
    entry = result["entries"][trial_id(trial)]
    assert entry["status"] == "done" and entry["attempts"] == 2
    assert "worker" in entry["errors"][0]["error"].lower(), entry["errors"][0]["error"]
    with pytest.raises(SweepError, match="serial"):
        run_sweep([trial], tmp_path / "serial", backend="serial", progress=False, log=lambda _: None)


# ------------------------------------------------------------------------------------- resumable trials
def cut_short(run):
    """``run`` as a training killed before its end leaves it: its checkpoints, not its result (a PPO rollout of
    512 steps reaches the tiny trial's total at once, so the training itself cannot stop short of it)."""
    for name in ("metadata.json", "model.zip", "vecnormalize.pkl"):
        (run / name).unlink()


def test_a_resumable_trial_goes_on_from_the_checkpoint_a_cut_sitting_left_and_its_folder_goes_once_stored(tmp_path):
    """A training cut short in the store's ``partial/<id>/run`` (here: a shorter training into it, as a sitting
    that ended would leave it) is carried on by the next resumable sweep, which counts its earlier time, and
    removes the folder once the trial's entry is saved; the store reports it while it is under way."""
    from snake_gym.training import train

    (config,) = training_trials(["ppo"], ["PoleClimb-v2"], [3], **TINY)
    tid, store = trial_id(config), TrialStore(tmp_path)
    run = store.workdir(tid) / "run"
    train(config["env_id"], "ppo", config["hp"], run, total_steps=256, seed=3, vec_env="thread", num_threads=1,
          eval_freq=10 ** 6, checkpoint_freq=config["steps"] // 10, keep_checkpoints=1, progress=False)
    cut_short(run)
    under_way = store.partial()
    assert list(under_way) == [tid] and under_way[tid]["steps"] == 500 and under_way[tid]["wall_s"] > 0
    lines = []
    result = run_sweep([config], tmp_path, backend="serial", progress=False, resumable=True, log=lines.append)
    entry = result["entries"][tid]
    assert entry["status"] == "done" and entry["training"]["resumed_at"] == [500]
    assert entry["training"]["earlier_wall_s"] == under_way[tid]["wall_s"]
    # the trial's time is this sitting's (training and validation) and the earlier training's
    assert entry["wall_s"] >= entry["training"]["wall_s"] > entry["training"]["earlier_wall_s"]
    assert [seg["steps"] for seg in entry["training"]["segments"]] == [0, 500] and entry["training"]["steps"] >= 512
    assert not store.workdir(tid).exists() and store.partial() == {}
    LearnedPolicy(tmp_path / "models" / tid)


def test_a_resumable_trial_stopped_in_its_validation_keeps_its_training_and_one_of_other_code_needs_leave(
        tmp_path):
    """A work folder whose training finished (its metadata written last, not interrupted) is validated as it
    is, not trained again from its last checkpoint; one whose checkpoint other code wrote is refused unless
    the sweep keeps other code, and then records each part's code; a work folder beside a saved entry goes."""
    import shutil

    from snake_gym.evaluation import code_digest
    from snake_gym.learned import model_digest
    from snake_gym.training import train

    (config,) = training_trials(["ppo"], ["PoleClimb-v2"], [4], **TINY)
    tid, store = trial_id(config), TrialStore(tmp_path / "a")
    run = store.workdir(tid) / "run"
    meta = train(config["env_id"], "ppo", config["hp"], run, total_steps=config["steps"], seed=4, vec_env="thread",
                 num_threads=1, eval_freq=10 ** 6, checkpoint_freq=config["steps"] // 10, keep_checkpoints=1,
                 progress=False)
    digest = model_digest(run)
    entry = run_sweep([config], store.out, backend="serial", progress=False, resumable=True,
                      log=lambda _: None)["entries"][tid]
    assert entry["training"]["resumed_at"] == [] and entry["training"]["wall_s"] == meta["wall_s"]
    assert model_digest(store.models_dir / tid) == digest and entry["wall_s"] >= meta["wall_s"]
    # a work folder left beside its saved entry (a kill between the two) is removed by the next run
    shutil.copytree(tmp_path / "a" / "models" / tid, store.workdir(tid) / "run")
    run_sweep([config], store.out, backend="serial", progress=False, resumable=True, log=lambda _: None)
    assert not store.workdir(tid).exists()

    other = TrialStore(tmp_path / "b")
    run = other.workdir(tid) / "run"
    train(config["env_id"], "ppo", config["hp"], run, total_steps=256, seed=4, vec_env="thread", num_threads=1,
          eval_freq=10 ** 6, checkpoint_freq=config["steps"] // 10, keep_checkpoints=1, progress=False)
    cut_short(run)
    (state_file,) = (run / "checkpoints").glob("rl_model_run_*_steps.json")
    state = json.loads(state_file.read_text())
    assert state["segments"] == [{"steps": 0, "code": code_digest(), "commit": state["segments"][0]["commit"],
                                  "policy": "stable_baselines3.common.policies.ActorCriticPolicy"}]
    state["segments"][0]["code"] = "other"
    state_file.write_text(json.dumps(state))
    assert other.partial()[tid]["code"] == "other"
    with pytest.raises(SweepError, match="other code"):
        run_sweep([config], other.out, backend="serial", progress=False, resumable=True, log=lambda _: None)
    entry = run_sweep([config], other.out, backend="serial", progress=False, resumable=True, keep_other_code=True,
                      log=lambda _: None)["entries"][tid]
    assert [seg["code"] for seg in entry["training"]["segments"]] == ["other", code_digest()]


def test_resumable_trials_are_refused_on_ray_and_an_off_policy_checkpoint_without_its_buffer_starts_again(
        tmp_path, capsys):
    from snake_gym.sweep.trials import _resume_point

    (config,) = training_trials(["ppo"], ["PoleClimb-v2"], [0], **TINY)
    with pytest.raises(SweepError, match="serial"):
        run_sweep([config], tmp_path, backend="ray", resumable=True, progress=False)
    run = tmp_path / "run"
    (run / "checkpoints").mkdir(parents=True)
    (run / "checkpoints" / "rl_model_100_steps.zip").write_text("x")
    assert _resume_point(config, run) == "latest"
    assert _resume_point({**config, "algo": "tqc"}, run) is None and not run.exists()
    assert "no replay buffer" in capsys.readouterr().out
    assert _resume_point(config, run) is None  # nothing to go on from


def test_a_bar_plot_numbers_long_policy_names_and_keys_them_below_its_panels(tmp_path):
    """A sweep's policies are named by their overrides (a tuning's five settings): their bars are numbered and
    keyed below the panels, which keep their size, where a rotated label would squeeze the panels away."""
    import warnings
    from types import SimpleNamespace

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.image
    import matplotlib.pyplot as plt

    from snake_gym.report import TICK_WIDTH, bar_plot

    tasks = [SimpleNamespace(name="validation poles"), SimpleNamespace(name="validation pipes")]
    cell = {"mean": 1.0, "low": 0.5, "high": 1.5}
    short = ["IV-A curvature compliance", "learned: family_ppo"]
    long = ["RecurrentPPO " + " ".join(f"setting_{k}=0.{k}2881136684755237" for k in range(5)), "PPO frame_stack=4"]
    assert max(map(len, short)) <= TICK_WIDTH < len(long[0])
    sizes = []
    for names in (short, long):
        summary = {n: {t.name: {m: cell for m in ("return", "success", "climb speed")} for t in tasks} for n in names}
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # matplotlib's "Tight layout not applied" among them
            bar_plot(plt, summary, names, tasks, tmp_path / "bars.png")
        sizes.append(matplotlib.image.imread(tmp_path / "bars.png").shape[:2])
    assert sizes[1][1] == sizes[0][1] and sizes[1][0] > sizes[0][0]  # as wide, and taller by the key
