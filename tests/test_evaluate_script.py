"""scripts/evaluate.py end to end on a tiny setting: its files exist and parse, its table has a row per policy
and task, a learned policy in the model folder is found, and --video writes playable mp4s.

Most runs are the command line in a subprocess.  Two run the script's ``main`` in this process instead
(:func:`script`), with one thing made smaller than any argument can make it: the tables test's fixed-offset
grid (the fronts' 72 points, 144 episodes at one seed, to 4 points) and the video test's episode (10 s of
frames rendered on the CPU, about 0.3 s a frame, to 1 s); everything else is the command line's own."""

import csv
import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import snake_gym
from snake_gym.learned import LearnedPolicy, find_learned_policies, learning_curve

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "scripts" / "evaluate.py"
TINY = ["--all", "--tasks", "PoleClimb-v2", "PoleHeld-v2", "--seeds", "2", "--grid-seeds", "1", "--workers", "1"]


@pytest.fixture
def script():
    """scripts/evaluate.py as a module of its own (its ``main(argv)`` is the command line), loaded afresh for
    each test, so that what a test patches in it dies with the test."""
    spec = importlib.util.spec_from_file_location("evaluate_script", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def run_main(module, argv, capsys) -> tuple[int, str, str]:
    """``main(argv)`` of :func:`script`'s module: its exit status (0, or the one ``SystemExit`` gave),
    stdout and stderr."""
    try:
        module.main(argv)
        code = 0
    except SystemExit as err:
        code = err.code if isinstance(err.code, int) else 1
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def save_untrained_model(folder: Path, env_id: str = "SnakeGym/PoleClimb-v2") -> None:
    from stable_baselines3 import PPO

    folder.mkdir(parents=True)
    env = gym.make("SnakeGym/PoleClimb-v2", phase_reference="estimate", max_rho_phi=0.2)
    PPO("MlpPolicy", env, n_steps=8, batch_size=8, seed=0, device="cpu").save(folder / "model.zip")
    (folder / "metadata.json").write_text(json.dumps({
        "algorithm": "PPO", "env_id": env_id,
        "env_kwargs": {"phase_reference": "estimate", "max_rho_phi": 0.2, "pole_diameter": 0.1}}))
    (folder / "learning_curve.csv").write_text("timesteps,mean_return\n0,1.0\n100,2.5\n200,3.0\n")


def test_a_saved_model_loads_as_a_policy_with_its_interface_arguments(tmp_path):
    save_untrained_model(tmp_path / "models" / "tiny")
    found = find_learned_policies(tmp_path / "models")
    assert list(found) == ["tiny"] and find_learned_policies(tmp_path / "nothing") == {}
    policy = found["tiny"]("SnakeGym/PoleHeld-v2")
    assert isinstance(policy, LearnedPolicy)
    # the interface arguments travel with it, the task's own (pole_diameter) do not
    assert policy.env_kwargs == {"phase_reference": "estimate", "max_rho_phi": 0.2}
    obs = np.zeros((3, 18))
    action, _ = policy.predict(obs, deterministic=True)
    assert action.shape == (3, 2)
    steps, ret = learning_curve(tmp_path / "models" / "tiny")
    assert list(steps) == [0, 100, 200] and ret[-1] == 3.0
    (tmp_path / "models" / "bad").mkdir()
    (tmp_path / "models" / "bad" / "metadata.json").write_text('{"algorithm": "XYZ"}')
    with pytest.raises(FileNotFoundError, match="model.zip"):
        LearnedPolicy(tmp_path / "models" / "bad")


def test_the_evaluation_script_writes_its_tables_and_plots(tmp_path, script, monkeypatch, capsys):
    """``--all`` on two tasks with the fronts; the fixed-offset grid the fronts run is cut to four points,
    two of each phase reference (:func:`script`)."""
    real = script.tuned_fixed_offsets()
    small = {"rho_a": [0.05, 0.1], "rho_phi": {"estimate": [0.05], "command": [0.1]}}
    assert set(small["rho_a"]) <= set(real["grid"]["rho_a"]) and all(
        set(v) <= set(real["grid"]["rho_phi"][ref]) for ref, v in small["rho_phi"].items())
    monkeypatch.setattr(script, "tuned_fixed_offsets", lambda: {**real, "grid": small})
    save_untrained_model(tmp_path / "models" / "tiny")
    out = tmp_path / "out"
    code, stdout, stderr = run_main(script, [*TINY, "--models", str(tmp_path / "models"), "--out", str(out)], capsys)
    assert code == 0, stderr[-3000:]
    policies = ["open loop", "IV-A curvature compliance", "IV-B position compliance", "best fixed rho",
                "most successful fixed rho", "fixed rho (family)", "scheduled rho", "learned: tiny"]
    for name in ("summary.md", "summary.csv", "summary.json", "episodes.csv", "bars.png", "front_held.png",
                 "front_climb.png", "traces_held.png", "learning_curves.png"):
        assert (out / name).stat().st_size > 0, name
    assert not (out / "traces_transition.png").exists()  # that task was not run
    assert not (out / ".journal").exists()  # every file written: nothing left to resume
    with open(out / "episodes.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(policies) * 2 * 2
    assert {(r["policy"], r["task"]) for r in rows} == {(p, t) for p in policies for t in ("PoleClimb-v2",
                                                                                             "PoleHeld-v2")}
    summary = json.loads((out / "summary.json").read_text())
    assert summary["episodes_per_cell"] == 2 and summary["seeds"] == [100000, 100001]
    assert summary["stack"]["packages"]["numpy"] == np.__version__ and summary["stack"]["cpu"]["count"] >= 1
    assert summary["commit"] and np.__version__ in (out / "summary.md").read_text()
    cell = summary["summary"]["best fixed rho"]["PoleClimb-v2"]["return"]
    returns = [float(r["episode_return"]) for r in rows
               if r["policy"] == "best fixed rho" and r["task"] == "PoleClimb-v2"]
    assert cell["mean"] == pytest.approx(np.mean(returns)) and cell["low"] <= cell["mean"] <= cell["high"]
    table = (out / "summary.md").read_text()
    for task in ("PoleClimb-v2", "PoleHeld-v2"):
        section = table.split(f"### {task}")[1].split("###")[0]
        assert [line.split("|")[1].strip() for line in section.splitlines() if line.startswith("| ")
                and not line.startswith("| policy")] == policies
    assert "hand force (N)" in table.split("### PoleHeld-v2")[1]
    assert "PoleClimb-v2" in stdout and "best fixed rho" in stdout
    # stderr is not a terminal here: progress comes as lines, the last at the end
    lines = [line for line in stderr.splitlines() if line.startswith("episodes: ")]
    assert lines[0].startswith(f"episodes: 0/{len(rows)} (0 %)") and lines[-1].endswith("done")
    assert len(lines) >= 2 and "s left" in stderr
    # the fronts ran the grid given: its 4 points on the two front tasks at one seed
    grid = [line for line in stderr.splitlines() if line.startswith("fixed-offset grid episodes: ")]
    assert grid[0].startswith("fixed-offset grid episodes: 0/8 (0 %)") and grid[-1].endswith("done")


def test_the_default_run_is_the_headline_comparison(tmp_path):
    """Without --all or --full: the generalists found (not the specialists), the best single fixed rho, the
    per-task fixed rho and the paper's three, and the shipped scheduled rho, on the named tasks only, without
    the fronts; progress lines at every tenth of the episodes when stderr is not a terminal."""
    save_untrained_model(tmp_path / "models" / "specialist")
    save_untrained_model(tmp_path / "models" / "generalist", env_id=snake_gym.FAMILY_ID)
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, str(SCRIPT), "--tasks", "PoleClimb-v2", "PoleClimb-v2 x2", "--seeds", "2",
                           "--models", str(tmp_path / "models"), "--out", str(out), "--workers", "2"],
                          capture_output=True, text=True, cwd=ROOT, timeout=600)
    # the twice-duration rows are not part of the headline
    assert proc.returncode == 2 and "PoleClimb-v2 x2" in proc.stderr
    proc = subprocess.run([sys.executable, str(SCRIPT), "--tasks", "PoleClimb-v2", "--seeds", "2",
                           "--models", str(tmp_path / "models"), "--out", str(out), "--workers", "2"],
                          capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    with open(out / "episodes.csv") as f:
        rows = list(csv.DictReader(f))
    policies = ["learned: generalist", "scheduled rho", "fixed rho (family)", "most successful fixed rho",
                "open loop", "IV-A curvature compliance", "IV-B position compliance"]
    assert list(dict.fromkeys(r["policy"] for r in rows)) == policies and len(rows) == 14
    assert not list(out.glob("front_*.png")) and (out / "bars.png").is_file()
    # 14 episodes: a line at 0 and at each tenth passed (1.4, 2.8, ... 14: after 2, 3, 5, 6, 7, 9, 10, 12, 13, 14)
    lines = [line for line in proc.stderr.splitlines() if line.startswith("episodes: ")]
    done = [int(line.split()[1].split("/")[0]) for line in lines]
    assert done == [0, 2, 3, 5, 6, 7, 9, 10, 12, 13, 14], proc.stderr
    assert all(" s elapsed" in line for line in lines) and all("s left" in line for line in lines[1:-1])
    recorded = json.dumps(json.loads((out / "summary.json").read_text())["policies"])
    assert "family_fixed_offsets" in recorded
    assert " at 0x" not in recorded, recorded  # what each policy computes, the same text on every run


def test_everything_compares_the_headlines_policies_too(tmp_path):
    """``--all`` and ``--full`` run every policy: the headline's among them, and the specialists beside the
    generalist; the headline takes only the generalists (:mod:`snake_gym.comparison.names`)."""
    from snake_gym.comparison.names import HEADLINE_BASELINES, headline_policies, main_job_policies

    save_untrained_model(tmp_path / "models" / "specialist")
    save_untrained_model(tmp_path / "models" / "generalist", env_id=snake_gym.FAMILY_ID)
    everything = main_job_policies(tmp_path / "models")
    headline = headline_policies(tmp_path / "models")
    assert set(headline) <= set(everything) and "learned: specialist" in set(everything) - set(headline)
    assert list(headline) == ["learned: generalist", "scheduled rho", *HEADLINE_BASELINES]  # the law is shipped


def test_the_headline_is_about_the_last_generalist_shipped_and_leaves_the_ones_it_superseded_out(tmp_path,
                                                                                                     monkeypatch):
    """A campaign's run becomes the headline's generalist by its folder appended to ``SHIPPED_GENERALISTS``:
    the headline's pairs are then about it, and the generalist shipped before leaves the headline (it keeps
    its rows in the tables over runs); a generalist of a user's own, never shipped, still joins."""
    from snake_gym.comparison import names
    from types import SimpleNamespace

    from snake_gym.comparison.paired import headline_pairs, paired_comparisons

    committed = ROOT / "models" / names.SHIPPED_GENERALISTS[-1]
    assert names.is_generalist(committed) and names.headline_generalist() in names.headline_policies(ROOT / "models")
    for folder in ("old", "new", "mine"):
        save_untrained_model(tmp_path / "models" / folder, env_id=snake_gym.FAMILY_ID)
    monkeypatch.setattr(names, "SHIPPED_GENERALISTS", ("old", "new"))
    headline = names.headline_policies(tmp_path / "models")
    assert "learned: new" in headline and "learned: mine" in headline and "learned: old" not in headline
    assert "learned: old" in names.main_job_policies(tmp_path / "models")
    assert names.headline_generalist() == "learned: new"
    assert headline_pairs()[0] == ("learned: new", "fixed rho (family)")
    assert headline_pairs("learned: old")[0] == ("learned: old", "fixed rho (family)")
    monkeypatch.setattr(names, "SHIPPED_GENERALISTS", ("old", "new", "old"))  # the old one shipped again
    again = names.headline_policies(tmp_path / "models")
    assert "learned: old" in again and "learned: new" not in again
    monkeypatch.setattr(names, "SHIPPED_GENERALISTS", ("old", "new"))

    def result(policy, seed, success):  # what paired_row reads of an EpisodeResult
        return SimpleNamespace(policy=policy, task="PoleClimb-v2", record=SimpleNamespace(seed=seed, success=success))

    results = [result(p, s, ok) for s in range(4) for p, ok in (("learned: new", True), ("learned: old", False),
                                                               ("fixed rho (family)", s % 2 == 0))]
    paired = paired_comparisons(results, ["learned: new", "learned: old", "fixed rho (family)"], ["PoleClimb-v2"])
    assert list(paired) == ["learned: new vs fixed rho (family)"]
    assert paired["learned: new vs fixed rho (family)"]["PoleClimb-v2"]["policy_success"] == 1.0


def test_bad_arguments_are_refused():
    proc = subprocess.run([sys.executable, str(SCRIPT), "--tasks", "PoleFly-v0"], capture_output=True,
                          text=True, cwd=ROOT, timeout=120)
    assert proc.returncode == 2 and "PoleFly-v0" in proc.stderr and "PoleClimb-v2" in proc.stderr


def test_video_writes_an_mp4_per_policy_and_task(tmp_path, script, monkeypatch, capsys):
    """The headline's PoleClimb-v2 cut to 1 s (20 steps) for the run (:func:`script`): a video renders a frame
    per step on the CPU, whatever the episode's length."""
    import imageio.v2 as imageio  # the video extra, part of dev

    from snake_gym.evaluation import Task

    short = Task("PoleClimb-v2", "SnakeGym/PoleClimb-v2", {"episode_duration": 1.0})
    assert "PoleClimb-v2" in [t.name for t in script.NAMED_TASKS]
    monkeypatch.setattr(script, "NAMED_TASKS", [short])  # MuJoCo renders headless: tests/conftest.py chose EGL
    out = tmp_path / "out"
    code, _, stderr = run_main(script, ["--tasks", "PoleClimb-v2", "--policies", "IV-B position compliance",
                                        "open loop", "--seeds", "1", "--no-plots", "--workers", "1", "--video",
                                        "--models", str(tmp_path / "none"), "--out", str(out)], capsys)
    assert code == 0, stderr[-3000:]
    videos = sorted((out / "videos").glob("*.mp4"))
    assert [v.name for v in videos] == ["IV-B_position_compliance__PoleClimb-v2.mp4", "open_loop__PoleClimb-v2.mp4"]
    with open(out / "episodes.csv") as f:
        steps = {r["policy"]: int(r["steps"]) for r in csv.DictReader(f)}
    for video, policy in zip(videos, ["IV-B position compliance", "open loop"]):
        frames = [f for f in imageio.get_reader(video)]
        assert len(frames) == steps[policy] == 20 and frames[0].shape == (480, 480, 3)  # a frame per step: 1 s at 50 ms
        assert frames[0].std() > 10  # a scene, not a blank frame


def test_an_evaluation_killed_mid_run_resumes_with_the_results_of_an_uninterrupted_one(tmp_path):
    """SIGKILL after a few episodes: no table is written, the journal keeps the finished episodes; the same
    command again runs only the rest, and its files equal those of a run that was never interrupted."""
    import signal
    import time

    from snake_gym.evaluation import EpisodeJournal

    args = ["--tasks", "PoleClimb-v2", "PoleHeld-v2", "--seeds", "3", "--grid-seeds", "0", "--no-plots",
            "--policies", "IV-A curvature compliance", "IV-B position compliance", "--workers", "1",
            "--models", str(tmp_path / "none")]

    def command(out):
        return [sys.executable, str(SCRIPT), *args, "--out", str(out)]

    reference = subprocess.run(command(tmp_path / "ref"), capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert reference.returncode == 0, reference.stderr[-3000:]
    out = tmp_path / "out"
    journal = out / ".journal" / "episodes.journal"
    proc = subprocess.Popen(command(out), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=ROOT,
                            start_new_session=True)
    deadline = time.time() + 300
    try:
        while time.time() < deadline:
            if journal.is_file() and journal.stat().st_size > 0 and len(EpisodeJournal.read(journal)[1]) >= 4:
                break
            time.sleep(0.1)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=60)
    assert not (out / "summary.csv").exists() and not (out / "episodes.csv").exists()
    kept = len(EpisodeJournal.read(journal)[1])
    assert 4 <= kept < 12
    left = journal.read_bytes()
    resumed = subprocess.run(command(out), capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert resumed.returncode == 0, resumed.stderr[-3000:]
    assert f"resuming: {kept} episodes" in resumed.stdout
    for name in ("episodes.csv", "summary.csv"):
        assert (out / name).read_bytes() == (tmp_path / "ref" / name).read_bytes(), name
    assert json.loads((out / "summary.json").read_text())["resumed_episodes"] == kept
    assert not (out / ".journal").exists()
    # a journal left by another evaluation is refused, not mixed in
    (out / ".journal").mkdir()
    (out / ".journal" / "episodes.journal").write_bytes(left)
    other = subprocess.run([*command(out)[:-2], "--seeds", "2", "--out", str(out)], capture_output=True, text=True,
                           cwd=ROOT, timeout=600)
    assert other.returncode == 2 and "another evaluation" in other.stderr and "--restart" in other.stderr
