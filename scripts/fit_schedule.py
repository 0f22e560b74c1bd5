"""Fit the scheduled rho by CMA-ES (issue 36), and draw a fit's law.

    python scripts/fit_schedule.py fit [--fits 0 1 2 3 4] [--generations 20] [--draws 12] [--population 11]
                                       [--sigma 0.5] [--phase-reference command] [--workers 2] [--out baselines/schedule_fits]
    python scripts/fit_schedule.py figure baselines/schedule_fits/fit-0/fit.json [--to docs/evaluation/scheduled_rho.png]

``fit`` runs each fit of ``--fits`` in turn, in ``--out/fit-<k>/`` (:func:`baselines.schedule_fit.run_fit`):
every generation plays ``--population`` laws on the same ``--draws`` draws of the family's ``train`` split,
seeds of the fit and generation of their own (20000 up), and writes the fit's record ``fit.json``, so that an
interrupted fit resumes where it stopped when run again with the same arguments.  Its budget is
``generations x population x draws`` episodes a fit (the defaults: 2640), printed before it starts.
``figure`` draws the law of a fit's final mean against ``A_est`` and ``A_dot_est``, round a pole and inside a
pipe (:func:`baselines.scheduled.schedule_figure`).  The library is :mod:`baselines.scheduled` and
:mod:`baselines.schedule_fit`; this is their command line.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from baselines.schedule_fit import FitConfig, final_law, run_fit  # noqa: E402
from baselines.scheduled import schedule_figure  # noqa: E402


def fit(args) -> None:
    for k in args.fits:
        config = FitConfig(fit=k, generations=args.generations, draws=args.draws, population=args.population,
                           sigma=args.sigma, phase_reference=args.phase_reference)
        print(f"fit {k}: {config.generations} generations x {config.population} laws x {config.draws} draws = "
              f"{config.episodes} episodes", flush=True)
        started = time.perf_counter()
        try:
            record = run_fit(config, args.out, workers=args.workers, log=lambda line: print(line, flush=True))
        except ValueError as err:
            raise SystemExit(str(err)) from None
        print(f"fit {k}: done={record['done']}, {time.perf_counter() - started:.0f} s; "
              f"{args.out / f'fit-{k}' / 'fit.json'}", flush=True)


def figure(args) -> None:
    law = final_law(json.loads(Path(args.record).read_text()))
    schedule_figure(law, args.to)
    print(f"wrote {args.to}")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    f = sub.add_parser("fit", help="run or resume fits, into --out/fit-<k>/fit.json")
    f.add_argument("--fits", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    f.add_argument("--generations", type=int, default=20)
    f.add_argument("--draws", type=int, default=12, help="family draws per law and generation")
    f.add_argument("--population", type=int, default=11, help="laws per generation (CMA-ES's lambda)")
    f.add_argument("--sigma", type=float, default=0.5)
    f.add_argument("--phase-reference", choices=("command", "estimate"), default="command")
    f.add_argument("--workers", type=int, default=2)
    f.add_argument("--out", type=Path, default=ROOT / "baselines" / "schedule_fits",
                   help="the fits' records (small JSON, committed: the next session resumes from them)")
    g = sub.add_parser("figure", help="draw a fit's final law")
    g.add_argument("record", help="a fit's fit.json")
    g.add_argument("--to", type=Path, default=ROOT / "docs" / "evaluation" / "scheduled_rho.png")
    args = parser.parse_args(argv)
    {"fit": fit, "figure": figure}[args.command](args)


if __name__ == "__main__":
    main()
