"""Train a learned offset policy with stable-baselines3 on any snake_gym task.

    python scripts/train.py --algo ppo --env SnakeGym/PoleHeld-v2 [--steps N] [--seed 0] [--n-envs N]
                            [--vec-env auto|thread|subproc|dummy] [--threads N] [--conf snake_gym/hyperparams/ppo.yml] [--run runs/NAME]
                            [--resume CHECKPOINT.zip] [--ship models/NAME]

Thin over stable-baselines3 (the code is :func:`snake_gym.training.train`, which the sweeps of
``scripts/sweep.py`` run too): the hyperparameters come from ``snake_gym/hyperparams/<algo>.yml``, keyed by environment
id in rl-zoo3's format (the same files train unchanged with ``python -m rl_zoo3.train --algo ppo --env ID
--gym-packages snake_gym --conf-file snake_gym/hyperparams/ppo.yml``): ``n_timesteps``, ``policy``, ``n_envs``,
``normalize`` (VecNormalize), ``env_kwargs``, ``env_wrapper`` (for instance
:class:`snake_gym.wrappers.ResidualAction`), ``policy_kwargs`` and the algorithm's own arguments
(``learning_rate`` may be ``lin_<value>``, a linear decay).

What a run does, all of it under ``--run`` (default ``runs/<algo>_<task>_seed<seed>``, ignored by git):

* vectorised environments stepped on threads of this process (:class:`snake_gym.sb3.ThreadVecEnv`, ``--threads``
  of them, by default one per core; ``--vec-env subproc`` runs them in worker processes, SB3's
  ``SubprocVecEnv``, which trains the same parameters, and ``--vec-env dummy`` one after another in this
  process), seeded ``10 * seed + i``; evaluation every ``--eval-freq`` steps on a separate environment seeded
  ``900 + seed`` (training seeds stay below 1000: tuning uses 1000 up and the evaluation script 100000 up);
* checkpoints every ``--checkpoint-freq`` steps with the VecNormalize statistics beside them
  (``checkpoints/``), the best evaluated model (``best_model.zip``), CSV logs (and TensorBoard's where
  ``tensorboard`` is installed: ``pip install -e '.[train]'``), a progress bar (a line at every tenth of the steps where stderr is not a terminal);
* at the end, or on Ctrl-C: ``model.zip``, ``vecnormalize.pkl`` and ``metadata.json`` (command, seed, commit,
  steps, wall time, the hyperparameters, the last evaluation), ``learning_curve.csv`` and ``.png``;
* ``--resume CHECKPOINT.zip`` (or ``--resume latest``, the run's newest) carries on from a checkpoint (its
  VecNormalize statistics too) with its step count, up to the same total, keeping the learning curve up to
  the checkpoint and the earlier CSV log (``logs/progress_until_<steps>.csv``); a run killed outright
  (``kill -9``, a lost machine) loses only the steps since its last checkpoint.  Beside each checkpoint,
  ``rl_model_run_<steps>_steps.json`` keeps the run's clock, the steps and code of each part of it and
  every random stream (the worlds', the evaluation worlds', numpy's, Python's, torch's), so a resumed run
  counts the earlier time and draws on where the checkpoint left off (``metadata.json``: ``resumed_at``,
  ``segments``, ``earlier_wall_s``); the episodes under way at the checkpoint are not finished;
* every file is written to a temporary name and renamed into place (:mod:`snake_gym.atomic_files`), so a
  kill at any moment leaves no torn checkpoint, model or log of evaluations;
* ``--ship models/NAME`` copies the result into the project's model folder, where
  ``scripts/evaluate.py`` finds it (:mod:`snake_gym.learned`).
"""

from __future__ import annotations

import argparse
import shlex
import shutil
import sys
from pathlib import Path

