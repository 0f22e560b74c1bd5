"""The comparison over runs: the columns, the score matrices, the interval tables, the profiles and the
journals that the comparison's command lines (``scripts/generalist.py``, ``scripts/fixed_baselines.py``,
``scripts/evaluate.py``) are made of.

A comparison evaluates *rows* (a policy over runs: the generalist's training runs, a fixed baseline's
selection runs, a policy of one run) on *columns* (a task on seeds: the named contexts, their variants, the
family's splits), and scores each row by its ``runs x columns`` matrix of a run's mean over its episodes.
The figures are those of :mod:`snake_gym.stats` over runs.

* :mod:`~snake_gym.comparison.names`: each policy's display name, once (the headline's generalist
  is the last of ``SHIPPED_GENERALISTS``), and older records read under today's names;
* :mod:`~snake_gym.comparison.columns`: the columns (named contexts x variants x splits; the twice-duration
  rows from :meth:`~snake_gym.envs.context.ContextDistribution.scaled`) and the main job's tasks;
* :mod:`~snake_gym.comparison.runs`: the training runs (through the sweep's
  :class:`~snake_gym.sweep.store.TrialStore`), the fixed baselines' runs, the rows, the journalled
  evaluations and their fingerprints;
* :mod:`~snake_gym.comparison.scores`: the score matrices, the normalised return, the median run;
* :mod:`~snake_gym.comparison.tables`: the interval tables (groups, normalised return, probability of
  improvement, per context);
* :mod:`~snake_gym.comparison.plots`: the performance profiles and each run's success;
* :mod:`~snake_gym.comparison.targets`: issue 24's targets, as measured;
* :mod:`~snake_gym.comparison.generalist` and :mod:`~snake_gym.comparison.fixed`: the two tables over runs,
  each a record of matrices and the report derived from it.

Every record keeps the matrices its derived figures come from, and those figures are made from the record
alone (``tests/test_comparison.py`` makes the committed tables' figures again from their matrices).
"""

from snake_gym.comparison.columns import Column, columns, main_job_tasks, scaled_task
from snake_gym.comparison.names import (
           FAMILY_NAME,
           GENERALIST,
           PER_TASK_NAME,
           current_names,
)
from snake_gym.comparison.scores import median_run, score_matrices

__all__ = ["FAMILY_NAME", "GENERALIST", "PER_TASK_NAME", "Column", "columns", "current_names", "main_job_tasks",
           "median_run", "scaled_task", "score_matrices"]
