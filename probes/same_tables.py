"""The tables over runs under two versions of the code: the same numbers, shown without rerunning 3700 s of
episodes (issue 34: the comparison moved from the scripts into :mod:`snake_gym.comparison`).

    python probes/same_tables.py fake ROOT OUT         # ROOT's scripts on made-up episodes, into OUT
    python probes/same_tables.py compare OUT_A OUT_B   # two such folders, file by file
    python probes/same_tables.py from-record ROOT      # ROOT's scripts fed the committed records' matrices

``fake`` runs a checkout's ``scripts/generalist.py`` (``table``, ``held-out``, ``ship``, ``replot``) and
``scripts/fixed_baselines.py`` (``table``, ``replot``) at their default sizes on episodes made up from
``(policy, task, seed)`` (a cell's success probability and each episode's return from a hash: no physics),
on a made-up sweep of five training runs, and ``replot`` on the committed records.  Every derived number
goes through the checkout's own code: the matrices, the bootstrap intervals, the per-context nested
intervals, the targets, the plots, the shipped run.  The checkout of 744c9fe called the generalist
``learned: family PPO``; its scripts are run under today's name (``learned: family_ppo``) so that the files
can be compared byte for byte.  ``compare`` then says of each file whether its bytes are the same, or else
its JSON or Markdown less the provenance (commit, date, wall time, the BLAS libraries' load order).

``from-record`` feeds a checkout's ``table`` commands the committed ``docs/evaluation/generalist.json`` and
``fixed_baselines.json`` matrices as episodes (one a cell, scoring the cell's value), so that its matrices are
the committed ones, and compares its normalised return and its aggregates with their intervals with the
committed JSON's (the per-context intervals need each run's episodes: left out).  Run for 744c9fe
(``git archive 744c9fe | tar -x -C /tmp/old``); ``tests/test_comparison.py`` makes the same check of the
library of today.
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import math
import re
import sys
import types
from pathlib import Path

#: The name the generalist has today, and the one 744c9fe's generalist.py gave it.
GENERALIST, OLD_GENERALIST = "learned: family_ppo", "learned: family PPO"


def _checkout(root: Path):
    """Import ``root``'s snake_gym (before any other), and a loader of its scripts."""
    sys.path.insert(0, str(root))
    import snake_gym

    if not Path(snake_gym.__file__).resolve().is_relative_to(root.resolve()):
        raise SystemExit(f"snake_gym came from {snake_gym.__file__}, not {root}: run with PYTHONPATH={root}")

    def script(name):
        spec = importlib.util.spec_from_file_location(name, root / "scripts" / f"{name}.py")
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        if getattr(module, "GENERALIST", GENERALIST) == OLD_GENERALIST:
            module.GENERALIST = GENERALIST
        return module

    return snake_gym, script


def _u(*parts) -> float:
    return int.from_bytes(hashlib.sha256("|".join(map(str, parts)).encode()).digest()[:8], "little") / 2 ** 64


def fake(root: Path, out: Path) -> None:
    snake_gym, script = _checkout(root)
    import snake_gym.evaluation as ev

    def made_up(policies, tasks, seeds, **_):
        return [ev.EpisodeResult(name, t.name, types.SimpleNamespace(
                    success=_u(name, t.name, s, "s") < _u(name, t.name),
                    episode_return=round(400 * _u(name, t.name, s, "r") - 100, 6),
                    peak_hold_force_n=20 * _u(name, t.name, s, "f")))
                for name in policies for t in tasks for s in seeds]

    ev.evaluate = made_up  # before the scripts import it
    sweep = out / "sweep"
    for seed in range(5):
        tid = f"ppo_PoleFamily_seed{seed}_{seed:08x}"
        (sweep / "trials").mkdir(parents=True, exist_ok=True)
        (sweep / "models" / tid).mkdir(parents=True, exist_ok=True)
        (sweep / "models" / tid / "model.zip").write_bytes(f"model {seed}".encode())
        (sweep / "models" / tid / "metadata.json").write_text(json.dumps({"env_id": snake_gym.FAMILY_ID}))
        (sweep / "trials" / f"{tid}.json").write_text(json.dumps({
            "id": tid, "config": {"kind": "train", "env_id": snake_gym.FAMILY_ID, "seed": seed}, "status": "done",
            "training": {"steps": 251904, "wall_s": 500.0 + seed, "commit": "abc"}}))
    (sweep / "trials" / "grid_x.json").write_text(json.dumps({"config": {"kind": "grid"}, "status": "done"}))
    committed = root / "docs" / "evaluation"
    (out / "c").mkdir(parents=True, exist_ok=True)
    for name in ("generalist.json", "fixed_baselines.json"):
        (out / "c" / name).write_text((committed / name).read_text().replace(f'"{OLD_GENERALIST}"', f'"{GENERALIST}"'))
    sys.argv = ["generalist.py", "table"]
    g = script("generalist")
    runs = ["--runs", str(sweep), "--out", str(out / "g")]
    g.main(["table", *runs, "--workers", "1", "--models", str(root / "models")])
    g.main(["held-out", *runs, "--workers", "1"])
    g.main(["ship", *runs, "--to", str(out / "ship")])
    g.main(["replot", "--out", str(out / "c")])
    sys.argv = ["fixed_baselines.py", "table"]
    f = script("fixed_baselines")
    f.main(["table", "--out", str(out / "f"), "--workers", "1", "--models", str(root / "models")])
    f.main(["replot", "--out", str(out / "c")])


