"""The generalist's table over training runs (scripts/generalist.py) and the family's single fixed rho."""

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

import snake_gym
from baselines import family_fixed_offsets, fixed_selection, resolve_baseline
from snake_gym.sweep import run_sweep, training_trials

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("generalist", ROOT / "scripts" / "generalist.py")
generalist = importlib.util.module_from_spec(spec)
spec.loader.exec_module(generalist)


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
    assert repr(resolve_baseline("fixed rho (family)")) == repr(chosen)


def test_the_median_run_is_the_middle_score_with_ties_broken_by_the_normalised_return():
    assert generalist.median_run([0.2, 0.9, 0.5], [0, 0, 0]) == 2
    assert generalist.median_run([0.5, 0.5, 0.5], [3.0, 1.0, 2.0]) == 2
    assert generalist.median_run([0.4, 0.1, 0.3, 0.2], [0, 0, 0, 0]) == 3  # the lower median of four
    assert generalist.median_run([0.7], [0.0]) == 0


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    """Two tiny training runs of the family, through the sweep's store."""
    out = tmp_path_factory.mktemp("family_sweep")
    trials = training_trials(["ppo"], [snake_gym.FAMILY_ID], [0, 1], steps=64, eval_episodes=1, n_envs=1,
                             eval_freq=10 ** 6)
    run_sweep(trials, out, backend="serial", progress=False)
    return out


def test_the_table_covers_every_run_and_baseline_resumes_and_ships_the_median_run(sweep, tmp_path, capsys):
    record = fixed_selection()
    small = {"family": {"runs": record["family"]["runs"][:1]},
             "per_task": {k: {"runs": v["runs"][:1]} for k, v in record["per_task"].items()}}
    selection = tmp_path / "selection.json"
    selection.write_text(json.dumps(small))
    out = tmp_path / "docs"
    argv = ["table", "--runs", str(sweep), "--out", str(out), "--selection", str(selection), "--seeds", "1",
            "--variant-seeds", "1", "--split-seeds", "1", "--other-seeds", "0", "--contexts", "PoleClimb",
            "PoleHeld", "--splits", "test_interpolation", "--workers", "1"]
    generalist.main(argv)
    first = json.loads((out / "generalist.json").read_text())
    columns = first["columns"]
    assert columns == ["PoleClimb", "PoleHeld", "PoleClimb x2", "PoleHeld x2", "PoleClimb (physics step 1.25 ms)",
                       "PoleHeld (physics step 1.25 ms)", "PoleClimb (domain randomisation)",
                       "PoleHeld (domain randomisation)", "test_interpolation"]
    assert first["runs"] == {generalist.GENERALIST: 2, generalist.FAMILY_NAME: 1, generalist.PER_TASK_NAME: 1}
    assert [r["seed"] for r in first["training_runs"]] == [0, 1]
    learned = np.array(first["success"][generalist.GENERALIST])
    per_task = np.array(first["success"][generalist.PER_TASK_NAME], dtype=float)
    assert learned.shape == (2, len(columns)) and np.all((learned == 0) | (learned == 1))
    # The per-task rho is told its task: entries on its contexts' columns, none on the family's split.
    assert np.isnan(per_task[0, -1]) and not np.isnan(per_task[0, :-1]).any()
    text = (out / "generalist.md").read_text()
    for line in ("## The targets of issue 24, as measured", "P(improvement) over the best single fixed rho",
                 "at twice the duration", "on PoleHeld, peak force felt"):
        assert line in text
    assert (out / "generalist_profile.png").stat().st_size > 0 and (out / "generalist_runs.png").stat().st_size > 0
    capsys.readouterr()

    generalist.main(argv)  # again: every episode comes from the journals, and the figures are the same
    said = capsys.readouterr().out
    assert "(0 from the journal" not in said and "from the journal" in said
    again = json.loads((out / "generalist.json").read_text())
    for key in ("success", "mean_return", "per_context", "summary"):
        assert json.dumps(again[key], sort_keys=True) == json.dumps(first[key], sort_keys=True)

    shipped = tmp_path / "models" / "family_ppo"
    generalist.main(["ship", "--runs", str(sweep), "--out", str(out), "--to", str(shipped)])
    with pytest.raises(SystemExit, match="a seed twice"):  # two folders may join, never with one seed twice
        generalist.main(["ship", "--runs", str(sweep), str(sweep), "--out", str(out), "--to", str(shipped)])
    meta = json.loads((shipped / "metadata.json").read_text())["generalist"]
    named = [j for j, c in enumerate(columns) if first["groups"][c] == "named"]
    scores = [float(np.mean(learned[i, named])) for i in range(2)]
    ties = [float(np.mean(row)) for row in first["normalised_return_named"][generalist.GENERALIST]]
    chosen = [0, 1][generalist.median_run(scores, ties)]
    assert meta["chosen_seed"] == chosen and [r["seed"] for r in meta["runs"]] == [0, 1]
    trial = first["training_runs"][chosen]["trial"]
    assert (shipped / "model.zip").read_bytes() == (sweep / "models" / trial / "model.zip").read_bytes()


