"""The committed results made under other code than HEAD's: physics-stale (the simulator, robot, world,
placement, hold, filter, control loop or environments changed since) or code-changed (only other code of
``snake_gym/`` or ``baselines/``), from the commit each records (snake_gym.staleness; what to remake, in which
order: docs/maintaining.md).

    python scripts/stale_results.py [--head REV] [--only physics-stale ...] [--check]

A report: it exits 0 whatever it finds (CI prints it, .ci/run), unless ``--check`` asks it to fail where a
result is physics-stale.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from snake_gym.staleness import ROOT, committed_results, report

STATUSES = ("physics-stale", "code-changed", "unknown", "current")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--head", default="HEAD", help="the revision to judge against (default: HEAD)")
    parser.add_argument("--repo", default=str(ROOT), help="the git checkout (default: this one)")
    parser.add_argument("--only", nargs="+", choices=STATUSES, help="list only results of these statuses")
    parser.add_argument("--check", action="store_true", help="exit 1 if any result is physics-stale")
    args = parser.parse_args(argv)
    results = committed_results(Path(args.repo), args.head)
    if not results:
        print(f"no committed results found at {args.head} in {args.repo} (not a git checkout?)")
        return 0
    shown = [r for r in results if args.only is None or r.status in args.only]
    print(report(shown, args.head))
    return 1 if args.check and any(r.status == "physics-stale" for r in results) else 0


if __name__ == "__main__":
    sys.exit(main())
