"""The generalist's table over training runs (snake_gym.comparison.generalist, scripts/generalist.py) and the
family's single fixed rho."""

import json
import re
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import snake_gym
from baselines import family_fixed_offsets, fixed_selection, resolve_baseline, tuned_fixed_offsets
from snake_gym.comparison import generalist, validation
from snake_gym.comparison.columns import columns
from baselines.schedule_fit import final_law
from snake_gym.comparison.fixed import scheduled_runs
from snake_gym.comparison.names import FAMILY_NAME, GENERALIST, PER_TASK_NAME, SCHEDULED_NAME, run_name
from snake_gym.comparison.runs import training_runs
from snake_gym.comparison.scores import run_episodes
from snake_gym.evaluation import EpisodeJournal, run_episode
from snake_gym.sweep import run_sweep, training_trials

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "scripts" / "generalist.py"
FITS = ROOT / "docs" / "sweeps" / "schedule_fits"
CONTEXTS = ["PoleClimb", "PoleHeld"]


def test_the_family_fixed_rho_is_the_pooled_winner_of_the_points_every_selection_run_searched():
    runs = fixed_selection()["family"]["runs"]
    chosen = family_fixed_offsets()
    key = (chosen.env_kwargs["phase_reference"], chosen.rho_a, chosen.rho_phi)
    pooled = {}
    for run in runs:
        for row in run["rows"]:
            k = (row["phase_reference"], row["rho_a"], row["rho_phi"])
            pooled.setdefault(k, []).append(np.mean(row["successes"]) * len(row["successes"]))
    every = {k: sum(v) for k, v in pooled.items() if len(v) == len(runs)}
    assert key in every and every[key] == max(every.values())
    # It is also a selection run's own winner, and the residual base the family's hyperparameters name.
    assert key in {(r["winner"]["phase_reference"], r["winner"]["rho_a"], r["winner"]["rho_phi"]) for r in runs}
    assert repr(resolve_baseline(FAMILY_NAME)) == repr(chosen)


#: The tests of the two tiny training runs share a worker, so that the runs and their table (module fixtures)
#: are made once.
ONE_SWEEP = pytest.mark.xdist_group("generalist_sweep")


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    """Two tiny training runs of the family, through the sweep's store."""
    out = tmp_path_factory.mktemp("family_sweep")
    trials = training_trials(["ppo"], [snake_gym.FAMILY_ID], [0, 1], steps=64, eval_episodes=1, n_envs=1,
                             eval_freq=10 ** 6)
    run_sweep(trials, out, backend="serial", progress=False)
    return out


@pytest.fixture(scope="module")
def selection(tmp_path_factory):
    """The committed selections cut to their first run each."""
    record = fixed_selection()
    small = {"family": {"runs": record["family"]["runs"][:1]},
             "per_task": {k: {"runs": v["runs"][:1]} for k, v in record["per_task"].items()}}
    path = tmp_path_factory.mktemp("selection") / "selection.json"
    path.write_text(json.dumps(small))
    return path


@pytest.fixture(scope="module")
def schedule_fits(tmp_path_factory):
    """A folder of one finished fit of the scheduled rho: the committed fit 4's record."""
    out = tmp_path_factory.mktemp("schedule_fits")
    (out / "fit-4").mkdir()
    (out / "fit-4" / "fit.json").write_text((FITS / "fit-4" / "fit.json").read_text())
    return out


@pytest.fixture(scope="module")
def table(sweep, selection, schedule_fits, tmp_path_factory):
    """The two runs, the fixed baselines and a fit of the scheduled rho on two contexts, their variants and a
    split (a seed each), journalled where the command line's ``--out`` keeps its journals."""
    out = tmp_path_factory.mktemp("docs")
    cols = columns(CONTEXTS, named_seeds=1, variant_seeds=1, splits=["test_interpolation"], split_seeds=1)
    runs = training_runs(sweep)
    episodes, rows = generalist.evaluate_all(cols, runs, json.loads(selection.read_text()),
                                             journals=out / ".journal", workers=1, models=ROOT / "models",
                                             scheduled=scheduled_runs(schedule_fits))
    return out, cols, runs, episodes, rows


