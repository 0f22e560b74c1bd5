"""The display names of the policies and runs in the comparison's tables, each defined once.

The learned policies are named by :func:`snake_gym.learned.learned_name` (``learned: <folder>``), in every
table: the headline's, the main job's and the tables over runs.  The headline's generalist is the last of
:data:`SHIPPED_GENERALISTS` (:func:`headline_generalist`, ``learned: ppo_lstm_final``); :data:`GENERALIST` is
the one shipped first, ``learned: family_ppo``, whose rows the tables over runs keep.
The tables over runs that were written before this name was the only one (``docs/evaluation/generalist.json``
of 2026-12-18) call it ``learned: family PPO``; :func:`current_names` reads them under today's name.
"""

from __future__ import annotations

import json
from pathlib import Path

import snake_gym
from baselines import FAMILY_RHO, PAPER_BASELINES, SCHEDULED_NAME, SELECTED_BASELINES, named_baselines, scheduled_baselines
from snake_gym.learned import LEARNED_PREFIX, learned_name, named_learned_policies

#: The generalist's folder under ``models/``: where ``scripts/generalist.py ship`` puts the median run (issue
#: 24's five PPO runs; the campaign's runs ship to ``models/<variant>``).
GENERALIST_FOLDER = "family_ppo"
#: The first generalist's name in every table (the one shipped before the learners' campaign).
GENERALIST = learned_name(GENERALIST_FOLDER)
#: The generalists shipped to ``models/``, oldest first: the last is the headline's (its paired comparisons
#: are about it, :func:`snake_gym.comparison.paired.headline_pairs`); those before it stay in ``models/`` for
#: the tables over runs (the generalist page, the learners' table) and are left out of the headline
#: (:func:`headline_policies`).  A campaign's shipped run becomes the headline's by its folder's name appended
#: here (``scripts/generalist.py ship --variant`` says so), and the main job made again.
SHIPPED_GENERALISTS = (GENERALIST_FOLDER, "ppo_lstm_final")


def headline_generalist() -> str:
    """The headline's generalist by its name in the tables: the last of :data:`SHIPPED_GENERALISTS`."""
    return learned_name(SHIPPED_GENERALISTS[-1])


#: The best single fixed rho's row: one selection run's winner per run (:data:`baselines.FAMILY_RHO`).
FAMILY_NAME = FAMILY_RHO
#: The per-task fixed rho's row in the tables over runs: each selection run's winner on its own task.
PER_TASK_NAME = "fixed rho (per task)"
#: The specialists: shipped policies trained on one task each (the generalist's folder is not one).
SPECIALISTS = ("climb_ppo", "held_ppo", "taper_ppo", "widening_ppo", "widening_taper_ppo")
#: Names that earlier records gave a policy, and the policy's name today.
RENAMED = {"learned: family PPO": GENERALIST}


def run_name(seed: int, row: str = GENERALIST) -> str:
    """The name of training seed ``seed``'s run (a policy of one run) of the learned row ``row``: for the
    generalist ``family PPO seed <seed>``, else ``<row> seed <seed>``."""
    return f"family PPO seed {seed}" if row == GENERALIST else f"{row} seed {seed}"


def generalist_of(record: dict) -> str:
    """The learned row a table over runs is about: its record's ``generalist``, or :data:`GENERALIST` (a
    record made before a table could be of another row)."""
    return record.get("generalist", GENERALIST)


def current_names(record):
    """``record`` (a table's JSON, or any part of it) with every dictionary key that :data:`RENAMED` lists
    under its name today, and every key that holds one (``"<name>, <group>"``) likewise."""
    if isinstance(record, dict):
        return {_renamed(k): current_names(v) for k, v in record.items()}
    if isinstance(record, list):
        return [current_names(v) for v in record]
    return record


def _renamed(key):
    if not isinstance(key, str):
        return key
    for old, new in RENAMED.items():
        if key == old or key.startswith(old + ", "):
            return new + key[len(old):]
    return key


# ------------------------------------------------------------------------------------ the main job's policies
#: The baselines of the headline comparison, by their names in the tables: the best single fixed rho, the
#: per-task fixed rho (by success, the objective) and the paper's three controllers.
HEADLINE_BASELINES = (FAMILY_NAME, "most successful fixed rho", *PAPER_BASELINES)


def main_job_policies(models_dir) -> dict:
    """The policies the main job compares with ``--all`` and ``--full`` (``scripts/evaluate.py``), by name: the
    paper's three, the tuned fixed offsets (by return and by success), the family's single fixed rho, and the
    learned ones found under ``models_dir`` (the headline's policies among them); the scheduled rho once
    shipped (:func:`baselines.scheduled_baselines`)."""
    return named_baselines() | SELECTED_BASELINES | scheduled_baselines() | named_learned_policies(models_dir)


def is_generalist(folder) -> bool:
    """Whether the learned policy in ``folder`` was trained on the task family (its ``metadata.json`` names
    :data:`snake_gym.FAMILY_ID`, or an earlier version of it: :func:`~snake_gym.learned.current_env_id`) rather
    than on one task."""
    from snake_gym.learned import current_env_id

    env_id = json.loads((Path(folder) / "metadata.json").read_text()).get("env_id")
    return isinstance(env_id, str) and current_env_id(env_id) == snake_gym.FAMILY_ID


def headline_policies(models_dir) -> dict:
    """The policies of the headline comparison: the generalists found (``learned: <folder>``; none if there
    is none) but those a later one superseded (:data:`SHIPPED_GENERALISTS` before its last), the scheduled rho
    once shipped, then :data:`HEADLINE_BASELINES`."""
    every = main_job_policies(models_dir)
    superseded = {learned_name(folder) for folder in SHIPPED_GENERALISTS[:-1]} - {headline_generalist()}
    generalists = {name: entry for name, entry in every.items()
                   if name.startswith(LEARNED_PREFIX) and name not in superseded and is_generalist(entry.args[0])}
    scheduled = {SCHEDULED_NAME: every[SCHEDULED_NAME]} if SCHEDULED_NAME in every else {}
    return generalists | scheduled | {name: every[name] for name in HEADLINE_BASELINES}
