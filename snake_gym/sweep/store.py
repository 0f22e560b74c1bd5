"""The output folder's record of finished trials: a sweep resumes from it (and, for resumable trials, the
work folders of those under way, ``partial/``).

Several processes on one machine may share a store, each running trials the others do not: a process
*claims* a trial before it runs it (:meth:`TrialStore.claim`: an advisory ``flock`` on the trial's
``partial/<id>/.claim.lock``, held while it runs and let go by the system if the process dies), and chooses
among the trials no live process holds (:meth:`TrialStore.held`) under the store's own lock
(:meth:`TrialStore.choosing`), so that two never take the same one.  The claim also writes the trial's
configuration to ``partial/<id>/claim.json``, kept (and committed) with the trial's checkpoints until the
trial is done: a trial asked for by what is under way (a tuning's next trial) can be known, and a claim whose
process is gone is a trial to resume.  The locks are of this machine only (``flock``; not a network file
system's); the lock files are not committed (``.gitignore``).
"""

from __future__ import annotations

import contextlib
import dataclasses
import fcntl
import json
import os
import shutil
import socket
import time
from collections.abc import Iterator
from pathlib import Path

from snake_gym.atomic_files import write_bytes, write_text


def _record_to_json(record) -> dict:
    d = dataclasses.asdict(record)
    d.pop("trace", None)
    return d


def _record_from_json(d: dict):
    from snake_gym.evaluation import EpisodeRecord

    return EpisodeRecord(**d)


class TrialHeld(RuntimeError):
    """A trial another live process has claimed (:meth:`TrialStore.claim`)."""


def _lock(fd: int, tries: int = 20, wait_s: float = 0.05) -> bool:
    """Take an exclusive ``flock`` on ``fd`` without blocking, trying again for about a second: a probe of
    :meth:`TrialStore.held` holds it for an instant, a claim for as long as its trial runs.  Whether it was
    taken."""
    for k in range(tries):
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return True
        except BlockingIOError:
            if k + 1 < tries:
                time.sleep(wait_s)
    return False


