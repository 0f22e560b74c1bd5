"""The snake_gym environment: one class for every pole, EKF estimate in, gait offsets out.

:class:`SnakePoleEnv` wraps a :class:`~snake_gym.sim.SnakePoleSim` and its control loop
(:class:`~snake_gym.control_loop.GaitControlLoop`, with the :class:`~snake_gym.estimation.GaitEKF`; the paper
experiments run the same loop) into a Gymnasium environment.  Each step is one control period (20 Hz by
default), exactly the loop the paper's robot runs: the action's offsets are added to the filter's current estimate to make the commanded
gait, the servos hold it for a period, the encoders report the joint angles, the filter updates, and the
observation is the new estimate.  The paper's controllers are constant actions of this interface
(:meth:`SnakePoleEnv.action_from_offsets`), so they and learned policies are compared on equal terms.

What an episode climbs is its *context* (:mod:`snake_gym.envs.context`: the pole, the hold, the duration),
drawn per reset from the environment's ``contexts``: the family's training distribution
(``SnakeGym/PoleFamily-v0``), a test split, or one of the nine named tasks (six on a pole, three inside a pipe).  The task ids' classes
(``pole_climb.py``, ``pole_transition.py``, ``pole_taper.py``, ``pole_held.py``) only turn their arguments into
a context; their docstrings are the tasks' manuals.  Success is in ``success.py``, the reward in ``reward.py``,
domain randomisation in ``randomization.py``.
"""

from __future__ import annotations

import collections
import dataclasses
import math
import os
import sys
import warnings

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from snake_gym.control_loop import GaitControlLoop, check_references
from snake_gym.envs.arguments import config_arg, int_arg, real_arg
from snake_gym.envs.context import (
    NAMED_CONTEXTS,
    ContextDistribution,
    EpisodeContext,
    context_distribution,
    episode_context,
)
from snake_gym.envs.randomization import DomainRandomization
from snake_gym.envs.reward import (
    REWARD_TERMS,
    RewardWeights,
    reward_terms,
    servo_effort,
)
from snake_gym.envs.success import Goal, SuccessCriteria
from snake_gym.estimation.ekf import GaitEKF, GaitEstimate
from snake_gym.robot import MAX_FRICTION, SnakeRobotConfig
from snake_gym.sensor_faults import SensorFaults
from snake_gym.sim import SimConfig, SnakePoleSim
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


def _phase_arg(name: str, value) -> float:
    """A placement phase (rad) given as ``name``: finite and within :data:`MAX_START_PHASE_RAD`."""
    return real_arg(name, value, lambda v: abs(v) <= MAX_START_PHASE_RAD,
                    f"a phase within +-{MAX_START_PHASE_RAD:g} rad")


#: How many worlds (pole, hold, start) an environment keeps built, with their placements and settled states,
#: for the contexts it draws again: a world costs about 1 MB, and rebuilding one about 20 ms plus its placement.
WORLD_CACHE_SIZE = 32

#: Observation layout: ``(name, unit)`` per element, in order (the class docstring has the table).
OBSERVATION_ELEMENTS = (
    ("sin(phi_est)", "-"), ("cos(phi_est)", "-"), ("A_est", "rad"), ("nu_est", "rad/joint"),
    ("phi_dot_est", "rad/s"), ("A_dot_est", "rad/s"), ("nu_dot_est", "rad/joint/s"),
    ("std phi", "rad"), ("std A", "rad"), ("std nu", "rad/joint"),
    ("std phi_dot", "rad/s"), ("std A_dot", "rad/s"), ("std nu_dot", "rad/joint/s"),
    ("phi_cmd - phi_est", "rad"), ("A_cmd - A_est", "rad"),
    ("last action[0]", "-"), ("last action[1]", "-"),
)


#: The physics step the environments run at (s); ``control_dt`` must be a multiple of it.
PHYSICS_DT_S = SimConfig.__dataclass_fields__["physics_dt_s"].default


def _feedback_info(loop_step) -> dict:
    """The feedback faults of a control period (none at reset)."""
    if loop_step is None:
        return {"sample_dropped": False, "encoders_left_out": (), "update_refused": False,
                "estimator_reset": False, "feedback_delay_periods": 0}
    return {"sample_dropped": loop_step.sample_dropped, "encoders_left_out": loop_step.encoders_left_out,
            "update_refused": loop_step.update_refused, "estimator_reset": loop_step.estimator_reset,
            "feedback_delay_periods": loop_step.feedback_delay_periods}


