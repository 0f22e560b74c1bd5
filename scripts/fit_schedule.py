"""Fit the scheduled rho by CMA-ES (issue 36), and draw a fit's law.

    python scripts/fit_schedule.py fit [--fits 0 1 2 3 4] [--generations 11] [--draws 12] [--population 11]
                                       [--sigma 0.02] [--phase-reference command] [--workers 2] [--out docs/sweeps/schedule_fits]
    python scripts/fit_schedule.py validate [--episodes 30] [--workers 2]    # every finished fit's law
    python scripts/fit_schedule.py ship                                       # -> baselines/scheduled_rho.json
    python scripts/fit_schedule.py figure [docs/sweeps/schedule_fits/fit-0/fit.json] [--to docs/evaluation/scheduled_rho.png]

``fit`` runs each fit of ``--fits`` in turn, in ``--out/fit-<k>/`` (:func:`baselines.schedule_fit.run_fit`):
every generation plays ``--population`` laws on the same ``--draws`` draws of the family's ``train`` split,
seeds of the fit and generation of their own (20000 up), and writes the fit's record ``fit.json``, so that an
interrupted fit resumes where it stopped when run again with the same arguments, and a finished one goes on
when given more ``--generations``.  Its budget is ``generations x population x draws`` episodes a fit (the
defaults: 1452; the five fits took 885-2208 s each, 8024 s in all, on 2 cores), printed before it starts.
``validate`` plays every finished fit's law (its final mean) on the family's validation split, poles and pipes
apart (``--episodes`` validation seeds each, 50000 up), into ``--out/validation.json``; ``ship`` reads only that
record and writes the law of the highest validation success (:data:`baselines.schedule_fit.SHIP_RULE`) with
every fit's figures, the budget and the provenance to ``baselines/scheduled_rho.json``.
``figure`` draws the shipped law (or a fit's final mean, given its record) against ``A_est`` and ``A_dot_est``, round a pole and inside a
pipe (:func:`baselines.scheduled.schedule_figure`).  The library is :mod:`baselines.scheduled` and
:mod:`baselines.schedule_fit`; this is their command line.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
#: The fits' records: results beside the sweeps', outside the packages (whose .json files are part of the code
#: digest that the journals and the sweeps' stale-trial check read, so a fit must not change it every generation).
FITS = ROOT / "docs" / "sweeps" / "schedule_fits"

from baselines import SCHEDULED_RHO  # noqa: E402
from baselines.schedule_fit import (  # noqa: E402
    FitConfig,
    final_law,
    fit_records,
    run_fit,
    shipped_law,
    validate_fits,
)
from snake_gym.atomic_files import write_text  # noqa: E402
from snake_gym.comparison.validation import summary_line, validation_record  # noqa: E402
from baselines.scheduled import ScheduledRho, schedule_figure  # noqa: E402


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


def validate(args) -> None:
    started = time.perf_counter()
    records = finished(args.out)
    scores = validate_fits(records, args.episodes, workers=args.workers)
    record = validation_record("python scripts/fit_schedule.py " + shlex.join(sys.argv[1:]), scores, "fits",
                               args.episodes, round(time.perf_counter() - started, 1))
    write_text(args.out / "validation.json", json.dumps(record, indent=1) + "\n")
    for s in scores:
        print(summary_line(f"fit {s['fit']}", s))


def finished(folder) -> list[dict]:
    """The finished fits under ``folder``; exits with a message where there is none."""
    records = fit_records(folder)
    if not records:
        raise SystemExit(f"{folder}: no finished fit (scripts/fit_schedule.py fit)")
    return records


def ship(args) -> None:
    path = args.out / "validation.json"
    if not path.is_file():
        raise SystemExit(f"{path} does not exist: run `validate` first (ship reads the validation split only)")
    try:
        shipped = shipped_law(finished(args.out), json.loads(path.read_text()))
    except ValueError as err:
        raise SystemExit(str(err)) from None
    write_text(args.to, json.dumps(shipped, indent=1) + "\n")
    print(f"shipped fit {shipped['chosen_fit']}'s law to {args.to}")


def figure(args) -> None:
    path = Path(args.record)
    if not path.is_file():
        raise SystemExit(f"{path} does not exist" + (": no law is shipped yet (validate, then ship)"
                                                     if path == SCHEDULED_RHO else ""))
    record = json.loads(path.read_text())
    law = final_law(record) if "final" in record else ScheduledRho.from_record(record)  # a fit's, or the shipped
    schedule_figure(law, args.to)
    print(f"wrote {args.to}")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    f = sub.add_parser("fit", help="run or resume fits, into --out/fit-<k>/fit.json")
    f.add_argument("--fits", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    f.add_argument("--generations", type=int, default=11)
    f.add_argument("--draws", type=int, default=12, help="family draws per law and generation")
    f.add_argument("--population", type=int, default=11, help="laws per generation (CMA-ES's lambda)")
    f.add_argument("--sigma", type=float, default=0.02, help="CMA-ES's initial step size (FitConfig.sigma)")
    f.add_argument("--phase-reference", choices=("command", "estimate"), default="command")
    f.add_argument("--workers", type=int, default=2)
    f.add_argument("--out", type=Path, default=FITS,
                   help="the fits' records (small JSON, committed: the next session resumes from them)")
    v = sub.add_parser("validate", help="every finished fit's law on the validation split")
    v.add_argument("--episodes", type=int, default=30, help="validation seeds per part (poles, pipes)")
    v.add_argument("--workers", type=int, default=2)
    s = sub.add_parser("ship", help="the law of the best validated fit, into --to")
    s.add_argument("--to", type=Path, default=SCHEDULED_RHO)
    for p in (v, s):
        p.add_argument("--out", type=Path, default=FITS, help="the fits' records")
    g = sub.add_parser("figure", help="draw a fit's final law")
    g.add_argument("record", nargs="?", default=SCHEDULED_RHO,
                   help="a fit's fit.json, or a shipped law's file (default: the shipped law)")
    g.add_argument("--to", type=Path, default=ROOT / "docs" / "evaluation" / "scheduled_rho.png")
    args = parser.parse_args(argv)
    {"fit": fit, "validate": validate, "ship": ship, "figure": figure}[args.command](args)


if __name__ == "__main__":
    main()
