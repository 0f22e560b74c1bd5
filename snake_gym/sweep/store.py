"""The output folder's record of finished trials: a sweep resumes from it."""

from __future__ import annotations

import dataclasses
import json
import shutil
import time
from pathlib import Path

from snake_gym.atomic_files import write_bytes, write_text


def _record_to_json(record) -> dict:
    d = dataclasses.asdict(record)
    d.pop("trace", None)
    return d


def _record_from_json(d: dict):
    from snake_gym.evaluation import EpisodeRecord

    return EpisodeRecord(**d)


# ---------------------------------------------------------------------------------------------- the store
class TrialStore:
    """The output folder's record of finished trials (``trials/<id>.json``, ``models/<id>/``; module docstring)."""

    def __init__(self, out):
        self.out = Path(out)
        self.trials_dir, self.models_dir = self.out / "trials", self.out / "models"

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
        """Delete every stored trial: the ``trials/`` and ``models/`` folders."""
        for folder in (self.trials_dir, self.models_dir):
            shutil.rmtree(folder, ignore_errors=True)


