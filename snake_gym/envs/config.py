"""An environment's configuration, checked: :class:`EnvConfig`, what every snake_gym environment is built from
besides its contexts.

:meth:`EnvConfig.from_arguments` takes :class:`~snake_gym.envs.snake_pole_env.SnakePoleEnv`'s keyword arguments
(their names and meanings are that class's table), checks each (a ``ValueError`` naming the argument and its
range) and gathers them, with units in the field names: lengths in m, times in s, angles in rad.  The
environment keeps the config as ``env.unwrapped.config``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from snake_gym.control_loop import check_references
from snake_gym.envs.arguments import config_arg, int_arg, real_arg
from snake_gym.envs.randomization import DomainRandomization
from snake_gym.envs.reward import RewardWeights
from snake_gym.envs.success import SuccessCriteria
from snake_gym.robot import MAX_FRICTION, SnakeRobotConfig
from snake_gym.sensor_faults import SensorFaults
from snake_gym.sim import SimConfig
from snake_gym.world import (
    CONTROL_DT_S,
    ENCODER_NOISE_RANGE,
    MAX_CONTROL_DT_S,
    PHYSICS_DT_RANGE,
)

#: Default bounds of the offsets the normalised action maps to (rad).  They contain the paper's values in both
#: readings (rho_A = 0.1; rho_phi = 0.05 and 0.314) and, for ``phase_reference="command"``, phase steps up to
#: 8 rad/s at 20 Hz, beyond what the 2.2 rad/s servos can follow.
DEFAULT_MAX_RHO_A = 0.3
DEFAULT_MAX_RHO_PHI = 0.4
#: Placement phases an episode starts from, by default: ``k pi / n`` for a ``k`` drawn per reset (the motion
#: repeats with period pi in phi).  A finite set, so that each placement is solved once and then remembered.
DEFAULT_START_PHASES = 12
#: The largest placement phase taken (rad): at 1e15 rad the spacing of floats (0.125 rad) passes the phase step
#: between neighbouring joints (nu ~ 0.1-0.4 rad/joint), and the placement's helix degenerates.
MAX_START_PHASE_RAD = 1e6
#: The physics step the environments run at (s); ``control_dt`` must be a multiple of it.
PHYSICS_DT_S = SimConfig.__dataclass_fields__["physics_dt_s"].default
#: The reward weights' arguments, by :class:`~snake_gym.envs.reward.RewardWeights` field.
REWARD_WEIGHT_ARGUMENTS = ("climb_reward_weight", "grip_reward", "energy_cost_weight", "torque_cost_weight",
                           "hold_force_cost_weight", "hold_peak_cost_weight", "grip_slip_cost_weight", "goal_reward",
                           "fall_cost")
RENDER_MODES = ("human", "rgb_array")


def phase_arg(name: str, value) -> float:
    """A placement phase (rad) given as ``name``: finite and within :data:`MAX_START_PHASE_RAD`."""
    return real_arg(name, value, lambda v: abs(v) <= MAX_START_PHASE_RAD,
                    f"a phase within +-{MAX_START_PHASE_RAD:g} rad")


@dataclass(frozen=True)
class EnvConfig:
    """What an environment is built from besides its contexts, checked (:meth:`from_arguments`).

    Attributes:
        success: the goal's thresholds.
        robot: the robot, its friction set from the ``friction`` argument.
        phase_reference: what the phase offset is added to (``"estimate"`` or ``"command"``).
        amplitude_reference: what the amplitude offset is added to (``"estimate"`` or ``"placement"``).
        max_rho_a_rad: the amplitude offset at action +-1 (rad).
        max_rho_phi_rad: the phase offset at action +-1 (rad).
        reward_weights: the reward's weights.
        randomization: domain randomisation, or None.
        start_phase_rad: a fixed placement phase (rad), or None to draw one of ``n_start_phases``.
        n_start_phases: placement phases ``k pi / n`` drawn from.
        encoder_noise_rad: the encoders' noise (rad, standard deviation).
        control_dt_s: the control period (s).
        physics_dt_s: MuJoCo's step (s).
        sensor_faults: faults of the joint feedback, or None.
        fault_detection: whether the loop handles faulty feedback.
        render_mode: None, ``"rgb_array"`` or ``"human"``.
        width_px: the frame's width (pixels).
        height_px: the frame's height (pixels).
    """

    success: SuccessCriteria
    robot: SnakeRobotConfig
    phase_reference: str
    amplitude_reference: str
    max_rho_a_rad: float
    max_rho_phi_rad: float
    reward_weights: RewardWeights
    randomization: DomainRandomization | None
    start_phase_rad: float | None
    n_start_phases: int
    encoder_noise_rad: float
    control_dt_s: float
    physics_dt_s: float
    sensor_faults: SensorFaults | None
    fault_detection: bool
    render_mode: str | None
    width_px: int
    height_px: int

    @classmethod
    def from_arguments(cls, *, success_climb: float = 0.15, success_margin: float = 0.0,
                       resume_climb: float = 0.02, max_safe_hold_force: float | None = None,
                       max_grip_slip: float = 0.03, friction: float = 1.0, phase_reference: str = "estimate",
                       amplitude_reference: str = "estimate", max_rho_a: float = DEFAULT_MAX_RHO_A,
                       max_rho_phi: float = DEFAULT_MAX_RHO_PHI, domain_randomization=False,
                       start_phase: float | None = None, n_start_phases: int = DEFAULT_START_PHASES,
                       encoder_noise: float = 0.01, control_dt: float = CONTROL_DT_S,
                       physics_dt: float = PHYSICS_DT_S, robot=None, sensor_faults=None,
                       fault_detection: bool = True, render_mode: str | None = None, width: int = 480,
                       height: int = 480, climb_reward_weight: float | None = None,
                       grip_reward: float | None = None, energy_cost_weight: float | None = None,
                       torque_cost_weight: float | None = None, hold_force_cost_weight: float | None = None,
                       hold_peak_cost_weight: float | None = None, grip_slip_cost_weight: float | None = None,
                       goal_reward: float | None = None, fall_cost: float | None = None) -> EnvConfig:
        """The config of :class:`~snake_gym.envs.snake_pole_env.SnakePoleEnv`'s keyword arguments (its table),
        each checked.

        Raises:
            ValueError: an argument out of its range (the message names it).
            TypeError: an argument it does not take.
        """
        given = locals()
        reward_weights = {name: given[name] for name in REWARD_WEIGHT_ARGUMENTS}
        success = SuccessCriteria(climb_m=success_climb, past_change_m=success_margin, resume_climb_m=resume_climb,
                                  max_hold_force_n=max_safe_hold_force, max_grip_slip_m=max_grip_slip)
        friction = real_arg("friction", friction, lambda v: 0 < v <= MAX_FRICTION, f"in (0, {MAX_FRICTION:g}]")
        check_references(phase_reference, amplitude_reference)
        max_rho_a = real_arg("max_rho_a", max_rho_a, lambda v: 0 < v <= 1.0, "in (0, 1] rad")
        max_rho_phi = real_arg("max_rho_phi", max_rho_phi, lambda v: 0 < v <= np.pi, "in (0, pi] rad")
        encoder_noise = real_arg("encoder_noise", encoder_noise, *ENCODER_NOISE_RANGE)
        physics_dt = real_arg("physics_dt", physics_dt, *PHYSICS_DT_RANGE)
        control_dt = real_arg("control_dt", control_dt,
                              lambda v: 0 < v <= MAX_CONTROL_DT_S and abs(v / physics_dt - round(v / physics_dt)) < 1e-6,
                              f"a multiple of the {physics_dt} s physics step, at most {MAX_CONTROL_DT_S:g} s")
        n_start_phases = int_arg("n_start_phases", n_start_phases, lambda v: v >= 1, "a positive integer")
        if start_phase is not None:
            start_phase = phase_arg("start_phase", start_phase)
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(f"render_mode must be None or one of {list(RENDER_MODES)}, got {render_mode!r}")
        width = int_arg("width", width, lambda v: v > 0, "a positive number of pixels")
        height = int_arg("height", height, lambda v: v > 0, "a positive number of pixels")
        if domain_randomization is True:
            domain_randomization = DomainRandomization()
        elif domain_randomization is False:
            domain_randomization = None
        elif not isinstance(domain_randomization, (DomainRandomization, dict, type(None))):
            raise ValueError(f"domain_randomization must be a bool, a DomainRandomization or a dict of its "
                             f"fields, got {domain_randomization!r}")
        randomization = config_arg("domain_randomization", domain_randomization, DomainRandomization)
        robot = config_arg("robot", robot, SnakeRobotConfig) or SnakeRobotConfig()
        sensor_faults = config_arg("sensor_faults", sensor_faults, SensorFaults)
        if not isinstance(fault_detection, (bool, np.bool_)):
            raise ValueError(f"fault_detection must be True or False, got {fault_detection!r}")
        weights = RewardWeights(**{k: v for k, v in reward_weights.items() if v is not None})
        return cls(success=success, robot=dataclasses.replace(robot, friction=friction), phase_reference=phase_reference,
                   amplitude_reference=amplitude_reference, max_rho_a_rad=max_rho_a, max_rho_phi_rad=max_rho_phi,
                   reward_weights=weights, randomization=randomization, start_phase_rad=start_phase,
                   n_start_phases=n_start_phases, encoder_noise_rad=encoder_noise, control_dt_s=control_dt,
                   physics_dt_s=physics_dt, sensor_faults=sensor_faults, fault_detection=bool(fault_detection),
                   render_mode=render_mode, width_px=width, height_px=height)

    def start_phases(self) -> list[float]:
        """The placement phases (rad) a reset draws from: ``[start_phase_rad]``, or ``k pi / n_start_phases``."""
        if self.start_phase_rad is not None:
            return [self.start_phase_rad]
        return [k * np.pi / self.n_start_phases for k in range(self.n_start_phases)]


__all__ = ["DEFAULT_MAX_RHO_A", "DEFAULT_MAX_RHO_PHI", "DEFAULT_START_PHASES", "MAX_START_PHASE_RAD", "PHYSICS_DT_S",
           "REWARD_WEIGHT_ARGUMENTS", "RENDER_MODES", "EnvConfig", "phase_arg"]
