"""Write the docs site's generated pages from the code and the README: a card per task, the tasks'
navigation, and the home page.

    python scripts/docs_pages.py [--out docs] [--check]

* ``docs/tasks/<Task>.md``, one per registered id (the task registry, :mod:`snake_gym.registry`, then the
  family), as :mod:`snake_gym.cards` writes them, with the fixed offsets tuned per task
  (``baselines/fixed_offsets.json``);
* the cards' entries in ``mkdocs.yml``'s navigation, between its two ``# tasks:`` marker lines;
* ``docs/index.md``, the site's home page: the README, its links made relative to ``docs/``.

``--check`` writes nothing and exits 1 if a committed page or the navigation is not what the code and README
give (``tests/test_docs.py`` checks the same through :mod:`snake_gym.cards`).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from baselines import tuned_fixed_offsets  # noqa: E402
from snake_gym.cards import pages, with_task_nav  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default=str(ROOT / "docs"))
    parser.add_argument("--check", action="store_true", help="compare with the committed pages, write nothing")
    args = parser.parse_args(argv)
    out = Path(args.out)
    written = {out / name: text for name, text in
               pages((ROOT / "README.md").read_text(encoding="utf-8"), tuned_fixed_offsets()).items()}
    mkdocs = ROOT / "mkdocs.yml"
    written[mkdocs] = with_task_nav(mkdocs.read_text(encoding="utf-8"))
    stale = []
    for path, text in written.items():
        if args.check:
            if not path.is_file() or path.read_text(encoding="utf-8") != text:
                stale.append(str(path))
        elif not path.is_file() or path.read_text(encoding="utf-8") != text:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text, encoding="utf-8")
            print(f"wrote {path}")
    if stale:
        print(f"stale generated pages (run python scripts/docs_pages.py): {stale}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