@ONE_SWEEP
def test_the_table_scores_every_run_by_its_own_episodes_and_resumes(table, selection, schedule_fits, capsys):
    out, cols, runs, episodes, rows = table
    record = generalist.make_record(cols, episodes, rows, runs, command="test", bootstrap_seed=0, other_seeds=0)
    lines = generalist.report(record, (1, 1, 1), tuned_fixed_offsets(),
                              by_run=lambda row, j: run_episodes(cols, episodes, rows, row, j))
    assert record["columns"] == ["PoleClimb", "PoleHeld", "PoleClimb x2", "PoleHeld x2",
                                 "PoleClimb (physics step 1.25 ms)", "PoleHeld (physics step 1.25 ms)",
                                 "PoleClimb (domain randomisation)", "PoleHeld (domain randomisation)",
                                 "test_interpolation"]
    assert record["runs"] == {GENERALIST: 2, FAMILY_NAME: 1, PER_TASK_NAME: 1, SCHEDULED_NAME: 1}
    # The scheduled rho's run is the fit's own law, on every column, and the generalist is paired against it.
    law = final_law(json.loads((FITS / "fit-4" / "fit.json").read_text()))
    (cell,) = episodes[(f"{SCHEDULED_NAME}: fit 4", "PoleClimb")]
    again = run_episode(gym.make(snake_gym.task_id("PoleClimb"), **law.env_kwargs), law, cell.seed)
    assert (again.success, again.episode_return) == (cell.success, cell.episode_return)
    assert not np.isnan(np.array(record["success"][SCHEDULED_NAME], dtype=float)).any()
    assert f"{GENERALIST} vs {SCHEDULED_NAME}" in record["paired"]
    # Run i's cells are the episodes of training run i's own model, on each column's own task and seed.
    learned = np.array(record["success"][GENERALIST])
    returns = np.array(record["mean_return"][GENERALIST])
    for i, run in enumerate(runs):
        for j, c in enumerate(cols):
            (episode,) = episodes[(run_name(run["seed"]), c.name)]
            assert learned[i, j] == float(episode.success) and returns[i, j] == episode.episode_return
    assert record["training_runs"][1]["trial"] == runs[1]["trial"] != runs[0]["trial"]
    # The per-task rho is told its task: entries on its contexts' columns, none on the family's split.
    per_task = np.array(record["success"][PER_TASK_NAME], dtype=float)
    assert np.isnan(per_task[0, -1]) and not np.isnan(per_task[0, :-1]).any()
    assert set(record["per_context"][GENERALIST]) == set(record["columns"])
    assert set(record["per_context"][PER_TASK_NAME]) == set(record["columns"][:-1])
    for line in ("## The targets of issue 24, as measured", "| P(improvement) over the best single fixed rho",
                 "| at twice the duration", "| on PoleHeld, peak force felt"):
        assert any(x.startswith(line) for x in lines), line
    # each run's successes seed by seed, and the paired verdicts over runs against the family rho made of them
    outcomes = record["outcomes"][GENERALIST]["PoleClimb"]
    assert outcomes["runs"] == [[learned[i, 0]] for i in range(len(runs))] and len(outcomes["seeds"]) == 1
    pair = record["paired"][f"{GENERALIST} vs {FAMILY_NAME}"]
    assert list(pair) == ["PoleClimb", "PoleHeld"] and pair["PoleClimb"]["runs"] == [2, 1]
    assert "## Paired verdicts over runs" in lines and any("(ceiling " in x for x in lines)
    assert record["training_runs"][0]["env_id"] == snake_gym.FAMILY_ID
    assert f"on `{snake_gym.FAMILY_ID}`'s training distribution" in lines[4]
    capsys.readouterr()
    again, _ = generalist.evaluate_all(cols, runs, json.loads(selection.read_text()), journals=out / ".journal",
                                       workers=1, models=ROOT / "models", scheduled=scheduled_runs(schedule_fits))
    said = capsys.readouterr().out
    assert "(0 from the journal" not in said and "from the journal" in said
    assert {k: [(r.success, r.episode_return) for r in v] for k, v in again.items()} == {
        k: [(r.success, r.episode_return) for r in v] for k, v in episodes.items()}


