"""The same evaluation under other floating-point kernels: how far the results move when the machine changes.

    python probes/cross_kernel.py [--seeds 5] [--tasks ID ...] [--policies NAME ...] [--workers 2]

Runs the evaluation once with this machine's own kernels and once under each variant of
:func:`snake_gym.reproducibility.kernel_variants` (OpenBLAS's Haswell and Sandybridge kernels, numpy without
AVX-512), each in a fresh interpreter, and prints, against the machine's own run: whether every episode is
identical, the episodes whose success or fall changed, and the largest change of a return among the episodes
that did not fall and among those that did.  Writes ``outputs/cross_kernel/cross_kernel.json`` (every episode of
every run, with the machine and versions).  docs/reproducibility.md quotes its figures.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import snake_gym
from snake_gym.atomic_files import write_text
from snake_gym.evaluation import evaluation_seeds
from snake_gym.provenance import commit, describe, stack
from snake_gym.reproducibility import compare, kernel_variants, policy_entries, run_variant

def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=5, help="evaluation seeds per cell (the main job's first)")
    parser.add_argument("--tasks", nargs="+", default=list(snake_gym.TASK_IDS))
    parser.add_argument("--policies", nargs="+", help="default: the paper's three, the tuned fixed offsets and "
                                                      "every learned policy under models/")
    parser.add_argument("--workers", type=int, default=2, help="variants run at once")
    parser.add_argument("--out", default="outputs/cross_kernel")
    parser.add_argument("--table-from", metavar="JSON", help="run nothing: print the table of a cross_kernel.json")
    args = parser.parse_args(argv)
    if args.table_from:
        saved = json.loads(Path(args.table_from).read_text())
        print(table(saved["runs"]) + f"\n\n`{saved['command']}`, at commit {saved['commit'][:12]}; "
              f"{describe(saved['stack'])}.")
        return
    if args.seeds < 1 or args.workers < 1:
        parser.error("--seeds and --workers must be at least 1")
    policies = args.policies or list(policy_entries())
    policy_entries(policies)  # unknown names fail here, not in every child
    seeds = evaluation_seeds(args.seeds)
    variants = {"this machine": {}, **kernel_variants()}
    wall = time.perf_counter()
    with ThreadPoolExecutor(args.workers) as pool:
        futures = {name: pool.submit(run_variant, env, policies, args.tasks, seeds) for name, env in variants.items()}
        runs = {name: f.result() for name, f in futures.items()}
    base = runs["this machine"]
    lines = [table(runs)]
    n = len(base["episodes"])
    command = shlex.join(["python", "probes/cross_kernel.py", *(argv if argv is not None else sys.argv[1:])])
    lines.append(f"\n{n} episodes per run ({len(policies)} policies x {len(args.tasks)} tasks x {len(seeds)} "
                 f"seeds), {time.perf_counter() - wall:.0f} s, `{command}`, at commit {commit()[:12]}; "
                 f"{describe(stack())}.")
    text = "\n".join(lines)
    print(text)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_text(out / "cross_kernel.json", json.dumps({"command": command, "commit": commit(), "stack": stack(),
                                                      "variants": variants, "runs": runs}, indent=1) + "\n")
    write_text(out / "cross_kernel.md", text + "\n")


def table(runs: dict) -> str:
    """Markdown: each run against the one named "this machine"."""
    base = runs["this machine"]
    lines = ["| variant | BLAS kernels | numpy SIMD | identical | success changed | fall changed | "
             "largest return change, not fallen | largest return change, fallen |", "|---|---|---|---|---|---|---|---|"]
    for name, run in runs.items():
        c = compare(base, run)
        lines.append(f"| {name} | {', '.join(run['kernels'])} | {' '.join(run['numpy_simd'] or [])} | "
                     f"{'yes' if c['identical'] else 'no'} | {len(c['success_flips'])} {c['success_flips'] or ''} | "
                     f"{len(c['fall_flips'])} {c['fall_flips'] or ''} | {c['max_return_diff']:.3g} | "
                     f"{c['max_return_diff_fallen']:.3g} |")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
