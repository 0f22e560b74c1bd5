"""Gait-parameter estimation: the EKF, a one-off least-squares fit, running the filter over logs, and the
monitors that watch its residuals for faulty encoders and divergence (:mod:`snake_gym.estimation.monitor`).

Nothing here needs MuJoCo, so it runs on logs from a real robot.
"""

from snake_gym.estimation.ekf import GaitEKF, GaitEstimate
from snake_gym.estimation.fit import GaitFit, fit_gait
from snake_gym.estimation.monitor import DivergenceMonitor, EncoderMonitor, FaultMonitorConfig
from snake_gym.estimation.offline import load_joint_log, run_ekf_on_log, save_estimates

__all__ = ["DivergenceMonitor", "EncoderMonitor", "FaultMonitorConfig", "GaitEKF", "GaitEstimate", "GaitFit", "fit_gait", "load_joint_log", "run_ekf_on_log", "save_estimates"]
