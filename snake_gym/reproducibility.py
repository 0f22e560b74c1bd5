"""The same evaluation under other floating-point kernels, in subprocesses: what a result looks like on another
machine, measured on this one.

Why: the filter's products go through BLAS, and OpenBLAS selects a kernel for the CPU at import; another
kernel rounds the last bits differently, and the contacts amplify them into a different episode.  numpy's own
``exp``, ``log`` and ``arctan2`` also take other code paths with and without AVX-512 (measured: that changes
no episode; none of them runs in the control loop).  ``OPENBLAS_CORETYPE``
and ``NPY_DISABLE_CPU_FEATURES`` pick those code paths by hand, so one machine can play several.  (Measured:
with OpenBLAS's Haswell kernel this machine reproduces, to the last digit, the mean return an AMD EPYC machine
got with its default kernel: 108.75545936590784 on PoleClimb's six tuning seeds.)

:func:`kernel_variants` names the variants this machine can run, :func:`run_variant` evaluates in a
subprocess under one, :func:`compare` says how two runs differ.  ``probes/cross_kernel.py`` is the command
line; ``tests/test_reproducibility.py`` holds the project to the contract docs/reproducibility.md states
("Reproducibility"): bit for bit on one machine and set of versions; elsewhere the same successes and
falls but in rare episodes, and the returns of episodes that do not fall within :data:`RETURN_TOLERANCE`.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
from pathlib import Path

from snake_gym.provenance import numpy_simd

#: How far (in reward units) an episode's return may move with the floating-point kernel, for an episode that
#: does not fall.  Measured (``probes/cross_kernel.py --seeds 5``: 10 policies x 6 tasks x 5 seeds, each run
#: under OpenBLAS's SkylakeX, Haswell and Sandybridge kernels and numpy without AVX-512,
#: docs/reproducibility.md): over 690 pairs of episodes that did not fall the largest change was 1.57 (a return of
#: 171; the median 0.009, the 99th percentile 0.97); the tolerance is three times that.  An episode that falls
#: can move much more (up to 74 there: the fall comes at another moment), so only its fall is compared.
RETURN_TOLERANCE = 5.0

ROOT = Path(__file__).resolve().parents[1]


def kernel_variants() -> dict[str, dict[str, str]]:
    """Name -> environment variables of the floating-point variants this machine can emulate.

    On x86-64: OpenBLAS's Haswell kernel (AVX2 and FMA: what AMD Zen machines select) and its Sandybridge
    kernel (AVX without FMA), the latter also with numpy's AVX-512 loops off where the CPU has them.  On
    other machines: OpenBLAS's generic ARMV8 kernel against the default one.
    """
    if platform.machine().lower() in ("x86_64", "amd64"):
        variants = {"Haswell": {"OPENBLAS_CORETYPE": "Haswell"},
                    "Sandybridge": {"OPENBLAS_CORETYPE": "Sandybridge"}}
        avx512 = [t for t in numpy_simd() or [] if t == "X86_V4" or t.startswith("AVX512")]
        if avx512:
            variants["Sandybridge, numpy without AVX-512"] = {"OPENBLAS_CORETYPE": "Sandybridge",
                                                               "NPY_DISABLE_CPU_FEATURES": " ".join(avx512)}
        return variants
    return {"default": {}, "ARMV8": {"OPENBLAS_CORETYPE": "ARMV8"}}


_CHILD = """
import json, sys
from snake_gym.reproducibility import _child
_child(json.loads(sys.argv[1]))
"""


def run_variant(env: dict[str, str], policies: list[str], tasks: list[str], seeds: list[int],
                timeout_s: float = 1800.0) -> dict:
    """Evaluate ``policies`` (names as :func:`policy_entries` knows them) on ``tasks`` (registered ids) from
    ``seeds`` in a fresh interpreter with ``env`` added to this one's environment, on one worker.

    Returns ``{"kernels": [the BLAS kernels the child reported], "numpy_simd": [...], "episodes": [{"policy",
    "task", "seed", "episode_return", "success", "fell"}, ...]}``.

    Raises:
        RuntimeError: the child failed (its stderr is in the message).
    """
    spec = {"policies": list(policies), "tasks": list(tasks), "seeds": [int(s) for s in seeds]}
    child_env = {**os.environ, **env, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    out = subprocess.run([sys.executable, "-c", _CHILD, json.dumps(spec)], capture_output=True, text=True,
                         env=child_env, timeout=timeout_s, cwd=ROOT)
    if out.returncode != 0:
        raise RuntimeError(f"the evaluation under {env} failed:\n{out.stderr[-4000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def policy_entries(names: list[str] | None = None) -> dict:
    """The policies :func:`run_variant` can name (all of them when ``names`` is None): the paper's three,
    ``"best fixed rho"``, ``"most successful fixed rho"`` and ``"learned: NAME"`` for a model under
    ``models/``."""
    from baselines import named_baselines
    from snake_gym.learned import named_learned_policies

    known = named_baselines()
    known.update(named_learned_policies(ROOT / "models"))
    if names is None:
        return known
    missing = [n for n in names if n not in known]
    if missing:
        raise ValueError(f"unknown policies {missing}; known: {sorted(known)}")
    return {n: known[n] for n in names}


def _child(spec: dict) -> None:
    from snake_gym.evaluation import evaluate
    from snake_gym.provenance import blas

    results = evaluate(policy_entries(spec["policies"]), spec["tasks"], spec["seeds"])
    episodes = [{"policy": r.policy, "task": r.task, "seed": r.record.seed, "episode_return": r.record.episode_return,
                 "success": bool(r.record.success), "fell": bool(r.record.fell)} for r in results]
    print(json.dumps({"kernels": [b["kernel"] for b in blas()], "numpy_simd": numpy_simd(),
                      "episodes": episodes}))


def compare(a: dict, b: dict) -> dict:
    """How two runs of the same evaluation differ: the episodes whose success or fall differs, and the largest
    change of a return among the episodes that fell in neither run and among the others.

    Returns ``{"identical": bool, "success_flips": [(policy, task, seed), ...], "fall_flips": [...],
    "max_return_diff": float (episodes that did not fall), "max_return_diff_fallen": float}`` (0.0 where
    there are none).
    """
    key = lambda e: (e["policy"], e["task"], e["seed"])  # noqa: E731
    ea, eb = {key(e): e for e in a["episodes"]}, {key(e): e for e in b["episodes"]}
    if ea.keys() != eb.keys():
        raise ValueError("the two runs are not of the same episodes")
    standing, fallen = [0.0], [0.0]
    for k in ea:
        diff = abs(ea[k]["episode_return"] - eb[k]["episode_return"])
        (fallen if ea[k]["fell"] or eb[k]["fell"] else standing).append(diff)
    return {"identical": all(ea[k] == eb[k] for k in ea),
            "success_flips": [k for k in ea if ea[k]["success"] != eb[k]["success"]],
            "fall_flips": [k for k in ea if ea[k]["fell"] != eb[k]["fell"]],
            "max_return_diff": max(standing), "max_return_diff_fallen": max(fallen)}
