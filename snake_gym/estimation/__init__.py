"""Gait-parameter estimation: the EKF, a one-off least-squares fit, and running the filter over logs.

Nothing here needs MuJoCo, so it runs on logs from a real robot.
"""

from snake_gym.estimation.ekf import GaitEKF, GaitEstimate
from snake_gym.estimation.fit import GaitFit, fit_gait
from snake_gym.estimation.offline import load_joint_log, run_ekf_on_log, save_estimates

__all__ = ["GaitEKF", "GaitEstimate", "GaitFit", "fit_gait", "load_joint_log", "run_ekf_on_log", "save_estimates"]