class SnakePoleEnv(gym.Env):
    """A snake robot on a pole, controlled in gait space: ``SnakeGym/PoleFamily-v0``, and every task.

    ## Description

    At each reset a context (:class:`~snake_gym.envs.context.EpisodeContext`: the pole's profile, a hold by a
    person's hand or a vise, the episode's duration, where the robot starts) is drawn from ``contexts`` with
    ``self.np_random``, its world is built (or taken from a cache of the last 32, with their placements and
    settled states), and ``info["context"]`` reports it.  ``reset(options={"context": c})`` plays one context
    instead; with the same seed it plays a named task's episode bit for bit.  Nothing in the observation says
    which context it is: a policy must read the pole from the estimated gait.

    ## Action Space

    ``Box(-1, 1, (2,), float32)``, mapped linearly to gait offsets (rad) added to the filter's estimate:

    | index | meaning | min | max | unit |
    |---|---|---|---|---|
    | 0 | amplitude offset ``rho_A``: commanded ``A = A_ref + rho_A`` (> 0 squeezes the pole) | -max_rho_a | max_rho_a | rad |
    | 1 | phase offset ``rho_phi``: commanded ``phi = phi_ref + rho_phi`` (> 0 rolls up) | -max_rho_phi | max_rho_phi | rad |

    ``phi_ref`` is set by ``phase_reference``: ``"estimate"`` (default) is the filter's ``phi_est``, the
    paper's position compliance (eq. 19): the robot pushes only as far ahead of where it is as the offset says,
    and stops when held.  ``"command"`` is the previous commanded phase: the phase then advances whatever the
    world does, at the velocity ``rho_phi / control_dt`` (the ``control_dt`` argument: ``rho_phi`` per step,
    scaled by ``dt / control_dt`` when a drawn feedback rate changes the period), the paper's open-loop phase
    velocity of experiment IV-A (1 rad/s is ``rho_phi = 0.05`` at the default 20 Hz).  ``nu`` is held at the
    placement gait's.  ``A_ref`` is set by ``amplitude_reference``: ``"estimate"`` (default) is the filter's
    ``A_est``, the paper's curvature compliance (eq. 18); ``"placement"`` is the amplitude the robot was placed
    with, so the commanded amplitude is fixed whatever the world does (true open loop, with
    ``phase_reference="command"``).  Use :meth:`action_from_offsets` and :meth:`offsets_from_action` to work in
    radians; the paper's controllers are constant actions:

    * curvature compliance + open-loop phase (IV-A): ``phase_reference="command"``,
      ``action_from_offsets(PAPER_RHO_A, 1.0 * env.control_dt)``;
    * curvature + position compliance (IV-B): ``phase_reference="estimate"``,
      ``action_from_offsets(PAPER_RHO_A, PAPER_RHO_PHI)``.

    An action outside ``[-1, 1]`` is clipped (``info["action_clipped"]`` counts the clipped elements); a NaN
    or infinite one raises ``ValueError``.  The commanded amplitude always follows the latest estimate; should
    the filter map its estimate to a twin of the shape (only near ``A = 0`` or ``|nu| = pi/2``, a robot that
    has straightened or let go; ``info["twin_mapped"]``), the commands simply go on from the new estimate.

    ## Observation Space

    ``Box(low, high, (17,), float64)``, all from the robot's own joint encoders through the gait EKF (nothing
    privileged; simulator truth is in ``info``).  Bounds where they are exact: [-1, 1] for 0, 1, 15, 16;
    ``A_est >= 0`` and ``|nu_est| <= pi/2`` (the filter's canonical domain); standard deviations >= 0; none on
    the rates and leads:

    | index | meaning | unit |
    |---|---|---|
    | 0, 1 | sin, cos of the estimated temporal position ``phi_est`` (it grows without bound) | - |
    | 2 | estimated amplitude ``A_est`` | rad |
    | 3 | estimated spatial frequency ``nu_est`` | rad/joint |
    | 4, 5, 6 | estimated rates of ``phi``, ``A``, ``nu`` | per s |
    | 7 - 12 | the filter's standard deviation of each of the six above (``phi, A, nu`` and rates) | as above |
    | 13 | ``phi_cmd - phi_est``: how far the last commanded phase leads the estimate | rad |
    | 14 | ``A_cmd - A_est``: the last commanded squeeze, against the updated estimate | rad |
    | 15, 16 | the last action (normalised; zeros after reset) | - |

    ## Rewards

    Nine terms (:data:`~snake_gym.envs.reward.REWARD_TERMS`), each in ``info`` and summing to the reward:
    climb, grip, energy, torque, hold, hold peak, grip slip, goal (paid once, when the goal is reached) and
    fall (charged once, on the step the robot falls); formulas, units and weights: :mod:`snake_gym.envs.reward`.
    The goal and fall terms make the return rank policies as success does.

    ## Starting State

    The robot is placed wrapped round the pole at a temporal position ``k pi / n_start_phases``, ``k`` drawn
    from ``self.np_random`` (or ``start_phase``, or ``options={"start_phase": phi0}`` for one reset), with its
    head at the bottom, and settles for 1 s (:class:`~snake_gym.sim.SnakePoleSim`; the settled state is
    remembered per phase, so later resets at that phase restore it, with identical results).  The filter starts at the
    placement gait with zero rates.  The encoder noise is seeded from ``self.np_random``; with
    ``domain_randomization`` the world is drawn anew, also from it.

    ## Episode End

    Terminated when the robot has fallen (a link touches the ground, or no link has touched the pole for
    0.25 s; ``info["fell"]``), when the physics diverged (``info["sim_unstable"]``) or when the filter failed
    (``info["estimator_failed"]``), never by an exception.  Truncated when the simulated time reaches
    the context's ``duration_s`` (``env.unwrapped.episode_duration``, s): the environment keeps its own time
    limit, in simulated seconds rather than steps, so that it means the same at every feedback rate; the
    registered ids have no ``max_episode_steps``, and time is not in the observation (the family draws the
    duration, so that no policy can learn one time limit).

    ## Success

    ``info["is_success"]`` (:mod:`snake_gym.envs.success`): the context's goal has been reached (past the
    pole's changes; climbing on after a hold's release, within the hand's limits; on a constant pole without a
    hold, a climb of ``success_climb``) and the robot has not fallen; its value at the episode's last step is
    the episode's.  Reaching the goal and then letting go is a failure.  ``info["goal_reached"]`` is the goal
    alone.

    ## Info

    The same keys at reset and at every step (simulator truth and bookkeeping, never in the observation):
    ``time`` (s), ``com_height`` (m above the ground), ``climb_height`` (m since reset), ``holding_force``
    (N, 0 when not held; for a person's hand the force the arm supplies, which the person feels),
    ``holding_torque`` (N m), ``hold_slip`` and ``hold_twist`` (m and rad the module has slipped along and
    turned about its axis in a person's grip since it closed; 0 for a vise), ``arm_displacement`` (m the
    person's palm has been pushed), ``held`` (the hand held the robot during this step;
    still True on the step that ends at the release time), ``contact_normal_force``
    (N, robot on pole), ``max_motor_torque`` (N m), ``motor_energy`` (N^2 m^2 s: the step's squared motor
    torques times its length, what the energy term weighs) and ``servo_saturation`` (s: the servos' mean
    saturation times the step's length, what the torque term weighs), ``rho_a``, ``rho_phi`` (rad, the offsets applied),
    ``alpha_cmd`` (the commanded gait), ``nis`` (the filter's normalised innovation squared), ``twin_mapped``,
    ``action_clipped`` (int), ``joint_targets_clipped`` (int: joints whose commanded angle lay beyond the +-pi/2
    range and was clipped to it; the command law does not clamp the amplitude, so a command past the range
    flattens the crests of the sine joint by joint, as the servos would), ``settle_drop`` (m the robot slid
    while settling; ``reset`` also warns above 2 cm), ``on_ground_at_start`` (it slid to the ground while
    settling, for instance at too low a friction: the first step then ends the episode as fallen),
    ``is_success``, ``fell``, ``sim_unstable`` (with a ``RuntimeWarning`` that names MuJoCo's warnings),
    ``physics_warnings`` (MuJoCo's warnings since reset, such as ``"BADQACC x1 (last at DOF 6)"``; ``""``
    when none), ``estimator_failed``, the feedback's faults (``sample_dropped``:
    the filter predicted through a lost sample; ``encoders_left_out``: the joints whose encoders the filter's
    update left out, from their readings and residuals; ``update_refused``: the update's NIS was beyond belief
    and the filter kept its prediction; ``estimator_reset``: a second of refused updates, the filter had diverged
    and was re-initialised at the commanded gait; ``feedback_delay_periods``: how old the angles were), the reward
    terms (0 at reset and on a step that ends in ``sim_unstable`` or ``estimator_failed``), ``context`` (the
    episode's :class:`~snake_gym.envs.context.EpisodeContext`), ``goal_reached``, and the hold's record:
    ``peak_holding_force`` (N, the largest force the hand has felt), ``peak_grip_slip`` (m) and ``hold_start``
    (s; None without a hold).  On a ``sim_unstable`` or ``estimator_failed`` step the truth entries are those of the step before.

    ## Arguments (common to every task, but ``contexts``)

    | name | type | default | meaning |
    |---|---|---|---|
    | ``contexts`` | str, :class:`~snake_gym.envs.context.ContextDistribution`, :class:`~snake_gym.envs.context.EpisodeContext` or dict | ``"train"`` | where episodes come from: ``"train"``, ``"test_interpolation"``, ``"test_extrapolation"``, ``"test_pipe"`` (the family's splits), a named task (``"PoleClimb"``, ...), a distribution, or one context |
    | ``success_climb``, ``success_margin``, ``resume_climb``, ``max_safe_hold_force``, ``max_grip_slip`` | float | 0.15, 0.0, 0.02, None, 0.03 | the goal's thresholds (:class:`~snake_gym.envs.success.SuccessCriteria`) |
    | ``friction`` | float | 1.0 | sliding friction of modules on the pole or pipe wall (in (0, 10]) |
    | ``phase_reference`` | str | ``"estimate"`` | what the phase offset is added to: ``"estimate"`` or ``"command"`` |
    | ``amplitude_reference`` | str | ``"estimate"`` | what the amplitude offset is added to: ``"estimate"`` or ``"placement"`` |
    | ``max_rho_a``, ``max_rho_phi`` | float | 0.3, 0.4 | offsets (rad) at action +-1 |
    | ``climb_reward_weight``, ``grip_reward``, ``energy_cost_weight``, ``torque_cost_weight``, ``hold_force_cost_weight``, ``hold_peak_cost_weight``, ``grip_slip_cost_weight``, ``goal_reward``, ``fall_cost`` | float | see :class:`~snake_gym.envs.reward.RewardWeights` | reward weights |
    | ``domain_randomization`` | bool, :class:`~snake_gym.envs.randomization.DomainRandomization` or dict | False | ``True``: the default ranges; a dict sets some fields (the others keep their defaults); a drawn value replaces ``friction``, ``encoder_noise``, ``control_dt`` (its absolute ranges, not scale factors) |
    | ``start_phase`` | float or None | None | fixed placement phase (rad, within +-1e6); None draws one of ``n_start_phases`` |
    | ``n_start_phases`` | int | 12 | placement phases ``k pi / n`` to draw from |
    | ``encoder_noise`` | float | 0.01 | encoder noise standard deviation (rad, > 0; the filter assumes it) |
    | ``control_dt`` | float | 0.05 | control period (s), a multiple of the physics step, at most 1 s |
    | ``physics_dt`` | float | 0.0025 | MuJoCo's step (s); 2.5 ms is the converged coarsest (docs/speed.md): a finer one checks that a result is not a simulator artefact |
    | ``robot`` | :class:`~snake_gym.robot.SnakeRobotConfig` or dict | default | the robot (``friction`` overrides its own) |
    | ``sensor_faults`` | :class:`~snake_gym.sensor_faults.SensorFaults`, dict or None | None | faults of the joint feedback (dropped samples, stuck and dead encoders, latency, a corrupted stream) and how the loop handles them (:mod:`snake_gym.sensor_faults`) |
    | ``fault_detection`` | bool | True | the loop's handling of faulty feedback (:mod:`snake_gym.estimation.monitor`); False feeds every reading to the filter as it is (a NaN then fails it) |
    | ``render_mode`` | str or None | None | ``"rgb_array"`` (headless with ``MUJOCO_GL=egl``) or ``"human"`` |
    | ``width``, ``height`` | int | 480, 480 | frame size (pixels) |

    The configuration arguments (``domain_randomization``, ``robot``, ``sensor_faults``, and the tasks' ``hold`` and ``hand``) also take
    plain dicts of their dataclass's fields (lists for ranges), so that a YAML or JSON config can carry them:
    ``gym.make(id, robot={"kp_nm_per_rad": 5.0}, domain_randomization={"friction": [0.5, 1.5]})``; a key the
    dataclass has no field for is a ``ValueError`` that lists the fields.

    ``env.unwrapped.model`` and ``env.unwrapped.data`` are the MuJoCo model and data (another world's at a
    reset that draws another context, rebuilt at each reset when the world is randomised),
    ``env.unwrapped.sim`` the :class:`~snake_gym.sim.SnakePoleSim`, ``env.unwrapped.context`` the episode's
    context,
    ``env.unwrapped.dt`` the current control period (s) and ``env.unwrapped.control_dt`` the one asked for.
    ``metadata["render_fps"]`` follows the current period; a video recorder that reads it once (Gymnasium's
    ``RecordVideo``) keeps the first episode's rate, and the ``"human"`` viewer reopens when a drawn world
    rebuilds the model.

    ## Version History

    * ``SnakeGym/PoleFamily-v0``: initial release.  The six task ids went to v1 with it (their version
      histories say what changed: the success criterion and the reward's goal and fall terms).
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 20}

    def __init__(self, contexts="train", *, success_climb: float = 0.15, success_margin: float = 0.0,
                 resume_climb: float = 0.02, max_safe_hold_force: float | None = None, max_grip_slip: float = 0.03,
                 friction: float = 1.0,
                 phase_reference: str = "estimate", amplitude_reference: str = "estimate",
                 max_rho_a: float = DEFAULT_MAX_RHO_A,
                 max_rho_phi: float = DEFAULT_MAX_RHO_PHI, climb_reward_weight: float | None = None,
                 grip_reward: float | None = None, energy_cost_weight: float | None = None,
                 torque_cost_weight: float | None = None, hold_force_cost_weight: float | None = None,
                 hold_peak_cost_weight: float | None = None, grip_slip_cost_weight: float | None = None,
                 goal_reward: float | None = None, fall_cost: float | None = None,
                 domain_randomization: bool | DomainRandomization = False, start_phase: float | None = None,
                 n_start_phases: int = DEFAULT_START_PHASES, encoder_noise: float = 0.01,
                 control_dt: float = CONTROL_DT_S, physics_dt: float = PHYSICS_DT_S,
                 robot: SnakeRobotConfig | None = None, sensor_faults: SensorFaults | None = None,
                 fault_detection: bool = True,
                 render_mode: str | None = None, width: int = 480, height: int = 480):
        self.contexts: ContextDistribution = context_distribution(contexts)
        self.success = SuccessCriteria(climb_m=success_climb, past_change_m=success_margin,
                                       resume_climb_m=resume_climb, max_hold_force_n=max_safe_hold_force,
                                       max_grip_slip_m=max_grip_slip)
        friction = real_arg("friction", friction, lambda v: 0 < v <= MAX_FRICTION, f"in (0, {MAX_FRICTION:g}]")
        check_references(phase_reference, amplitude_reference)
        self.phase_reference = phase_reference
        self.amplitude_reference = amplitude_reference
        self.max_rho_a = real_arg("max_rho_a", max_rho_a, lambda v: 0 < v <= 1.0, "in (0, 1] rad")
        self.max_rho_phi = real_arg("max_rho_phi", max_rho_phi, lambda v: 0 < v <= np.pi, "in (0, pi] rad")
        encoder_noise = real_arg("encoder_noise", encoder_noise, *ENCODER_NOISE_RANGE)
        physics_dt = real_arg("physics_dt", physics_dt, *PHYSICS_DT_RANGE)
        control_dt = real_arg("control_dt", control_dt,
                              lambda v: 0 < v <= MAX_CONTROL_DT_S and abs(v / physics_dt - round(v / physics_dt)) < 1e-6,
                              f"a multiple of the {physics_dt} s physics step, at most {MAX_CONTROL_DT_S:g} s")
        self.n_start_phases = int_arg("n_start_phases", n_start_phases, lambda v: v >= 1, "a positive integer")
        if start_phase is not None:
            start_phase = _phase_arg("start_phase", start_phase)
        self.start_phase = start_phase
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of {self.metadata['render_modes']}, "
                             f"got {render_mode!r}")
        self.render_mode = render_mode
        self.width = int_arg("width", width, lambda v: v > 0, "a positive number of pixels")
        self.height = int_arg("height", height, lambda v: v > 0, "a positive number of pixels")
        if domain_randomization is True:
            domain_randomization = DomainRandomization()
        elif domain_randomization is False:
            domain_randomization = None
        elif not isinstance(domain_randomization, (DomainRandomization, dict, type(None))):
            raise ValueError(f"domain_randomization must be a bool, a DomainRandomization or a dict of its "
                             f"fields, got {domain_randomization!r}")
        self.randomization: DomainRandomization | None = config_arg("domain_randomization", domain_randomization,
                                                                    DomainRandomization)
        robot = config_arg("robot", robot, SnakeRobotConfig)
        self.sensor_faults: SensorFaults | None = config_arg("sensor_faults", sensor_faults, SensorFaults)
        if not isinstance(fault_detection, (bool, np.bool_)):
            raise ValueError(f"fault_detection must be True or False, got {fault_detection!r}")
        weights = {k: v for k, v in dict(climb_reward_weight=climb_reward_weight, grip_reward=grip_reward,
                                         energy_cost_weight=energy_cost_weight,
                                         torque_cost_weight=torque_cost_weight,
                                         hold_force_cost_weight=hold_force_cost_weight,
                                         hold_peak_cost_weight=hold_peak_cost_weight,
                                         grip_slip_cost_weight=grip_slip_cost_weight,
                                         goal_reward=goal_reward, fall_cost=fall_cost).items() if v is not None}
        self.reward_weights = RewardWeights(**weights)

        robot = robot if robot is not None else SnakeRobotConfig()
        fixed = self.contexts.fixed_worlds()
        #: The world the environment starts in: a fixed distribution's (first) world, else PoleClimb's.
        first = fixed[0] if fixed else NAMED_CONTEXTS["PoleClimb"].context
        #: What every world shares (the robot, rates, noise); each context sets the pole, hold, start and nu.
        self._nominal = self._world_key(SimConfig(robot=dataclasses.replace(robot, friction=friction),
                                                  pole=first.pole, control_dt_s=control_dt, physics_dt_s=physics_dt,
                                                  encoder_noise_rad=encoder_noise), first)
        #: The control period asked for (s); :attr:`dt` is the current one, which a drawn feedback rate changes.
        self.control_dt = control_dt
        self._worlds: collections.OrderedDict[SimConfig, SnakePoleSim] = collections.OrderedDict()
        #: How many built worlds the cache keeps (:data:`WORLD_CACHE_SIZE`; a vector env of many worlds keeps
        #: fewer a world).  Which worlds are cached never changes an episode, only the time a reset takes.
        self.world_cache_size = WORLD_CACHE_SIZE
        #: The context of the current episode (before the first reset: the starting world's).
        self.context: EpisodeContext = first
        #: The current episode's time limit (s): its context's ``duration_s``; before the first reset, the fixed
        #: context's, or the mean of 64 draws of a drawing distribution (a rough cost of an episode).
        self.episode_duration = first.duration_s if fixed else float(np.mean(
            [self.contexts.sample(np.random.default_rng(k)).duration_s for k in range(64)]))
        # Every phase a reset may start from is solved now for each fixed world, so that no seed can make
        # reset() fail later (and each placement is then remembered).  A drawing distribution's worlds are
        # known to wrap at every phase from the shipped table (snake_gym.envs.context).
        for world in fixed or (first,):
            sim = self._sim_for(self._world_key(self._nominal, world), context=world)
            for phi0 in self._start_phases():
                try:
                    sim.check_placement(phi0)
                except ValueError as err:
                    raise ValueError(self._placement_error(world, f"at start phase {phi0:.3f} rad: {err}")) from None
        self.sim = self._sim_for(self._nominal, context=first)
        if self.randomization is not None and self.randomization.pole_diameter is not None:
            self._check_pole_randomization(self.randomization.pole_diameter, fixed)
        try:
            self.loop = GaitControlLoop(self.sim, phase_reference=phase_reference,
                                        amplitude_reference=amplitude_reference, sensor_faults=self.sensor_faults,
                                        fault_detection=bool(fault_detection))
        except ValueError as err:
            raise ValueError(f"sensor_faults: {err}") from None
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / self.dt))}

        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        # Bounds where they are exact (sin, cos; A >= 0 and |nu| <= pi/2 in the filter's canonical domain;
        # standard deviations >= 0; the last action), none on rates and leads.
        low = np.full(len(OBSERVATION_ELEMENTS), -np.inf)
        high = np.full(len(OBSERVATION_ELEMENTS), np.inf)
        low[[0, 1, 15, 16]], high[[0, 1, 15, 16]] = -1.0, 1.0
        low[2], low[3], high[3] = 0.0, -np.pi / 2, np.pi / 2
        low[7:13] = 0.0
        self.observation_space = spaces.Box(low, high, dtype=np.float64)

        self._renderer = None
        self._viewer = None
        self._camera = None
        self._last_action = np.zeros(2)
        self._obs = np.zeros(self.observation_space.shape)
        self._info: dict = {}
        self._on_ground_at_start = False

    # ---------------------------------------------------------------------------------------- user helpers
    @property
    def model(self) -> mujoco.MjModel:
        """The current world's MuJoCo model (another object after a reset that builds or takes another world)."""
        return self.sim.model

    @property
    def data(self) -> mujoco.MjData:
        """The current world's MuJoCo data (another object after a reset that builds or takes another world)."""
        return self.sim.data

    @property
    def ekf(self) -> GaitEKF:
        """The gait filter (built from the nominal encoder noise; it keeps assuming it in a drawn world)."""
        return self.loop.ekf

    @property
    def _estimate(self) -> GaitEstimate | None:
        return self.loop.estimate

    @property
    def _alpha_cmd(self) -> np.ndarray:
        return self.loop.alpha_cmd

    @property
    def dt(self) -> float:
        """Control period (s): the simulated time one step covers."""
        return self.sim.config.control_dt_s

    def action_from_offsets(self, rho_a: float, rho_phi: float) -> np.ndarray:
        """The normalised action (float32, ``(2,)``) that applies offsets ``rho_a``, ``rho_phi`` (rad).

        Raises:
            ValueError: an offset beyond ``max_rho_a`` / ``max_rho_phi`` or not finite.
        """
        offsets = np.array([rho_a, rho_phi], dtype=float)
        bounds = np.array([self.max_rho_a, self.max_rho_phi])
        if not np.all(np.isfinite(offsets)) or np.any(np.abs(offsets) > bounds * (1 + 1e-9)):
            raise ValueError(f"offsets (rho_a, rho_phi) = {tuple(offsets)} rad must be finite and within "
                             f"+-{self.max_rho_a} and +-{self.max_rho_phi} rad")
        return np.clip(offsets / bounds, -1.0, 1.0).astype(np.float32)

    def offsets_from_action(self, action) -> tuple[float, float]:
        """The offsets ``(rho_a, rho_phi)`` (rad) a normalised action applies (after clipping to [-1, 1]).

        Raises:
            ValueError: an action that is not two finite numbers.
        """
        a = np.clip(self._checked_action(action), -1.0, 1.0)
        return float(a[0] * self.max_rho_a), float(a[1] * self.max_rho_phi)

    @staticmethod
    def _checked_action(action) -> np.ndarray:
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (2,):
            raise ValueError(f"action must have shape (2,), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action must be finite, got {a.tolist()}")
        return a

    # ---------------------------------------------------------------------------------------- worlds
    @staticmethod
    def _world_key(base: SimConfig, context: EpisodeContext) -> SimConfig:
        """The world of ``context`` on ``base``'s robot and rates, as a cache key: the placement phase and the
        hold's times are left at fixed values (they are set at reset, not in the world)."""
        hold = context.hold
        if hold is not None:
            hold = dataclasses.replace(hold, start_s=0.0, duration_s=1.0)
        return dataclasses.replace(base, pole=context.pole, nu=context.nu, start_height_m=context.start_height_m,
                                   hold=hold, phi0=0.0)

    def _sim_for(self, key: SimConfig, *, context: EpisodeContext) -> SnakePoleSim:
        """The simulation of world ``key``, from the cache (its placements and settled states kept) or built;
        at most :attr:`world_cache_size` are kept, the least recently used dropped.

        A world is always built placed at the same phase (``start_phase``, else 0), whatever phase the reset
        then places it at: the model's reference pose comes from that first placement and changes the last
        bits of what follows, so an episode must not depend on which phase a world happened to be built at."""
        sim = self._worlds.get(key)
        if sim is not None:
            self._worlds.move_to_end(key)
            return sim
        try:
            sim = SnakePoleSim(dataclasses.replace(key, phi0=0.0 if self.start_phase is None else self.start_phase))
        except ValueError as err:
            raise ValueError(self._placement_error(context, str(err))) from None
        self._worlds[key] = sim
        while len(self._worlds) > max(self.world_cache_size, 1):
            self._worlds.popitem(last=False)
        return sim

    def _placement_error(self, context: EpisodeContext, err: str) -> str:
        """The message for a context the robot cannot be placed in."""
        if "'s top (" in err:
            return f"start height {context.start_height_m} m puts the robot above the {context.pole.noun}: {err}"
        if "across a change" in err:
            return (f"the {context.pole.noun}'s change must be above the robot's placement ({context.describe()}): "
                    f"{err}")
        return f"the robot cannot be placed on this {context.pole.noun} ({context.describe()}): {err}"

    def _check_pole_randomization(self, bounds, fixed) -> None:
        if not fixed or len(fixed) != 1 or fixed[0].changes or fixed[0].hold is not None:
            raise ValueError("domain_randomization.pole_diameter applies to a fixed constant pole without a hold "
                             "only (PoleClimb); draw poles with a context distribution instead")
        # Both ends of the range, at every start phase (whether a diameter can be wrapped depends on the phase;
        # within one phase the reachable diameters form one interval, so the ends stand for the range).
        for diameter in bounds:
            try:
                sim = SnakePoleSim(dataclasses.replace(self._nominal, pole=dataclasses.replace(
                    fixed[0].pole, height_m=(0.0, fixed[0].pole.top_m), diameter_m=(diameter, diameter))))
                for phi0 in self._start_phases():
                    sim.check_placement(phi0)
            except ValueError as err:
                raise ValueError(f"domain_randomization.pole_diameter = {bounds}: {diameter} m cannot be "
                                 f"wrapped at every start phase: {err}") from None

    def _start_phases(self) -> list[float]:
        if self.start_phase is not None:
            return [self.start_phase]
        return [k * np.pi / self.n_start_phases for k in range(self.n_start_phases)]

    # ---------------------------------------------------------------------------------------- gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        rng = self.np_random
        options = options or {}
        unknown = set(options) - {"start_phase", "context"}
        if unknown:
            raise ValueError(f"unknown reset options {sorted(unknown)}; the options are 'start_phase' and 'context'")
        config = diameter = None
        if self.randomization is not None:
            config, diameter = self.randomization.sample(rng, self._nominal)
        if "start_phase" in options:
            phi0 = _phase_arg("options['start_phase']", options["start_phase"])
        else:
            phases = self._start_phases()
            phi0 = phases[int(rng.integers(len(phases)))] if len(phases) > 1 else phases[0]
        noise_seed = int(rng.integers(2**63))
        # Drawn after the noise seed, so that a fixed context draws exactly what the v0 tasks drew.
        context = episode_context(options["context"]) if "context" in options else self.contexts.sample(rng)
        if diameter is not None:
            context = dataclasses.replace(context, pole=dataclasses.replace(  # a pipe keeps its class and staves
                context.pole, height_m=(0.0, context.pole.top_m), diameter_m=(diameter, diameter)))
        if config is not None:  # a drawn world, placed straight at the drawn phase
            try:
                sim = SnakePoleSim(dataclasses.replace(self._world_key(config, context), phi0=phi0))
            except ValueError as err:
                raise ValueError(self._placement_error(context, str(err))) from None
        else:
            sim = self._sim_for(self._world_key(self._nominal, context), context=context)
        if sim is not self.sim:
            self.sim = self.loop.sim = sim
            self._close_renderers()  # bound to the old model
            self.metadata["render_fps"] = int(round(1.0 / self.dt))
        self.context, self.episode_duration = context, context.duration_s
        hold = context.hold
        try:
            self.loop.reset(seed=noise_seed, phi0=phi0, hold_start_s=None if hold is None else hold.start_s,
                            hold_duration_s=None if hold is None else hold.duration_s)
        except ValueError as err:
            raise ValueError(self._placement_error(context, str(err))) from None
        self._last_action = np.zeros(2)
        self._peak_felt, self._grip_work = 0.0, 0.0
        truth = self.sim.truth()
        self._on_ground_at_start = truth.n_ground_contacts > 0  # slid down while settling: the first step ends it
        self._height0 = self._height = truth.com_height_m
        self._goal = Goal(self.success, context, truth.com_height_m, self.sim.hold_start_s, self.sim.hold_duration_s)
        self._obs = self._observation()
        # A divergence while settling (a drawn world that does not hold together) ends the episode at the
        # first step; reset reports it rather than raising.
        self._info = self._make_info(truth, dict.fromkeys(REWARD_TERMS, 0.0), rho=(0.0, 0.0), n_clipped=0,
                                     fell=False, success=False, twin_mapped=False, unstable=self.sim.unstable)
        if self._info["sim_unstable"]:
            self._warn_unstable("while the robot settled at reset; the first step ends the episode")
        if self.render_mode == "human":
            self.render()
        return self._obs.copy(), dict(self._info)

    def step(self, action):
        self._begin_step(action)
        self.sim.physics()
        return self._end_step()

    # A step in three parts: a vector environment (snake_gym.vector) runs many worlds' physics on threads between
    # their _begin_step and _end_step; step() is the three in a row, so the two step the same.
    def _begin_step(self, action) -> None:
        if self._estimate is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        a0, a1 = self._checked_action(action).tolist()  # plain floats from here: this runs every step
        c0, c1 = min(max(a0, -1.0), 1.0), min(max(a1, -1.0), 1.0)
        n_clipped = (c0 != a0) + (c1 != a1)
        rho_a, rho_phi = c0 * self.max_rho_a, c1 * self.max_rho_phi
        if self.phase_reference == "command":  # a phase velocity rho_phi / control_dt, whatever period a drawn rate gives
            rho_phi_step = rho_phi * (self.dt / self.control_dt)
        else:
            rho_phi_step = rho_phi
        self._last_action = np.array([c0, c1])
        self._pending = (rho_a, rho_phi, n_clipped)
        self.loop.begin_step(rho_a, rho_phi_step)

    def _end_step(self):
        rho_a, rho_phi, n_clipped = self._pending
        dt = self.dt
        result = self.loop.end_step()
        if result.failed:  # the state is not the robot's any more: report, score nothing
            info = dict(self._info, **dict.fromkeys(REWARD_TERMS, 0.0), motor_energy=0.0, servo_saturation=0.0,
                        time=self.sim.time_s, rho_a=float(rho_a),
                        rho_phi=float(rho_phi), alpha_cmd=self._alpha_cmd.copy(), action_clipped=n_clipped,
                        is_success=False, sim_unstable=result.unstable, estimator_failed=result.estimator_failed,
                        physics_warnings=self.sim.describe_warnings(), **_feedback_info(result))
            self._info = info
            if result.unstable:
                self._warn_unstable("during this step; the episode ends (info['sim_unstable'])", stacklevel=4)
            return self._obs.copy(), 0.0, True, False, dict(info)

        truth, fell = result.truth, result.fell
        effort = servo_effort(truth.joint_torque_nm, truth.servo_torque_nm, self.sim.config.robot.peak_torque_nm)
        first_reached = self._goal.step(truth) and not fell
        terms = reward_terms(self.reward_weights, height_gain_m=truth.com_height_m - self._height, dt_s=dt,
                             goal_reached=first_reached,
                             on_pole=not fell, effort=effort, hold_force_n=truth.hold_force_n,
                             climbed_m=truth.com_height_m - self._height0,
                             hold_peak_rise_n=max(truth.hold_force_n - self._peak_felt, 0.0),
                             grip_work_j=truth.grip_work_j - (self._grip_work if truth.grip_work_j >= self._grip_work
                                                              else 0.0))  # a new hold restarts the count
        self._height = truth.com_height_m
        self._peak_felt = max(self._peak_felt, truth.hold_force_n)
        self._grip_work = truth.grip_work_j
        success = self._goal.reached and not fell
        self._info = self._make_info(truth, terms, rho=(rho_a, rho_phi), n_clipped=n_clipped, fell=fell,
                                     success=success, twin_mapped=self._estimate.twin_mapped, unstable=False,
                                     loop_step=result)
        self._info["motor_energy"] = effort[0] * dt  # the physical quantities, whatever the reward's weights
        self._info["servo_saturation"] = effort[1] * dt
        reward = float(sum(terms[name] for name in REWARD_TERMS))
        truncated = self.sim.time_s >= self.episode_duration - 1e-9
        self._obs = self._observation()
        if self.render_mode == "human":
            self.render()
        return self._obs.copy(), reward, bool(fell), bool(truncated and not fell), dict(self._info)

    def _warn_unstable(self, when: str, stacklevel: int = 3) -> None:
        what = self._info["physics_warnings"] or "a non-finite state"  # the info just made for this step
        warnings.warn(f"the physics diverged at t = {self.sim.time_s:.3f} s (MuJoCo: {what}) {when}. A smaller "
                      f"physics_dt (now {self.sim.config.physics_dt_s} s) or gentler robot gains keep it stable; "
                      "the next reset() starts afresh.", RuntimeWarning, stacklevel=stacklevel)

    def _make_info(self, truth, terms: dict, *, rho, n_clipped: int, fell: bool, success: bool,
                   twin_mapped: bool, unstable: bool, loop_step=None) -> dict:
        return {
            "time": truth.time_s, "com_height": truth.com_height_m, "climb_height": truth.com_height_m - self._height0,
            "holding_force": truth.hold_force_n, "holding_torque": truth.hold_torque_nm,
            "held": self.sim.hand_closed, "contact_normal_force": truth.contact_normal_force_n,
            "hold_slip": truth.hold_slip_m, "hold_twist": truth.hold_twist_rad,
            "arm_displacement": truth.arm_displacement_m,
            "max_motor_torque": float(np.maximum.reduce(np.abs(truth.joint_torque_nm))),
            "motor_energy": 0.0, "servo_saturation": 0.0, "rho_a": float(rho[0]),  # a step sets the two
            "rho_phi": float(rho[1]), "alpha_cmd": self._alpha_cmd.copy(), "nis": float(self._estimate.nis),
            "twin_mapped": bool(twin_mapped), "action_clipped": n_clipped, "is_success": bool(success),
            "fell": bool(fell), "sim_unstable": unstable, "estimator_failed": False,
            "joint_targets_clipped": self.sim.joint_targets_clipped, "settle_drop": self.sim.settle_drop_m,
            "on_ground_at_start": self._on_ground_at_start, "physics_warnings": self.sim.describe_warnings(),
            **_feedback_info(loop_step),
            **terms, **self._goal.info(), "context": self.context,
        }

    def _observation(self) -> np.ndarray:
        """A new observation array, in :data:`OBSERVATION_ELEMENTS`' order."""
        est = self._estimate
        phi, amplitude, nu = est.alpha.tolist()
        phi_cmd, amplitude_cmd, _ = self._alpha_cmd.tolist()
        obs = np.empty(len(OBSERVATION_ELEMENTS))
        obs[:4] = math.sin(phi), math.cos(phi), amplitude, nu
        obs[4:7] = est.alpha_dot
        np.sqrt(est.cov.diagonal(), out=obs[7:13])  # the standard deviations, as GaitEstimate.std
        obs[13:15] = phi_cmd - phi, amplitude_cmd - amplitude
        obs[15:] = self._last_action
        return obs

    # ---------------------------------------------------------------------------------------- world
    # ---------------------------------------------------------------------------------------- rendering
    def _tracking_camera(self) -> mujoco.MjvCamera:
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        cam.trackbodyid = self.model.body("link_0").id  # the robot's whole subtree: follows its centre of mass
        cam.distance, cam.azimuth, cam.elevation = 1.6, 60.0, -15.0
        return cam

    def render(self):
        """A frame from a camera that follows the robot (``rgb_array``: ``(height, width, 3)`` uint8), or an
        update of the interactive viewer (``human``)."""
        if self.render_mode is None:
            gym.logger.warn("render() was called with render_mode=None: pass render_mode to gym.make")
            return None
        if self.render_mode == "rgb_array":
            if self._renderer is None:
                self._renderer = mujoco.Renderer(self.model, height=self.height, width=self.width)
                self._camera = self._tracking_camera()
            self._renderer.update_scene(self.data, camera=self._camera)
            return self._renderer.render()
        if self._viewer is None:
            if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY")
                                                         or os.environ.get("WAYLAND_DISPLAY")):
                # Checked here: without a display MuJoCo's viewer ends the whole process.
                raise gym.error.DependencyNotInstalled(
                    "render_mode='human' needs a display (DISPLAY is not set); render headless with "
                    "render_mode='rgb_array' and MUJOCO_GL=egl")
            from mujoco import viewer  # imported only when asked for

            self._viewer = viewer.launch_passive(self.model, self.data)
            cam = self._tracking_camera()
            self._viewer.cam.type, self._viewer.cam.trackbodyid = cam.type, cam.trackbodyid
            self._viewer.cam.distance, self._viewer.cam.azimuth = cam.distance, cam.azimuth
            self._viewer.cam.elevation = cam.elevation
        self._viewer.sync()
        return None

    def _close_renderers(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None

    def close(self):
        self._close_renderers()

    def __getstate__(self):
        state = self.__dict__.copy()
        state["_renderer"] = state["_viewer"] = state["_camera"] = None  # GL contexts and windows do not pickle
        return state