@ONE_SWEEP
def test_the_command_line_writes_the_table_and_ships_the_median_run(table, sweep, selection, schedule_fits, tmp_path):
    """``table`` (every episode from the journals the library's evaluation left) and ``ship``."""
    out = table[0]
    argv = [sys.executable, str(SCRIPT), "table", "--runs", str(sweep), "--out", str(out), "--selection",
            str(selection), "--schedule-fits", str(schedule_fits), "--seeds", "1", "--variant-seeds", "1", "--split-seeds", "1", "--other-seeds", "0",
            "--contexts", *CONTEXTS, "--splits", "test_interpolation", "--workers", "1"]
    made = subprocess.run(argv, capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert made.returncode == 0, made.stderr[-3000:]
    assert "(0 from the journal" not in made.stdout
    record = json.loads((out / "generalist.json").read_text())
    assert record["command"].startswith("python scripts/generalist.py table --runs")
    assert (out / "generalist_profile.png").stat().st_size > 0 and (out / "generalist_runs.png").stat().st_size > 0
    assert f"| {GENERALIST} | 2 |" in (out / "generalist.md").read_text()
    shipped = tmp_path / "models" / "family_ppo"
    ship = [sys.executable, str(SCRIPT), "ship", "--out", str(out), "--to", str(shipped), "--runs", str(sweep)]
    refused = subprocess.run(ship, capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert refused.returncode != 0 and "run `validate` first" in refused.stderr  # the table is never read
    validate = subprocess.run([sys.executable, str(SCRIPT), "validate", "--out", str(out), "--runs", str(sweep),
                               "--episodes", "1", "--workers", "1"], capture_output=True, text=True, cwd=ROOT,
                              timeout=600)
    assert validate.returncode == 0, validate.stderr[-3000:]
    checked = json.loads((out / "generalist_validation.json").read_text())
    assert [r["seed"] for r in checked["runs"]] == [0, 1]
    for r in checked["runs"]:
        assert r["validation poles"]["episodes"] == r["validation pipes"]["episodes"] == 1
        assert r["success"] == pytest.approx(2 / 3 * r["validation poles"]["success"]
                                             + 1 / 3 * r["validation pipes"]["success"])
    done = subprocess.run(ship, capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    twice = subprocess.run([*ship, str(sweep)], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert twice.returncode != 0 and "a seed twice" in twice.stderr  # two folders may join, never one seed twice
    meta = json.loads((shipped / "metadata.json").read_text())["generalist"]
    chosen = checked["runs"][validation.median_run(checked["runs"])]
    assert meta["chosen_seed"] == chosen["seed"] and [r["seed"] for r in meta["runs"]] == [0, 1]
    assert meta["rule"] == validation.SHIP_RULE and "validation seeds" in meta["rule"]
    assert (shipped / "model.zip").read_bytes() == (sweep / "models" / chosen["trial"] / "model.zip").read_bytes()


def test_validate_and_ship_take_a_variant_s_runs_from_the_campaign_s_store_unless_told(monkeypatch):
    import importlib.util

    spec = importlib.util.spec_from_file_location("generalist_script", SCRIPT)
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    seen = []
    for command in ("ship", "validate"):
        monkeypatch.setattr(script, command, lambda args: seen.append((args.command, args.runs)))
    for command in ("ship", "validate"):
        script.main([command])
        script.main([command, "--variant", "ppo_lstm_final"])
        script.main([command, "--variant", "ppo_lstm_final", "--runs", "elsewhere"])
    store, family = ROOT / "sweeps" / "learners", ROOT / "sweeps" / "family_ppo"
    assert seen == [(c, runs) for c in ("ship", "validate") for runs in ([family], [store], [Path("elsewhere")])]


@ONE_SWEEP
def test_held_out_scores_every_run_and_baseline_on_the_pipe_tasks(sweep, tmp_path):
    record = fixed_selection()
    selection = tmp_path / "selection.json"
    selection.write_text(json.dumps({"family": {"runs": record["family"]["runs"][:2]}}))
    out = tmp_path / "docs"
    proc = subprocess.run([sys.executable, str(SCRIPT), "held-out", "--runs", str(sweep), "--out", str(out),
                           "--selection", str(selection), "--seeds", "1", "--contexts", "PipeClimb", "--workers",
                           "1"], capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    rows = json.loads((out / "generalist_held_out.json").read_text())["rows"]
    winners = {p for p in rows if p.startswith(FAMILY_NAME)}
    assert {run_name(0), run_name(1), "best fixed rho (per task grid)"} <= set(rows)
    assert 1 <= len(winners) <= 2 and all(set(cells) == {"PipeClimb"} for cells in rows.values())
    # Each row is its own policy's episode, as the journals kept it.
    journalled = {}
    for path in (out / ".journal").glob("*.journal"):
        for result in EpisodeJournal.read(path)[1].values():
            journalled[result.policy] = (float(result.record.success), result.record.episode_return)
    assert {p: (c["PipeClimb"]["success"], c["PipeClimb"]["mean_return"]) for p, c in rows.items()} == journalled
    assert "| policy | PipeClimb |" in (out / "generalist_held_out.md").read_text()


@pytest.fixture(scope="module")
def campaign_store(sweep, tmp_path_factory):
    """The two tiny runs as a campaign's final runs (variant ``tiny_final``), beside a run of another variant
    that the table must leave out."""
    import shutil

    out = tmp_path_factory.mktemp("campaign_store")
    shutil.copytree(sweep / "models", out / "models")
    (out / "trials").mkdir()
    for path in sorted((sweep / "trials").glob("*.json")):
        entry = json.loads(path.read_text())
        entry["config"]["variant"] = "tiny_final"
        (out / "trials" / path.name).write_text(json.dumps(entry))
        if entry["config"]["seed"] == 0:  # the same model under another variant's trial
            entry["config"]["variant"], entry["id"] = "tiny_screen", entry["id"] + "_screen"
            shutil.copytree(sweep / "models" / path.stem, out / "models" / entry["id"])
            (out / "trials" / f"{entry['id']}.json").write_text(json.dumps(entry))
    return out


@ONE_SWEEP
def test_the_learners_table_takes_one_variants_runs_on_poles_and_pipes_with_iv_a_and_the_old_generalist_everywhere(
        campaign_store, selection, schedule_fits, tmp_path):
    with pytest.raises(SystemExit, match="a seed twice"):
        training_runs(campaign_store)
    assert [r["seed"] for r in training_runs(campaign_store, variant="tiny_final")] == [0, 1]
    with pytest.raises(SystemExit, match="of variant 'nothing'"):
        training_runs(campaign_store, variant="nothing")
    one = training_runs(campaign_store, variant="tiny_final", exclude={training_runs(campaign_store, "tiny_final")[0]["trial"]})
    assert [r["seed"] for r in one] == [1]
    out = tmp_path / "docs"
    argv = [sys.executable, str(SCRIPT), "learners", "--variant", "tiny_final", "--runs", str(campaign_store),
            "--out", str(out), "--selection", str(selection), "--schedule-fits", str(schedule_fits), "--seeds", "1",
            "--variant-seeds", "1", "--split-seeds", "1", "--other-seeds", "0", "--contexts", "PoleHeld",
            "PipeTransition", "--splits", "test_pipe", "--workers", "1"]
    # every row but the runs', into the journals, as while the runs train; no table
    first = subprocess.run([*argv, "--baselines-only"], capture_output=True, text=True, cwd=ROOT, timeout=900)
    assert first.returncode == 0, first.stderr[-3000:]
    assert "no table written" in first.stdout and not (out / "learners.json").exists()
    journals = [path.name for path in (out / ".journal" / "learners").glob("*.journal")]
    assert journals and not [n for n in journals if n.startswith("generalist-learned")], journals
    made = subprocess.run(argv, capture_output=True, text=True, cwd=ROOT, timeout=900)
    assert made.returncode == 0, made.stderr[-3000:]
    # ... which the table then took from them, evaluating the runs alone
    counts = re.findall(r"^  (\S+): (\d+) policies x (\d+) columns x (\d+) seeds \((\d+) from the journal",
                        made.stdout, flags=re.M)
    assert {label.split("-")[0] for label, *_ in counts} >= {"learned", "everywhere", "family", "scheduled"}
    for label, policies, cols, seeds, done in counts:
        assert int(done) == (0 if label.startswith("learned-") else int(policies) * int(cols) * int(seeds)), label
    record = json.loads((out / "learners.json").read_text())
    name = "learned: tiny_final"
    assert record["generalist"] == name and record["targets_of"] == "learners"
    assert record["runs"][name] == 2 and record["runs"]["IV-A curvature compliance"] == 1
    assert record["runs"][GENERALIST] == 1  # the generalist shipped before, models/family_ppo
    for row in (name, "IV-A curvature compliance", GENERALIST):  # on every column, the split too
        assert not np.isnan(np.array(record["success"][row], dtype=float)).any(), row
    assert set(record["paired"]) >= {f"{name} vs {FAMILY_NAME}", f"{name} vs IV-A curvature compliance",
                                     f"{name} vs {SCHEDULED_NAME}", f"{name} vs {GENERALIST}"}
    assert set(record["paired"][f"{name} vs IV-A curvature compliance"]) == {"PoleHeld", "PipeTransition", "test_pipe"}
    targets = record["targets"]
    assert "superior (lower bound > 0) to the single fixed rho on PipeTransition" in targets
    assert any(t.startswith("on test_pipe, success at least") for t in targets)
    assert any(t.startswith("on PoleHeld, peak force felt") for t in targets)
    text = (out / "learners.md").read_text()
    assert text.startswith(f"# {name} over training runs") and "## The targets of issue 38, as measured" in text
    from snake_gym.sweep.campaign import status
    from snake_gym.sweep.store import TrialStore

    state = status(TrialStore(campaign_store))  # the status page's count (these tiny runs are none of its trials)
    assert (record["campaign"]["trials"], record["campaign"]["compute_s"]) == (state["trials_done"], state["compute_s"])
    # each target as its pair's bound says
    pipe = record["paired"][f"{name} vs {FAMILY_NAME}"]["PipeTransition"]
    assert targets["superior (lower bound > 0) to the single fixed rho on PipeTransition"] == (pipe["low"] > 0)
    assert "superior (lower bound > 0) to the single fixed rho on PoleWideningTaper" in targets  # not measured: a row
    assert not targets["superior (lower bound > 0) to the single fixed rho on PoleWideningTaper"]
    assert any(t.startswith("ahead of the scheduled rho") for t in targets)
    assert (out / "learners_profile.png").stat().st_size > 0 and (out / "learners_runs.png").stat().st_size > 0
    # the plots again from learners.json alone (and none of table's, which has no record here)
    for png in ("learners_profile.png", "learners_runs.png"):
        (out / png).unlink()
    again = subprocess.run([sys.executable, str(SCRIPT), "replot", "--table", "learners", "--out", str(out)],
                           capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert again.returncode == 0, again.stderr[-3000:]
    assert (out / "learners_profile.png").stat().st_size > 0 and (out / "learners_runs.png").stat().st_size > 0
    missing = subprocess.run([sys.executable, str(SCRIPT), "replot", "--out", str(out)], capture_output=True,
                             text=True, cwd=ROOT, timeout=300)
    assert missing.returncode != 0 and "no " in missing.stderr and "generalist.json" in missing.stderr
    # validated and shipped as one variant's runs: a record of their own, the campaign's tuning in the metadata
    common = ["--out", str(out), "--runs", str(campaign_store), "--variant", "tiny_final"]
    validate = subprocess.run([sys.executable, str(SCRIPT), "validate", *common, "--episodes", "1", "--workers", "1"],
                              capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert validate.returncode == 0, validate.stderr[-3000:]
    checked = json.loads((out / "tiny_final_validation.json").read_text())
    assert [r["seed"] for r in checked["runs"]] == [0, 1] and not (out / "generalist_validation.json").exists()
    shipped = tmp_path / "models" / "tiny"
    done = subprocess.run([sys.executable, str(SCRIPT), "ship", *common, "--to", str(shipped)], capture_output=True,
                          text=True, cwd=ROOT, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    meta = json.loads((shipped / "metadata.json").read_text())["generalist"]
    assert meta["budget"]["hyperparameter_tuning"].startswith("the learners' campaign")
    assert meta["validation"]["file"].endswith("tiny_final_validation.json")
    assert meta["chosen_seed"] == checked["runs"][validation.median_run(checked["runs"])]["seed"]