def _without_provenance(x):
    if isinstance(x, dict):
        return {k: _without_provenance(v) for k, v in x.items() if k not in ("commit", "date", "wall_s", "stack")}
    return [_without_provenance(v) for v in x] if isinstance(x, list) else x


def _markdown_without_provenance(text: str) -> str:
    text = re.sub(r"at (commit )?([0-9a-f]{12}|unknown)", "at X", text)
    text = re.sub(r"\(?\d+ s[,)]", "N s", re.sub(r"on \d{4}-\d\d-\d\d", "on DATE", text))
    return re.sub(r"; BLAS: .*$", "; BLAS", text, flags=re.M)


def compare(a: Path, b: Path) -> bool:
    files = lambda root: {p.relative_to(root) for p in root.rglob("*")  # noqa: E731
                          if p.is_file() and not {"sweep", ".journal"} & set(p.relative_to(root).parts)}
    ok = files(a) == files(b)
    for name in sorted(files(a) & files(b)):
        x, y = (a / name).read_bytes(), (b / name).read_bytes()
        if x == y:
            verdict = "the same bytes"
        elif name.suffix == ".json":
            jx, jy = json.loads(x), json.loads(y)
            for j in (jx, jy):
                j.get("generalist", {}).get("evaluation", {}).pop("commit", None)  # a shipped model's
            same = json.dumps(_without_provenance(jx)) == json.dumps(_without_provenance(jy))  # and the keys' order
            verdict = "the same JSON less provenance" if same else "DIFFERENT"
            ok &= same
        elif name.suffix == ".md":
            same = _markdown_without_provenance(x.decode()) == _markdown_without_provenance(y.decode())
            verdict = "the same Markdown less provenance" if same else "DIFFERENT"
            ok &= same
        else:
            verdict, ok = "DIFFERENT", False
        print(f"{name}: {verdict}")
    print("every file the same" if ok else "DIFFERENCES (or files on one side only)")
    return ok


def _as_episodes(record: dict):
    """``(episodes, rows)``: one episode per cell of the record's matrices, scoring the cell's values."""
    episodes, rows = {}, {}
    force = record.get("peak_hold_force_n_poleheld", {})
    for row, m in record["success"].items():
        rows[row] = [lambda name, named, p=f"{row}#{i}": p for i in range(len(m))]
        for i, run in enumerate(m):
            for j, name in enumerate(record["columns"]):
                if run[j] is not None and not math.isnan(run[j]):
                    peak = force[row][i] if name == "PoleHeld" and row in force else 0.0
                    episodes[(f"{row}#{i}", name)] = [types.SimpleNamespace(
                        success=run[j], episode_return=record["mean_return"][row][i][j], peak_hold_force_n=peak)]
    return episodes, rows


def _seeds(record: dict, column: str) -> str:
    first, last = record["seeds"][column]
    return str(last - first + 1)


