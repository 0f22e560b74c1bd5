"""Check that the training hyperparameter files train unchanged in rl-zoo3.

    python probes/check_rl_zoo3.py [--python /path/to/venv/bin/python] [--steps 512]

rl-zoo3 is an optional, separate install (it pins pillow below 12 through moviepy, so keep it in its own
environment: ``python -m venv zoo && zoo/bin/pip install torch==2.13.0 rl_zoo3 -e .``).  For every algorithm
file in ``hyperparams/`` and every environment id in it, this runs ``python -m rl_zoo3.train --algo ALGO
--env ID --gym-packages snake_gym --conf-file snake_gym/hyperparams/ALGO.yml -n STEPS`` with that interpreter and
reports which ran.  Exit status 1 if any failed.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
HYPERPARAMS = ROOT / "snake_gym" / "hyperparams"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--python", default=sys.executable, help="an interpreter with rl_zoo3 and snake_gym")
    parser.add_argument("--steps", type=int, default=512)
    args = parser.parse_args(argv)
    failed = 0
    for conf in sorted(HYPERPARAMS.glob("*.yml")):
        algo = conf.stem
        for env_id in yaml.safe_load(conf.read_text()):
            with tempfile.TemporaryDirectory() as logs:
                cmd = [args.python, "-m", "rl_zoo3.train", "--algo", algo, "--env", env_id, "--gym-packages",
                       "snake_gym", "--conf-file", str(conf), "-n", str(args.steps), "--log-folder", logs,
                       "--eval-freq", "-1", "--seed", "0"]
                t0 = time.perf_counter()
                proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
                ok = proc.returncode == 0 and any(Path(logs).rglob("*.zip"))
                failed += not ok
                print(f"| {algo} | {env_id} | {'trained, model saved' if ok else 'FAILED'} | "
                      f"{time.perf_counter() - t0:.0f} s |", flush=True)
                if not ok:
                    print(proc.stderr[-2000:])
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
