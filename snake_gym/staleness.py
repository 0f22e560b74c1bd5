"""Which committed results were made under other code than HEAD's (``scripts/stale_results.py``; the order in
which to make them again is on docs/maintaining.md).

Every results file the project commits records the commit it was made at (:func:`snake_gym.provenance.commit`,
with ``-dirty`` when the checkout had uncommitted changes): ``commit`` in an evaluation's ``summary.json``, in
``fixed_offsets.json`` (and each re-tuned task's ``tuned_by``), in each of ``fixed_selection.json``'s
``made_by`` entries, in a model's ``metadata.json``, in the tables over runs.  A few older files record none
(``docs/evaluation/full/summary.json``, the sweep's ``summary.json``, the figures); for those the commit that
last changed the file in git stands in, an upper bound of the code they were made with, and the report says so.

A result is judged against HEAD twice, with ``git diff --quiet <commit> HEAD -- <paths>``:

- **physics-stale**: a file of :data:`PHYSICS_PATHS` differs, the code that decides what an episode of given
  actions gives (simulator, robot, pole, world, placement, hold, hand, sensor faults, gait, kinematics, the
  filter, the control loop and the controllers' laws, the environments: reward, success, contexts, tasks).
  Its numbers may no longer be what the code gives.
- **code-changed**: only other files of :data:`CODE_PATHS` (``snake_gym/``, ``baselines/``) differ: the
  scripts' library, training, evaluation or reporting code changed, the physics did not.  Its numbers are
  most likely still what the code gives, but were not remade to show it.

A recorded commit that is not in this repository's history (a shallow clone, a rewritten branch, "unknown") is
reported as ``unknown``, never an error; so is a file without a recorded commit whose last change in a shallow
clone is the clone's cut.

    >>> from snake_gym.staleness import committed_results, report  # doctest: +SKIP
    >>> print(report(committed_results()))  # doctest: +SKIP
"""

from __future__ import annotations

import fnmatch
import json
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: The sources that decide what an episode gives for given actions and seed: a change here can change any
#: committed number (and bumps the task ids' versions, docs/maintaining.md).
PHYSICS_PATHS = (
    "snake_gym/_fast.py", "snake_gym/gait.py", "snake_gym/kinematics.py", "snake_gym/robot.py",
    "snake_gym/pole.py", "snake_gym/world.py", "snake_gym/placement.py", "snake_gym/hold.py", "snake_gym/hand.py",
    "snake_gym/sim.py", "snake_gym/truth.py", "snake_gym/physics_warnings.py", "snake_gym/sensor_faults.py",
    "snake_gym/control_loop.py", "snake_gym/controllers.py", "snake_gym/setups.py",
    "snake_gym/estimation/ekf.py", "snake_gym/estimation/fit.py", "snake_gym/estimation/monitor.py",
    "snake_gym/envs",
)
#: All the code a result can depend on: the package and the baselines (their tuned files included).
CODE_PATHS = ("snake_gym", "baselines")
#: The committed results, as :mod:`fnmatch` patterns of tracked paths (``*`` crosses folders): every JSON
#: record and the figures.
RESULT_PATTERNS = ("baselines/*.json", "docs/evaluation/*.json", "docs/sweeps/*.json", "models/*/metadata.json",
                   "snake_gym/envs/data/*.json", "docs/figures/*.png")
#: Subtrees of a record whose commits are not the ones it was made at (``verified_on``: a later rerun that
#: reproduced it).
IGNORED_KEYS = ("verified_on",)


@dataclass(frozen=True)
class MadeAt:
    """One commit a result was made at, as judged against HEAD.

    Attributes:
        commit: the recorded commit (without ``-dirty``).
        dirty: the record said ``-dirty``: uncommitted changes were in the checkout too.
        source: ``"recorded"`` (the file's own ``commit`` field) or ``"git log"`` (the file records none: the
            commit that last changed it).
        status: ``"current"``, ``"code-changed"``, ``"physics-stale"`` or ``"unknown"`` (not in the history).
        physics: the physics files changed since (at most a few, for the report).
    """

    commit: str
    dirty: bool
    source: str
    status: str
    physics: tuple[str, ...] = ()


@dataclass(frozen=True)
class Result:
    """A committed results file and the commits it was made at (more than one where parts were remade)."""

    path: str
    made_at: tuple[MadeAt, ...] = field(default_factory=tuple)

    @property
    def status(self) -> str:
        """The worst of its commits': ``physics-stale`` > ``unknown`` > ``code-changed`` > ``current``."""
        order = ("current", "code-changed", "unknown", "physics-stale")
        return max((m.status for m in self.made_at), key=order.index, default="unknown")