# ---------------------------------------------------------------------------------------------- the store
class TrialStore:
    """The output folder's record of finished trials (``trials/<id>.json``, ``models/<id>/``; module docstring)."""

    def __init__(self, out):
        self.out = Path(out)
        self.trials_dir, self.models_dir = self.out / "trials", self.out / "models"
        #: Resumable trials under way: ``partial/<id>/`` (:func:`~snake_gym.sweep.trials.run_trial`'s workdir).
        self.partial_dir = self.out / "partial"

    def workdir(self, tid: str) -> Path:
        """Where trial ``tid`` trains resumably until it is done: ``partial/<tid>``."""
        return self.partial_dir / tid

    def discard_partial(self, tid: str) -> None:
        """Remove trial ``tid``'s work folder (once its entry is saved: its result is then the entry's)."""
        shutil.rmtree(self.workdir(tid), ignore_errors=True)

    def partial(self) -> dict[str, dict]:
        """The resumable trials under way: ``{id: {"steps", "wall_s", "code"}}``, the newest whole checkpoint's
        steps, the training time up to it and the code digest that wrote it (0, 0.0 and None for a folder
        without one yet; ``"unknown"`` for a checkpoint of code that kept no digest)."""
        import re

        out = {}
        for folder in sorted(p for p in self.partial_dir.glob("*") if p.is_dir()):
            found = {"steps": 0, "wall_s": 0.0, "code": None}
            for f in (folder / "run" / "checkpoints").glob("rl_model_run_*_steps.json"):
                m = re.fullmatch(r"rl_model_run_(\d+)_steps\.json", f.name)
                if m and int(m.group(1)) > found["steps"] and f.with_name(f"rl_model_{m.group(1)}_steps.zip").is_file():
                    try:
                        state = json.loads(f.read_text())
                        found = {"steps": int(m.group(1)), "wall_s": float(state["wall_s"]),
                                 "code": (state.get("segments") or [{"code": "unknown"}])[-1]["code"]}
                    except (OSError, ValueError, KeyError, TypeError):
                        continue
            out[folder.name] = found
        return out

    @contextlib.contextmanager
    def choosing(self) -> Iterator[None]:
        """Hold the store's lock (``.choosing.lock``, blocking) while a process chooses a trial and claims it:
        the choice of one process then sees the claims of every other."""
        self.out.mkdir(parents=True, exist_ok=True)
        with open(self.out / ".choosing.lock", "a") as f:
            fcntl.flock(f, fcntl.LOCK_EX)
            try:
                yield
            finally:
                fcntl.flock(f, fcntl.LOCK_UN)

    @contextlib.contextmanager
    def claim(self, tid: str, config: dict) -> Iterator[Path]:
        """Claim trial ``tid`` for this process while the block runs (yields its work folder): an exclusive
        ``flock`` on ``partial/<tid>/.claim.lock``, and its configuration in ``partial/<tid>/claim.json``
        (with the host, the process and the time; left in place when the block ends, as the record of a claim
        until the trial's folder is discarded once it is done).

        Raises:
            TrialHeld: another live process holds the trial.
        """
        folder = self.workdir(tid)
        folder.mkdir(parents=True, exist_ok=True)
        f = open(folder / ".claim.lock", "a")
        try:
            if not _lock(f.fileno()):
                raise TrialHeld(f"trial {tid} is held by another process")
            write_text(folder / "claim.json", json.dumps(
                {"id": tid, "config": config, "host": socket.gethostname(), "pid": os.getpid(),
                 "claimed": time.strftime("%Y-%m-%dT%H:%M:%S%z")}, indent=1, default=str) + "\n")
            yield folder
        finally:
            f.close()  # lets the lock go

    def held(self, tid: str) -> bool:
        """Whether a live process (this one included) holds trial ``tid``'s claim now."""
        try:
            fd = os.open(self.workdir(tid) / ".claim.lock", os.O_RDONLY)
        except FileNotFoundError:
            return False
        try:
            return not _lock(fd, tries=4, wait_s=0.025)  # a held claim: 0.1 s to tell
        finally:
            os.close(fd)  # closing also lets go a lock just taken

    def claims(self) -> dict[str, dict]:
        """The claims on record, ``{id: claim}`` in the order they were made (``claim.json`` of every work
        folder, held or not; its ``config`` is the trial's); a file that is not a whole claim of its folder's
        trial is left out."""
        out = []
        for f in self.partial_dir.glob("*/claim.json"):
            try:
                c = json.loads(f.read_text())
            except (OSError, ValueError):
                continue
            if (isinstance(c, dict) and c.get("id") == f.parent.name and isinstance(c.get("claimed"), str)
                    and isinstance(c.get("config"), dict)):
                out.append(c)
        return {c["id"]: c for c in sorted(out, key=lambda c: (c["claimed"], c["id"]))}

    def path(self, tid: str) -> Path:
        """The entry file of trial ``tid``: ``trials/<tid>.json``."""
        return self.trials_dir / f"{tid}.json"

    def load(self, tid: str) -> dict | None:
        """The stored entry of trial ``tid``, or None (also for a file that is not a whole entry)."""
        try:
            return json.loads(self.path(tid).read_text())
        except (OSError, ValueError):
            return None

    def entries(self) -> dict[str, dict]:
        """Every stored entry, ``{trial id: entry}`` in the order of the ids (a file that is not a whole entry
        is left out)."""
        ids = sorted(p.stem for p in self.trials_dir.glob("*.json"))
        return {tid: entry for tid in ids if (entry := self.load(tid)) is not None}

    def save(self, tid: str, config: dict, status: str, attempts: int, errors: list, result: dict | None) -> dict:
        """Write a trial's entry: its model files first, its ``.json`` last (the mark that it finished)."""
        entry = {"id": tid, "config": config, "status": status, "attempts": attempts, "errors": errors,
                 "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
        if result is not None:
            files = result.get("files") or {}
            if files:
                folder = self.models_dir / tid
                folder.mkdir(parents=True, exist_ok=True)
                for name, data in files.items():
                    write_bytes(folder / name, data)
            entry.update(host=result["host"], wall_s=result["wall_s"], code=result["code"],
                         package=result.get("package"), stack=result.get("stack"),
                         training=result.get("training"), model=f"models/{tid}" if files else None,
                         validation=result.get("validation"), record_tasks=result.get("record_tasks"),
                         records=[_record_to_json(r) for r in result["records"]])
        self.trials_dir.mkdir(parents=True, exist_ok=True)
        write_text(self.path(tid), json.dumps(entry, indent=1, allow_nan=True, default=str) + "\n")
        return entry

    def clear(self) -> None:
        """Delete every stored trial: the ``trials/``, ``models/`` and ``partial/`` folders."""
        for folder in (self.trials_dir, self.models_dir, self.partial_dir):
            shutil.rmtree(folder, ignore_errors=True)