from snake_gym.atomic_files import replacing
from snake_gym.provenance import commit
from snake_gym.training import (ALGOS, MAX_TRAINING_SEED, ROOT, SHIPPED_FILES, WORLDS_PER_SEED,
                                TrainingError, check_shippable, default_hyperparams, literal_or_word,
                                load_hyperparams, train)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--algo", choices=ALGOS, required=True)
    parser.add_argument("--env", required=True, help="a registered id, e.g. SnakeGym/PoleHeld-v2")
    parser.add_argument("--conf", help="rl-zoo3 YAML (default snake_gym/hyperparams/<algo>.yml)")
    parser.add_argument("--steps", type=int, help="total environment steps (default: the YAML's n_timesteps)")
    parser.add_argument("--seed", type=int, default=0, help="training seed, 0-89 (seeds stay below 1000)")
    parser.add_argument("--n-envs", type=int, help="vectorised environments, at most 10 (default: the YAML's, or one per core up to 10)")
    parser.add_argument("--vec-env", choices=("auto", "thread", "subproc", "dummy"), default="auto",
                        help="environments on threads of this process, in worker processes, or one after another "
                             "here (default: threads for more than one)")
    parser.add_argument("--threads", type=int, default=None,
                        help="threads of --vec-env thread (default: the cores this process may use)")
    parser.add_argument("--run", help="run folder (default runs/<algo>_<task>_seed<seed>)")
    parser.add_argument("--resume", help="a checkpoint .zip to carry on from, or 'latest': the run's newest")
    parser.add_argument("--eval-freq", type=int, default=10_000, help="evaluate every this many steps")
    parser.add_argument("--eval-episodes", type=int, default=5)
    parser.add_argument("--checkpoint-freq", type=int, default=20_000)
    parser.add_argument("--env-kwargs", nargs="+", default=[], metavar="KEY:VALUE",
                        help="environment arguments over the YAML's, as rl-zoo3 takes them (e.g. "
                             "hold_peak_cost_weight:2.0); values are Python literals")
    parser.add_argument("--ship", help="copy the result to this model folder (e.g. models/held_ppo)")
    args = parser.parse_args(argv)
    if not 0 <= args.seed <= MAX_TRAINING_SEED:
        parser.error(f"--seed must be in 0-{MAX_TRAINING_SEED}: training seeds 10*seed+i and 900+seed stay below 1000")
    if args.n_envs is not None and not 1 <= args.n_envs <= WORLDS_PER_SEED:
        parser.error(f"--n-envs must be in 1-{WORLDS_PER_SEED}: the worlds of seed k are seeded 10*k+i, apart from "
                     "seed k+1's")
    conf = Path(args.conf) if args.conf else default_hyperparams(args.algo)
    try:
        hp = load_hyperparams(conf, args.env)
        if args.ship:  # before the training, not after it
            check_shippable(args.ship, commit())
    except TrainingError as err:
        parser.error(str(err))
    for item in args.env_kwargs:
        key, sep, value = item.partition(":")
        if not sep:
            parser.error(f"--env-kwargs takes KEY:VALUE, got {item!r}")
        hp["env_kwargs"] = {**(hp.get("env_kwargs") or {}), key: literal_or_word(value)}
    run = Path(args.run) if args.run else ROOT / "runs" / f"{args.algo}_{args.env.split('/')[-1]}_seed{args.seed}"
    command = shlex.join(["python", "scripts/train.py", *(argv if argv is not None else sys.argv[1:])])
    try:
        meta = train(args.env, args.algo, hp, run, total_steps=args.steps, seed=args.seed, n_envs=args.n_envs,
                     vec_env=args.vec_env, num_threads=args.threads, eval_freq=args.eval_freq,
                     eval_episodes=args.eval_episodes,
                     checkpoint_freq=args.checkpoint_freq, resume=args.resume, command=command, conf_name=conf.name)
    except TrainingError as err:
        raise SystemExit(str(err)) from None
    print(f"{meta['steps']} steps in {meta['wall_s']:.0f} s; wrote {run}/model.zip, metadata.json"
          + (f" (resume: --resume {run}/checkpoints/<latest>.zip)" if meta["interrupted"] else ""))
    if args.ship:
        ship = Path(args.ship)
        ship.mkdir(parents=True, exist_ok=True)
        for name in SHIPPED_FILES:
            if (run / name).is_file():
                with replacing(ship / name) as tmp:
                    shutil.copy2(run / name, tmp)
        print(f"shipped to {ship}")


if __name__ == "__main__":
    main()
