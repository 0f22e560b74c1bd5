"""Two runs of the main job, episode by episode: how far another machine, kernel or release moved them.

    OPENBLAS_CORETYPE=Haswell python scripts/evaluate.py --out /tmp/haswell --no-plots
    python probes/compare_episodes.py docs/evaluation/headline/episodes.csv /tmp/haswell/episodes.csv

Prints how many of the episodes differ in any column, the episodes whose success or fall changed, and the
return changes of the episodes that kept their success and fell in neither run (largest, median, 90th
percentile).  The two files must hold the same episodes (policy, task, seed).  README.md and
docs/reproducibility.md quote its figures.
"""

from __future__ import annotations

import argparse
import csv
import statistics
import sys


def episodes(path) -> dict:
    with open(path, newline="") as f:
        return {(r["policy"], r["task"], r["seed"]): r for r in csv.DictReader(f)}


def compare(a: dict, b: dict) -> list[str]:
    if a.keys() != b.keys():
        raise SystemExit(f"the two files hold different episodes ({len(a.keys() ^ b.keys())} in one only)")
    differ = [k for k in a if a[k] != b[k]]
    success = [k for k in a if a[k]["success"] != b[k]["success"]]
    fell = [k for k in a if a[k]["fell"] != b[k]["fell"]]
    kept = sorted(abs(float(a[k]["episode_return"]) - float(b[k]["episode_return"])) for k in a
                  if a[k]["success"] == b[k]["success"] and a[k]["fell"] == b[k]["fell"] == "False")
    lines = [f"{len(a)} episodes: {len(differ)} differ, {len(success)} change success, {len(fell)} change fall"]
    if kept:
        p90 = kept[min(len(kept) - 1, int(0.9 * len(kept)))]
        lines.append(f"return change of the {len(kept)} that kept their success and fell in neither: largest "
                     f"{kept[-1]:.3g}, median {statistics.median(kept):.2g}, 90th percentile {p90:.2g}")
    lines += [f"  success changed: {k}: {a[k]['success']} -> {b[k]['success']}" for k in success]
    lines += [f"  fall changed: {k}: {a[k]['fell']} -> {b[k]['fell']}" for k in fell]
    return lines


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("first")
    parser.add_argument("second")
    args = parser.parse_args(argv)
    print("\n".join(compare(episodes(args.first), episodes(args.second))))


if __name__ == "__main__":
    main(sys.argv[1:])