def test_held_out_scores_every_run_and_baseline_on_the_pipe_tasks(sweep, tmp_path):
    record = fixed_selection()
    selection = tmp_path / "selection.json"
    selection.write_text(json.dumps({"family": {"runs": record["family"]["runs"][:2]}}))
    out = tmp_path / "docs"
    generalist.main(["held-out", "--runs", str(sweep), "--out", str(out), "--selection", str(selection),
                     "--seeds", "1", "--contexts", "PipeClimb", "--workers", "1"])
    rows = json.loads((out / "generalist_held_out.json").read_text())["rows"]
    winners = {p for p in rows if p.startswith(generalist.FAMILY_NAME)}
    assert {"family PPO seed 0", "family PPO seed 1", "best fixed rho (per task grid)"} <= set(rows)
    assert 1 <= len(winners) <= 2 and all(set(cells) == {"PipeClimb"} for cells in rows.values())
    assert all(cell["success"] in (0.0, 1.0) for cells in rows.values() for cell in cells.values())
    assert "| policy | PipeClimb |" in (out / "generalist_held_out.md").read_text()
    assert generalist.HELD_OUT_CONTEXTS == ["PipeClimb", "PipeTransition", "PipeWidening"]
    assert not set(generalist.HELD_OUT_CONTEXTS) & set(generalist.POLE_CONTEXTS)


def test_the_table_refuses_a_folder_without_runs(tmp_path):
    with pytest.raises(SystemExit, match="no finished training trial"):
        generalist.main(["table", "--runs", str(tmp_path), "--out", str(tmp_path / "docs")])


def _made_up_record(learned_held=1.0, learned_force=5.0, x2=0.9, p=(0.8, 0.6, 0.9)):
    """A record over PoleClimb and PoleHeld and one test split, as table() makes it, with chosen figures."""
    g, fam, per = generalist.GENERALIST, generalist.FAMILY_NAME, generalist.PER_TASK_NAME
    triple = lambda v, w=0.05: [v, max(v - w, 0.0), min(v + w, 1.0)]  # noqa: E731
    per_context = {g: {"PoleClimb": triple(1.0), "PoleHeld": triple(learned_held)},
                   fam: {"PoleClimb": triple(1.0), "PoleHeld": triple(0.9)},
                   per: {"PoleClimb": triple(1.0, 0.0), "PoleHeld": triple(1.0, 0.02)}}
    summary = {g: {"named": {"mean": triple(0.9)}, "named x2": {"mean": triple(x2)},
                   "test_interpolation": {"mean": triple(0.8)}, "train": {"mean": triple(0.85)},
                   "improvement": {f"{fam}, named": list(p)}},
               fam: {"test_interpolation": {"mean": triple(0.7)}}}
    return {"per_context": per_context, "summary": summary,
            "peak_hold_force_n_poleheld": {g: [learned_force] * 2, per: [10.0] * 3},
            "training_runs": [{"steps": 1000, "wall_s": 100.0}, {"steps": 1000, "wall_s": 200.0}]}


def test_the_targets_are_met_or_missed_as_their_numbers_say():
    import argparse

    args = argparse.Namespace(contexts=["PoleClimb", "PoleHeld"], splits=["test_interpolation"], seeds=1,
                              variant_seeds=1, split_seeds=1)
    cols = generalist.columns(args)
    good = _made_up_record()
    generalist.targets(good, cols, None, None, None)
    assert all(good["targets"].values()), good["targets"]

    def missed(record):
        generalist.targets(record, cols, None, None, None)
        return sorted(k for k, v in record["targets"].items() if not v)

    # Below the family rho and the per-task rho on PoleHeld: gentler, but not at equal success.
    assert missed(_made_up_record(learned_held=0.5)) == sorted(
        k for k in good["targets"] if k.startswith(("success at least the best single", "within (or above)",
                                                     "on PoleHeld")))
    assert missed(_made_up_record(p=(0.8, 0.45, 0.9))) == [k for k in good["targets"] if k.startswith("P(improvement)")]
    assert missed(_made_up_record(x2=0.8)) == [k for k in good["targets"] if k.startswith("at twice the duration")]
    assert missed(_made_up_record(learned_force=7.5)) == [k for k in good["targets"] if k.startswith("on PoleHeld")]
