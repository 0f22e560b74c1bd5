"""Sweeps: many trainings and fixed-offset evaluations at once, on Ray (a local instance, or any cluster), with
the results merged into the evaluation's tables and plots.  ``scripts/sweep.py`` is the command line.

A sweep is a list of *trials*, each a JSON-able configuration that names what it runs:

* ``{"kind": "train", ...}`` (:func:`training_trials`): train one algorithm on one task from one seed with
  the hyperparameters of an rl-zoo3 entry and any overrides (:func:`snake_gym.training.train`), then
  evaluate the final model on that task over the evaluation seeds (:func:`snake_gym.evaluation.evaluate`).
  Trials that differ only in the training seed are one *policy* in the tables, its cells pooling the
  evaluation episodes of every seed.
* ``{"kind": "fixed_rho", ...}`` (:func:`grid_trials`): one point of the fixed-offset grid
  (:data:`baselines.TUNING_GRID`) on one task over the tuning seeds, as ``scripts/tune_fixed_offsets.py``
  runs them; the merged result is a ``fixed_offsets.json`` in that script's format.
* ``{"kind": "baseline", ...}`` (:func:`baseline_trials`): a hand-designed policy of :mod:`baselines` (by
  the name ``scripts/evaluate.py`` gives it, such as ``best fixed rho``) on one task over the same evaluation
  seeds, so that the trained policies' tables have the baselines beside them.

:func:`run_sweep` runs the trials and writes, in its output folder:

* ``trials/<id>.json``: one file per finished (or finally failed) trial: its configuration, status, attempts
  and their errors, the host and wall time, the code it ran (a digest of ``snake_gym`` and ``baselines``, and
  where the worker imported ``snake_gym`` from) and its episode records; written by the driver as each result
  comes in, whole or not at all.
* ``models/<id>/``: a training trial's model folder (``model.zip``, ``vecnormalize.pkl``, ``metadata.json``,
  ``learning_curve.csv``/``.png``), which ``scripts/evaluate.py --models <out>/models`` evaluates like any
  shipped policy (:mod:`snake_gym.learned`).
* the evaluation's files for the baseline and training trials (:mod:`snake_gym.report`), a row per policy:
  ``summary.md``, ``summary.csv``, ``summary.json``, ``episodes.csv`` (with the trial and training seed of
  every episode), ``bars.png``;
  ``trials.csv`` with every trial's configuration, status and headline figures; and, with grid trials,
  ``fixed_offsets.json`` and the grid's table in ``summary.md``.

**Where trials run.**  ``backend="ray"`` submits each trial as a Ray task with ``cpus_per_trial`` CPUs (and
``gpus_per_trial`` GPUs) reserved, so Ray runs as many at once as the cluster has room for; the results come
back to the driver through Ray's object store, so no storage shared between nodes is needed: the output
folder is the driver's.  With no ``address`` (and no ``RAY_ADDRESS`` in the environment) a local Ray is
started for the sweep and stopped after it; ``address="auto"`` joins the cluster running on this machine
(``ray start --head``), ``"ray://host:10001"`` or ``"host:6379"`` a remote one.  The nodes need the
package's dependencies installed; the package itself is either installed there too (the same version), or
shipped from the driver with ``ship_code=True`` (a ``runtime_env`` of ``py_modules``: ``snake_gym`` and
``baselines`` as the driver has them).  ``backend="serial"`` runs the trials one after another in this
process, with the same results (the sweep's measure of what Ray saves).

A trial trains with its environments in its own process, stepped on as many threads as it has CPUs
(``vec_env="thread"``, :class:`snake_gym.sb3.ThreadVecEnv`): the episodes, and so the trial's result, are the
same whatever the number of threads, and whatever runs beside it.

**Why Ray tasks and not Ray Tune.**  The trials are a fixed grid, with no search algorithm or early stopping
for Tune to add; results of about 220 kB come back through the object store without the shared storage a
multi-node Tune run needs; and the driver, which holds every result, keeps them in its own folder as they
arrive, so resuming needs only that folder.

**Resuming and failures.**  Every finished trial is in ``trials/``; running the same sweep again skips
those (their configuration names them: the id is a digest of it) and runs the rest, including the trials
that failed.  A trial whose code digest differs from the driver's is refused unless ``restart=True``
discards the folder's trials.  A trial that raises, or whose worker dies (a crash, a lost node), is
submitted again, up to ``retries`` more times; one that still fails is recorded with its errors and the
others go on.  A trial killed halfway starts again from its beginning, unless the sweep is ``resumable``
(``backend="serial"``): a training trial then trains in ``partial/<id>/run`` with a checkpoint every tenth of
its steps (the newest kept, with the run's clock, the steps and code of each part, and every random stream
beside it), goes on from the newest one when run again (or, stopped during its validation, from its whole
training), records where it was resumed (``training.resumed_at``, ``training.segments``) and counts the
earlier time in its wall time; the folder goes once its entry is saved.  A trial under way from other code
goes on only with ``keep_other_code``.
"""

from snake_gym.sweep.driver import run_sweep
from snake_gym.sweep.report import TRIAL_COLUMNS, fixed_offsets_record, write_report
from snake_gym.sweep.runners import RUNNERS, RayRunner, SerialRunner
from snake_gym.sweep.store import TrialStore
from snake_gym.sweep.trials import (KINDS, InjectedFailure, SweepError, baseline_policies, baseline_trials, grid_trials,
                                    parse_hp, parse_points, policy_label, run_trial, trial_id, training_trials)

__all__ = ["KINDS", "RUNNERS", "TRIAL_COLUMNS", "InjectedFailure", "RayRunner", "SerialRunner", "SweepError",
           "TrialStore", "baseline_policies", "baseline_trials", "fixed_offsets_record", "grid_trials", "parse_hp",
           "parse_points", "policy_label",
           "run_sweep", "run_trial", "trial_id", "training_trials", "write_report"]
