"""snake_gym.staleness and scripts/stale_results.py on a small git repository made here: a result recording
commit A is physics-stale once a physics file changes, only code-changed when another file of the package
does, and unknown when its commit is not in the history."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from snake_gym.staleness import PHYSICS_PATHS, committed_results, judge, recorded_commits, report

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "stale_results.py"


def git(repo, *args):
    return subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", "-c", "commit.gpgsign=false",
                           *args], cwd=repo, check=True, capture_output=True, text=True).stdout.strip()


def write(repo, path, text):
    (repo / path).parent.mkdir(parents=True, exist_ok=True)
    (repo / path).write_text(text)


def commit_all(repo, message):
    git(repo, "add", "-A")
    git(repo, "commit", "-q", "-m", message)
    return git(repo, "rev-parse", "HEAD")


@pytest.fixture
def repo(tmp_path):
    """Commit A0: the package's physics and report code; A: the wrap-window table (a result among the physics
    code) recording A0; B: a result recording A and one recording nothing."""
    repo = tmp_path / "repo"
    repo.mkdir()
    git(repo, "init", "-q")
    write(repo, "snake_gym/sim.py", "STEP = 1\n")
    write(repo, "snake_gym/report.py", "WIDTH = 1\n")
    write(repo, "README.md", "a\n")
    a0 = commit_all(repo, "A0")
    write(repo, "snake_gym/envs/data/wrap_windows.json", json.dumps({"commit": a0}))
    a = commit_all(repo, "A: the wrap windows")
    write(repo, "docs/evaluation/headline/summary.json", json.dumps({"command": "x", "commit": a}))
    write(repo, "docs/sweeps/s/summary.json", json.dumps({"command": "y"}))
    b = commit_all(repo, "B: results")
    return repo, a, b


def statuses(repo):
    return {r.path: r.status for r in committed_results(repo)}


def test_a_result_is_current_until_a_physics_file_changes_then_physics_stale(repo):
    repo, a, _ = repo
    assert statuses(repo) == {"docs/evaluation/headline/summary.json": "current",
                              "docs/sweeps/s/summary.json": "current",
                              "snake_gym/envs/data/wrap_windows.json": "current"}  # its own change not counted
    write(repo, "snake_gym/sim.py", "STEP = 2\n")
    commit_all(repo, "C: physics")
    results = {r.path: r for r in committed_results(repo)}
    headline = results["docs/evaluation/headline/summary.json"]
    assert headline.status == "physics-stale" and headline.made_at[0].commit == a
    assert headline.made_at[0].physics == ("snake_gym/sim.py",) and headline.made_at[0].source == "recorded"
    sweep = results["docs/sweeps/s/summary.json"]  # no commit recorded: the commit that added it stands in
    assert sweep.status == "physics-stale" and sweep.made_at[0].source == "git log"
    assert "physics-stale  docs/evaluation/headline/summary.json" in report(list(results.values()))


def test_a_change_elsewhere_in_the_package_is_code_changed_and_outside_it_nothing(repo):
    repo, a, _ = repo
    write(repo, "README.md", "b\n")
    commit_all(repo, "C: docs")
    assert set(statuses(repo).values()) == {"current"}
    write(repo, "snake_gym/report.py", "WIDTH = 2\n")
    commit_all(repo, "D: reporting")
    assert statuses(repo)["docs/evaluation/headline/summary.json"] == "code-changed"
    assert judge(a, repo).physics == ()


def test_a_commit_not_in_the_history_is_unknown_and_dirty_is_kept(repo):
    repo, a, _ = repo
    write(repo, "models/m/metadata.json", json.dumps({"commit": "0" * 40}))
    write(repo, "baselines/fixed_selection.json", json.dumps({"made_by": [{"commit": a + "-dirty"},
                                                                         {"commit": "unknown"}]}))
    commit_all(repo, "C")
    results = {r.path: r for r in committed_results(repo)}
    assert results["models/m/metadata.json"].status == "unknown"
    selection = results["baselines/fixed_selection.json"]
    assert [(m.commit, m.dirty, m.status) for m in selection.made_at] == [(a, True, "current"),
                                                                          ("unknown", False, "unknown")]
    assert selection.status == "unknown"


def test_every_commit_of_a_record_counts_but_not_a_later_verification():
    record = {"commit": "a", "tasks": {"x": {"tuned_by": {"commit": "b"}}, "y": {"tuned_by": {"commit": "a"}}},
              "runs": [{"commit": "c"}], "verified_on": {"commit": "d"}}
    assert recorded_commits(record) == ["a", "b", "c"]


def test_the_physics_paths_exist_here():
    root = Path(__file__).resolve().parents[1]
    assert [p for p in PHYSICS_PATHS if not (root / p).exists()] == []


def test_the_command_reports_and_exits_0_unless_asked_to_check(repo, tmp_path):
    repo, _, _ = repo
    write(repo, "snake_gym/sim.py", "STEP = 3\n")
    commit_all(repo, "C: physics")
    run = [sys.executable, str(SCRIPT), "--repo", str(repo)]
    out = subprocess.run(run, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert "3 committed results against HEAD: 3 physics-stale" in out.stdout
    assert subprocess.run(run + ["--check"], capture_output=True, timeout=60).returncode == 1
    shallow = tmp_path / "shallow"  # a shallow clone: the recorded commit is not in its history
    subprocess.run(["git", "clone", "-q", "--depth", "1", f"file://{repo}", str(shallow)], check=True,
                   capture_output=True)
    out = subprocess.run([sys.executable, str(SCRIPT), "--repo", str(shallow), "--check"], capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0 and "0 physics-stale, 0 code-changed, 3 unknown" in out.stdout, out.stdout