def _git(root: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(["git", *args], cwd=root, capture_output=True, text=True)


def recorded_commits(record, _key: str = "") -> list[str]:
    """Every ``commit`` value in a JSON record at any depth, in order, once each (``verified_on`` left out)."""
    found: list[str] = []
    if isinstance(record, dict):
        for key, value in record.items():
            if key in IGNORED_KEYS:
                continue
            if key == "commit" and isinstance(value, str):
                found.append(value)
            else:
                found += recorded_commits(value, key)
    elif isinstance(record, list):
        for value in record:
            found += recorded_commits(value)
    return list(dict.fromkeys(found))


def judge(commit: str, root: Path = ROOT, head: str = "HEAD", source: str = "recorded",
          itself: str | None = None) -> MadeAt:
    """How the code at ``commit`` (``-dirty`` allowed) differs from ``head``'s: physics, other code, none.
    ``itself``, a result that lies among the code (``wrap_windows.json``, ``fixed_offsets.json``), is left
    out of the comparison: it changes when it is remade."""
    exclude = (f":(exclude){itself}",) if itself else ()
    bare = commit.removesuffix("-dirty")
    dirty = commit.endswith("-dirty")
    if _git(root, "cat-file", "-e", f"{bare}^{{commit}}").returncode != 0:
        return MadeAt(bare, dirty, source, "unknown")
    physics = _git(root, "diff", "--name-only", bare, head, "--", *PHYSICS_PATHS, *exclude)
    if physics.returncode != 0:
        return MadeAt(bare, dirty, source, "unknown")
    changed = tuple(physics.stdout.split())
    if changed:
        return MadeAt(bare, dirty, source, "physics-stale", changed)
    code = _git(root, "diff", "--quiet", bare, head, "--", *CODE_PATHS, *exclude).returncode
    return MadeAt(bare, dirty, source, {0: "current", 1: "code-changed"}.get(code, "unknown"))


def committed_results(root: Path = ROOT, head: str = "HEAD") -> list[Result]:
    """Every committed results file (:data:`RESULT_PATTERNS`, as tracked at ``head``) and where it stands."""
    listed = _git(root, "ls-tree", "-r", "--name-only", head)
    if listed.returncode != 0:
        return []
    paths = [p for p in listed.stdout.splitlines() if any(fnmatch.fnmatchcase(p, pat) for pat in RESULT_PATTERNS)]
    judged: dict[tuple, MadeAt] = {}

    def judged_once(c: str, source: str, path: str) -> MadeAt:
        key = (c, source, path if path.startswith(CODE_PATHS) else None)
        if key not in judged:
            judged[key] = judge(c, root, head, source, itself=key[2])
        return judged[key]

    results = []
    for path in paths:
        commits: list[str] = []
        if path.endswith(".json"):
            text = _git(root, "show", f"{head}:{path}").stdout
            try:
                commits = recorded_commits(json.loads(text))
            except ValueError:
                commits = []
        if commits:
            made = tuple(judged_once(c, "recorded", path) for c in commits)
        else:
            last = _git(root, "log", "-1", "--format=%H %P", head, "--", path).stdout.split()
            if len(last) == 1 and _git(root, "rev-parse", "--is-shallow-repository").stdout.strip() == "true":
                made = (MadeAt(last[0], False, "git log", "unknown"),)  # a shallow clone's cut, not its change
            else:
                made = (judged_once(last[0], "git log", path),) if last else ()
        results.append(Result(path, made))
    return results


def report(results: list[Result], head_label: str = "HEAD") -> str:
    """The results as text: one line each with its status, commits and the physics files changed since."""
    lines = []
    for r in results:
        parts = []
        for m in r.made_at:
            note = (" dirty" if m.dirty else "") + (" (no commit recorded: last changed at)" if m.source == "git log" else "")
            files = f": {', '.join(m.physics[:3])}{' ...' if len(m.physics) > 3 else ''}" if m.physics else ""
            parts.append(f"{m.commit[:10]}{note} {m.status}{files}")
        lines.append(f"{r.status:14s} {r.path}  [{'; '.join(parts) or 'no commit'}]")
    counts = {s: sum(r.status == s for r in results) for s in ("physics-stale", "code-changed", "unknown", "current")}
    lines.append(f"{len(results)} committed results against {head_label}: "
                 + ", ".join(f"{n} {s}" for s, n in counts.items()))
    return "\n".join(lines)
