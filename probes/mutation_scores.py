"""Mutation scores per module from mutmut's results, over the functions the robustness issue names.

    mutmut run --max-children 2 <the patterns below>   # see pyproject.toml's [tool.mutmut]
    python probes/mutation_scores.py [--results FILE]  # FILE: the output of `mutmut results --all true`

Prints, per module, killed / (killed + survived + no tests) over the functions in :data:`SCOPE` (a
timeout counts as killed; mutants not yet run are listed as such), then every surviving mutant's name.
"""

from __future__ import annotations

import argparse
import fnmatch
import subprocess
import sys
from collections import Counter, defaultdict

#: module -> the mutant-name patterns of its functions under test (mutmut names methods ``xǁClassǁmethod``).
SCOPE = {
    "gait (snake_gym/gait.py)": ["snake_gym.gait.*"],
    "EKF (snake_gym/estimation/ekf.py: predict, update, step and what they call)": [
        f"snake_gym.estimation.ekf.xǁGaitEKFǁ{name}__mutmut_*" for name in
        ("_updated", "_predicted", "transition", "predict", "update", "step", "_commit", "_check_theta",
         "_check_dt")],
    "reward (snake_gym/envs/reward.py)": ["snake_gym.envs.reward.*"],
    "command law and loop step (snake_gym/control_loop.py: commanded_gait, GaitControlLoop.step)": [
        "snake_gym.control_loop.x_commanded_gait__mutmut_*", "snake_gym.control_loop.xǁGaitControlLoopǁstep__mutmut_*"],
    "env step (snake_gym/envs/snake_pole_env.py: step, _checked_action, _observation)": [
        f"snake_gym.envs.snake_pole_env.xǁSnakePoleEnvǁ{name}__mutmut_*" for name in
        ("step", "_checked_action", "_observation")],
}
KILLED = {"killed", "timeout"}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--results", help="saved `mutmut results --all true` output (default: run it)")
    args = parser.parse_args(argv)
    text = (open(args.results).read() if args.results else
            subprocess.run(["mutmut", "results", "--all", "true"], capture_output=True, text=True, check=True).stdout)
    status = {}
    for line in text.splitlines():
        name, sep, state = line.strip().rpartition(": ")
        if sep:
            status[name] = state
    survivors = defaultdict(list)
    print("| module | mutants | killed | survived | no tests | not run | score |")
    print("|---|---|---|---|---|---|---|")
    for module, patterns in SCOPE.items():
        names = [n for n in status if any(fnmatch.fnmatchcase(n, p) for p in patterns)]
        counts = Counter("killed" if status[n] in KILLED else status[n] for n in names)
        tested = counts["killed"] + counts["survived"] + counts["no tests"]
        score = f"{100 * counts['killed'] / tested:.1f} %" if tested else "-"
        print(f"| {module} | {len(names)} | {counts['killed']} | {counts['survived']} | {counts['no tests']} | "
              f"{counts['not checked']} | {score} |")
        survivors[module] = sorted(n for n in names if status[n] in ("survived", "no tests"))
    for module, names in survivors.items():
        if names:
            print(f"\n{module}: {len(names)} not killed\n  " + "\n  ".join(names))
    return 0


if __name__ == "__main__":
    sys.exit(main())
