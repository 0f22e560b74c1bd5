"""Files that are never half-written: everything the scripts save (tables, JSON, plots, models, checkpoints,
videos) goes to a temporary file in the same folder, which is renamed over the target once complete.

A rename within one file system is atomic (``os.replace``), so a reader, or a run killed at any moment, sees
either the old file or the new one, never a torn one; a write that fails removes its temporary file.  The
temporary name keeps the target's suffix (``.model.zip.tmp-1234.zip`` style: ``.<name>.tmp-<pid><suffix>``),
because several writers pick the format from it (matplotlib) or append one when it is missing
(stable-baselines3's ``save`` adds ``.zip``, ``numpy.savez`` adds ``.npz``), and it starts with a dot, so that
a glob for the real files (``rl_model_*_steps.zip``) never matches it.

    from snake_gym.atomic_files import replacing, write_text

    write_text(out / "summary.md", text)
    with replacing(run / "model.zip") as tmp:
        model.save(tmp)
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path


def temporary_name(path: Path) -> Path:
    """Where :func:`replacing` writes ``path`` first."""
    path = Path(path)
    return path.with_name(f".{path.name}.tmp-{os.getpid()}{path.suffix}")


@contextlib.contextmanager
def replacing(path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on leaving the block without an error, flush it to disk and
    rename it to ``path`` (replacing any old file); on an error, delete it and leave ``path`` as it was.

    Raises:
        FileNotFoundError: the block wrote nothing at the temporary path.
    """
    path = Path(path)
    tmp = temporary_name(path)
    try:
        yield tmp
        if not tmp.exists():
            raise FileNotFoundError(f"nothing was written to {tmp} (for {path})")
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text(path, text: str, encoding: str = "utf-8") -> None:
    """``Path(path).write_text(text)``, atomically."""
    with replacing(path) as tmp:
        tmp.write_text(text, encoding=encoding)


def write_bytes(path, data: bytes) -> None:
    """``Path(path).write_bytes(data)``, atomically."""
    with replacing(path) as tmp:
        tmp.write_bytes(data)


@contextlib.contextmanager
def open_replacing(path, mode: str = "w", **kwargs):
    """``open(path, mode)`` for writing a whole file, renamed into place when the block ends without an error
    (``with open_replacing(out / "episodes.csv", newline="") as f: csv.writer(f)...``)."""
    if mode[0] not in "wx":
        raise ValueError(f"open_replacing writes whole files (mode 'w' or 'wb'), got {mode!r}")
    with replacing(path) as tmp, open(tmp, mode, **kwargs) as f:
        yield f


def save_figure(fig, path, **kwargs) -> None:
    """``fig.savefig(path, **kwargs)``, atomically (the format from ``path``'s suffix)."""
    path = Path(path)
    kwargs.setdefault("format", path.suffix.lstrip(".") or None)
    with replacing(path) as tmp:
        fig.savefig(tmp, **kwargs)
