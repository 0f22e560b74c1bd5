"""What made a result: the code's commit, and the machine and library versions it ran on.

Every results file the project writes carries :func:`stack` (``summary.json``, ``fixed_offsets.json``, a
trained model's ``metadata.json``, the benchmark's output), because the figures depend on them: the BLAS
kernel OpenBLAS selects for the CPU changes the last bits of the filter's products, and the contacts amplify
them into a different episode (docs/reproducibility.md says what holds where).

    >>> from snake_gym.provenance import stack, describe
    >>> print(describe(stack()))  # doctest: +SKIP
    Intel(R) Xeon(R) Processor (x86_64, 2 CPUs); Python 3.11.7; numpy 2.4.6, scipy 1.17.1, ...
"""

from __future__ import annotations

import hashlib
import os
import platform
import subprocess
from importlib import metadata
from pathlib import Path

#: The packages whose versions a result records, by distribution name, in the order :func:`describe` gives
#: them.
PACKAGES = ("numpy", "scipy", "mujoco", "gymnasium", "torch", "stable_baselines3", "sb3_contrib")

ROOT = Path(__file__).resolve().parents[1]


def files_digest(paths, root) -> str:
    """A digest of files: each one's path relative to ``root`` (its full path where it lies outside) and its
    bytes, in the order of those paths; 16 hex digits.  The one digest of files: the code's
    (:func:`snake_gym.evaluation.code_digest`), a learned model's (:func:`snake_gym.learned.model_digest`) and
    the main job's journals' fingerprint of its learned models."""
    root = Path(root)
    named = []
    for path in map(Path, paths):
        named.append((path.relative_to(root).as_posix() if path.is_relative_to(root) else str(path), path))
    h = hashlib.sha256()
    for name, path in sorted(named):
        h.update(name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def commit() -> str:
    """The checkout's commit, with ``-dirty`` if tracked files differ from it; ``"unknown"`` outside git."""
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, check=True, cwd=ROOT)
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], capture_output=True,
                               text=True, cwd=ROOT).stdout.strip()
        return out.stdout.strip() + ("-dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith(("model name", "Model")):  # x86; some ARM kernels say "Model"
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _usable_cpus() -> int | None:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # not on macOS or Windows
        return os.cpu_count()


def blas() -> list[dict]:
    """The BLAS libraries loaded in this process (numpy's and scipy's OpenBLAS, torch's, ...) as threadpoolctl
    reports them: library, version, the kernel selected for this CPU (``architecture``) and thread count,
    ordered by file name (threadpoolctl lists them in the order they were loaded, which differs between runs of
    the same job)."""
    import numpy  # noqa: F401  (loads numpy's BLAS)
    import scipy.linalg  # noqa: F401  (and scipy's)
    from threadpoolctl import threadpool_info

    found = [{"library": i.get("internal_api"), "version": i.get("version"), "kernel": i.get("architecture"),
              "threads": i.get("num_threads"), "file": Path(i.get("filepath", "")).name}
             for i in threadpool_info() if i.get("user_api") == "blas"]
    return sorted(found, key=lambda b: (b["file"], str(b["library"])))


def numpy_simd() -> list[str] | None:
    """The SIMD targets numpy dispatches to on this CPU (its ``exp``, ``log``, ``arctan2`` differ between
    them)."""
    try:
        from numpy._core import _multiarray_umath as umath
    except ImportError:  # numpy < 2
        try:
            from numpy.core import _multiarray_umath as umath
        except ImportError:
            return None
    return [t for t in umath.__cpu_dispatch__ if umath.__cpu_features__.get(t)]


def stack() -> dict:
    """The machine and versions, as a JSON-able dict: Python, :data:`PACKAGES`, the BLAS libraries and their
    kernels, numpy's SIMD targets, torch's CPU capability, the CPU model and count, the platform."""
    versions = {}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    try:
        import torch

        torch_capability = torch.backends.cpu.get_cpu_capability()
    except (ImportError, AttributeError):
        torch_capability = None
    return {"python": platform.python_version(), "packages": versions, "blas": blas(),
            "numpy_simd": numpy_simd(), "torch_cpu_capability": torch_capability,
            "cpu": {"model": _cpu_model(), "machine": platform.machine(), "count": os.cpu_count(),
                    "usable": _usable_cpus()},
            "platform": platform.platform()}


def describe(s: dict) -> str:
    """One line for a table's caption: CPU, Python, the package versions, the BLAS kernels."""
    cpu = s["cpu"]
    packages = ", ".join(f"{name} {v}" for name, v in s["packages"].items() if v is not None)
    kernels = ", ".join(f"{b['library']} {b['version']} {b['kernel']} ({b['file'].split('-')[0]})"
                        for b in s["blas"])
    return (f"{cpu['model']} ({cpu['machine']}, {cpu['usable']} CPUs); Python {s['python']}; {packages}; "
            f"BLAS: {kernels or 'none loaded'}")