def from_record(root: Path) -> bool:
    snake_gym, script = _checkout(root)
    import snake_gym.evaluation as ev
    from baselines.selection import point_key, point_name

    same = lambda a, b: json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)  # noqa: E731
    out = Path("outputs/same_tables/from_record")
    out.mkdir(parents=True, exist_ok=True)
    committed = json.loads((root / "docs" / "evaluation" / "generalist.json").read_text()
                           .replace(f'"{OLD_GENERALIST}"', f'"{GENERALIST}"'))
    episodes, rows = _as_episodes(committed)
    g = script("generalist")
    if not hasattr(g, "evaluate_all"):
        raise SystemExit("from-record replaces 744c9fe's scripts' steps; tests/test_comparison.py makes the "
                         "same check of today's snake_gym.comparison")
    g.evaluate_all = lambda args, cols, runs: (episodes, rows)
    g.training_runs = lambda folders: [{"seed": r["seed"], "trial": r["trial"], "model": out / "none",
                                        "training": r} for r in committed["training_runs"]]
    g.plots = lambda record, where: None
    g.main(["table", "--out", str(out), "--seeds", _seeds(committed, "PoleClimb"), "--variant-seeds",
            _seeds(committed, "PoleClimb x2"), "--split-seeds", _seeds(committed, "train"), "--other-seeds",
            str(committed["other_seeds"]), "--bootstrap-seed", str(committed["bootstrap_seed"])])
    made = json.loads((out / "generalist.json").read_text())
    ok = same(made["success"], committed["success"]) and same(made["mean_return"], committed["mean_return"])
    results = {"generalist: matrices": ok}
    for key in ("normalised_return_named", "summary"):
        results[f"generalist: {key}"] = same(made[key], committed[key])
    committed = json.loads((root / "docs" / "evaluation" / "fixed_baselines.json").read_text())
    cells, _ = _as_episodes(committed)
    selection = json.loads((root / "baselines" / "fixed_selection.json").read_text())
    episodes = {}  # under the names the table evaluates its policies by
    for i, run in enumerate(selection["family"]["runs"]):
        episodes |= {(point_name(point_key(run["winner"])), c): v for (p, c), v in cells.items()
                     if p == f"fixed rho (family)#{i}"}
    for env_id, entry in selection["per_task"].items():
        context = snake_gym.task_name(env_id)
        for i, run in enumerate(entry["runs"]):
            episodes |= {(f"{context}|{point_name(point_key(run['winner']))}", c): v for (p, c), v in cells.items()
                         if p == f"fixed rho (per task)#{i}" and c in (context, f"{context} x2")}
    episodes |= {(p.rsplit("#", 1)[0], c): v for (p, c), v in cells.items() if not p.startswith("fixed rho")}
    models = out / "models"
    for name in committed["runs"]:
        if name.startswith("learned: "):
            (models / name.removeprefix("learned: ")).mkdir(parents=True, exist_ok=True)
            (models / name.removeprefix("learned: ") / "metadata.json").write_text("{}")
    fake_evaluate = lambda policies, tasks, seeds, **_: [  # noqa: E731
        ev.EpisodeResult(p, t.name, r) for p in policies for t in tasks for r in episodes.get((p, t.name), [])]
    f = script("fixed_baselines")
    f.evaluate = fake_evaluate
    f.main(["table", "--out", str(out), "--seeds", _seeds(committed, "PoleClimb"), "--test-seeds",
            _seeds(committed, "test_interpolation"), "--models", str(models), "--bootstrap-seed",
            str(committed["bootstrap_seed"])])
    made = json.loads((out / "fixed_baselines.json").read_text())
    results["fixed baselines: matrices"] = (same(made["success"], committed["success"])
                                            and same(made["mean_return"], committed["mean_return"]))
    for key in ("normalised_return_named", "summary"):
        results[f"fixed baselines: {key}"] = same(made[key], committed[key])
    for what, equal in results.items():
        print(f"{what}: {'equal to the committed record' if equal else 'DIFFERENT'}")
    return all(results.values())


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) == 3 and argv[0] == "fake":
        fake(Path(argv[1]), Path(argv[2]))
        return 0
    if len(argv) == 3 and argv[0] == "compare":
        return 0 if compare(Path(argv[1]), Path(argv[2])) else 1
    if len(argv) == 2 and argv[0] == "from-record":
        return 0 if from_record(Path(argv[1])) else 1
    print(__doc__.split("\n\n")[1], file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
