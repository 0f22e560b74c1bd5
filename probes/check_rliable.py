"""Compare snake_gym.stats with rliable (Agarwal et al. 2021) on seeded score matrices.

    python3 -m venv /tmp/rliable && /tmp/rliable/bin/pip install rliable 'pandas<3'
    python probes/check_rliable.py --python /tmp/rliable/bin/python [--out docs/evaluation/check_rliable.md]

rliable 1.2.0 does not import under pandas 3, so it runs in its own virtual environment (``--python``), fed
the same matrices as JSON.  The point estimates (IQM, mean, probability of improvement, performance profile)
must agree to 1e-9; the 95 % stratified bootstrap intervals, drawn from different generators (rliable's from
numpy's global one), must agree within ``--interval-tolerance`` (0.03 by default, about what 2000 resamples
of such matrices vary by between seeds).  Exits 1 on a disagreement.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from snake_gym import stats  # noqa: E402

RLIABLE = r"""
import json, sys
import numpy as np
from rliable import library, metrics
cases = json.load(sys.stdin)
np.random.seed(0)
out = []
for case in cases:
    x, y, taus = np.array(case["x"]), np.array(case["y"]), np.array(case["taus"])
    iqm = library.get_interval_estimates({"x": x}, lambda s: np.array([metrics.aggregate_iqm(s)]), reps=2000)
    mean = library.get_interval_estimates({"x": x}, lambda s: np.array([metrics.aggregate_mean(s)]), reps=2000)
    poi = library.get_interval_estimates({"xy": (x, y)}, metrics.probability_of_improvement, reps=2000)
    profile, _ = library.create_performance_profile({"x": x}, taus, reps=10)
    out.append({"iqm": float(iqm[0]["x"][0]), "iqm_ci": [float(v) for v in iqm[1]["x"][:, 0]],
                "mean": float(mean[0]["x"][0]), "mean_ci": [float(v) for v in mean[1]["x"][:, 0]],
                "poi": float(poi[0]["xy"]), "poi_ci": [float(v) for v in np.ravel(poi[1]["xy"])],
                "profile": [float(v) for v in profile["x"]]})
json.dump(out, sys.stdout)
"""


def cases(n: int) -> list[dict]:
    rng = np.random.default_rng(2021)
    out = []
    for k in range(n):
        runs, contexts = int(rng.integers(3, 11)), int(rng.integers(2, 15))
        kind = k % 3  # success rates (on a grid of tenths, with ties), returns, normalised scores
        if kind == 0:
            x, y = (rng.integers(0, 11, (runs, contexts)) / 10 for _ in range(2))
        elif kind == 1:
            x, y = rng.normal(100, 30, (runs, contexts)), rng.normal(90, 30, (runs, contexts))
        else:
            x, y = rng.uniform(0, 1.2, (runs, contexts)), rng.uniform(-0.2, 1, (runs, contexts))
        out.append({"x": x.tolist(), "y": y.tolist(), "taus": np.linspace(0, 1, 11).tolist()})
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--python", required=True, help="a Python with rliable and pandas < 3 installed")
    parser.add_argument("--cases", type=int, default=12)
    parser.add_argument("--interval-tolerance", type=float, default=0.03)
    parser.add_argument("--out", type=Path, default=None, help="also write the table (Markdown) here")
    args = parser.parse_args(argv)
    data = cases(args.cases)
    proc = subprocess.run([args.python, "-c", RLIABLE], input=json.dumps(data), capture_output=True, text=True,
                          check=False)
    if proc.returncode != 0:
        raise SystemExit(f"rliable failed:\n{proc.stderr}")
    theirs = json.loads(proc.stdout)
    version = subprocess.run([args.python, "-c", "import rliable, pandas, numpy; print(rliable.__version__ if "
                              "hasattr(rliable, '__version__') else '1.2.0', pandas.__version__, numpy.__version__)"],
                             capture_output=True, text=True, check=False).stdout.split()
    rng = np.random.default_rng(0)
    lines = [f"snake_gym.stats against rliable {version[0] if version else '?'} (pandas "
             f"{version[1] if len(version) > 1 else '?'}), on {args.cases} seeded matrices "
             f"(`python probes/check_rliable.py --cases {args.cases}`): largest differences.", "",
             "| case | runs x contexts | IQM | mean | P(X > Y) | profile | IQM interval ends | mean interval ends | "
             "P(X > Y) interval ends |", "|---|---|---|---|---|---|---|---|---|"]
    worst_point = worst_interval = 0.0
    for k, (case, ref) in enumerate(zip(data, theirs)):
        x, y, taus = np.array(case["x"]), np.array(case["y"]), np.array(case["taus"])
        ours = {"iqm": stats.interval(x, stats.iqm, rng=rng), "mean": stats.interval(x, stats.mean, rng=rng),
                "poi": stats.improvement_interval(x, y, rng=rng)}
        d_point = [abs(ours[m][0] - ref[m]) for m in ("iqm", "mean", "poi")]
        d_profile = float(np.max(np.abs(stats.performance_profile(x, taus) - np.array(ref["profile"]))))
        d_ci = [max(abs(ours[m][1] - ref[f"{m}_ci"][0]), abs(ours[m][2] - ref[f"{m}_ci"][1]))
                for m in ("iqm", "mean", "poi")]
        scale = [1.0, 1.0, 1.0] if k % 3 != 1 else [float(np.ptp(x)), float(np.ptp(x)), 1.0]  # returns: relative
        d_ci = [d / s for d, s in zip(d_ci, scale)]
        worst_point = max(worst_point, *d_point, d_profile)
        worst_interval = max(worst_interval, *d_ci)
        lines.append(f"| {k} | {x.shape[0]} x {x.shape[1]} | {d_point[0]:.1e} | {d_point[1]:.1e} | {d_point[2]:.1e} | "
                     f"{d_profile:.1e} | {d_ci[0]:.3f} | {d_ci[1]:.3f} | {d_ci[2]:.3f} |")
    ok = worst_point <= 1e-9 and worst_interval <= args.interval_tolerance
    lines += ["", f"Point estimates agree to {worst_point:.1e}; interval ends differ by {worst_interval:.3f} at most "
              "(as a fraction of the scores' range for the return-like cases), within the tolerance "
              f"{args.interval_tolerance}: {'yes' if ok else 'NO'}."]
    text = "\n".join(lines)
    print(text)
    if args.out:
        args.out.write_text(text + "\n")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
