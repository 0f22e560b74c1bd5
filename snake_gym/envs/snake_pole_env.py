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
(``SnakeGym/PoleFamily-v1``), a test split, or one of the nine named tasks (six on a pole, three inside a pipe).  The task ids' classes
(``pole_climb.py``, ``pole_transition.py``, ``pole_taper.py``, ``pole_held.py``) only turn their arguments into
a context; their docstrings are the tasks' manuals.  Success is in ``success.py``, the reward in ``reward.py``,
domain randomisation in ``randomization.py``.
"""

from __future__ import annotations

import dataclasses
import time
import warnings
from typing import Protocol, runtime_checkable

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from snake_gym.control_loop import GaitControlLoop, LoopStep
from snake_gym.envs.config import (  # noqa: F401  (public here too, where they were first defined)
    DEFAULT_MAX_RHO_A,
    DEFAULT_MAX_RHO_PHI,
    DEFAULT_START_PHASES,
    MAX_START_PHASE_RAD,
    PHYSICS_DT_S,
    EnvConfig,
    phase_arg,
)
from snake_gym.envs.context import (
    NAMED_CONTEXTS,
    ContextDistribution,
    EpisodeContext,
    context_distribution,
    episode_context,
)
from snake_gym.envs.outputs import (  # noqa: F401  (OBSERVATION_ELEMENTS: public here too)
    OBSERVATION_ELEMENTS,
    feedback_info,
    observation,
    observation_space,
)
from snake_gym.envs.rendering import TrackingRenderer
from snake_gym.envs.reward import REWARD_TERMS, reward_terms, servo_effort
from snake_gym.envs.success import Goal
from snake_gym.envs.worlds import WORLD_CACHE_SIZE, WorldCache, placement_error
from snake_gym.estimation.ekf import GaitEKF, GaitEstimate
from snake_gym.sim import SimConfig, SnakePoleSim

#: The three parts of a step, as :attr:`SnakePoleEnv.part_times` names them.
STEP_PARTS = ("begin", "physics", "end")


@runtime_checkable
class StepParts(Protocol):
    """What a world offers to be stepped in three parts, the seam of :mod:`snake_gym.vector` and
    ``scripts/benchmark.py`` (:class:`SnakePoleEnv` is one): ``begin_step(action)`` (the Python before the
    physics), ``physics()`` (one control period, run where the GIL is released, so many worlds' run on threads)
    and ``end_step()`` (the Python after it, returning ``step``'s five values); ``check_action`` checks an
    action before any world begins, and ``part_times`` (None, or a dict of :data:`STEP_PARTS` to seconds)
    times the parts.  ``begin_step``, ``physics``, ``end_step`` in a row must be ``step``, bit for bit."""

    part_times: dict | None

    def check_action(self, action) -> np.ndarray:
        """``action`` checked (raises ``ValueError``)."""

    def begin_step(self, action) -> None:
        """Before the physics."""

    def physics(self) -> None:
        """One control period of physics."""

    def end_step(self) -> tuple:
        """After the physics: ``(observation, reward, terminated, truncated, info)``."""


class SnakePoleEnv(gym.Env):
    """A snake robot on a pole, controlled in gait space: ``SnakeGym/PoleFamily-v1``, and every task.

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

    ``Box(low, high, (18,), float64)``: the first 17 from the robot's own joint encoders through the gait EKF and
    its own commands (nothing privileged; simulator truth is in ``info``), the last what the robot is told about
    its task, whether it climbs inside a pipe or round a pole (the command law applies the wall's two signs, so a
    policy needs it as much as the law does).  Bounds where they are exact: [-1, 1] for 0, 1, 15, 16; ``A_est >=
    0`` and ``|nu_est| <= pi/2`` (the filter's canonical domain); standard deviations >= 0; [0, 1] for 17; none
    on the rates and leads:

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
    | 17 | the wall: 1 inside a pipe, 0 round a pole (since ``PoleClimb-v2``, ``PipeClimb-v1``) | - |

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
    | ``contexts`` | str, :class:`~snake_gym.envs.context.ContextDistribution`, :class:`~snake_gym.envs.context.EpisodeContext` or dict | ``"train"`` | where episodes come from: ``"train"``, ``"validation"``, ``"test_interpolation"``, ``"test_extrapolation"``, ``"test_pipe"`` (the family's splits), a named task (``"PoleClimb"``, ...), a distribution, or one context |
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

    * ``SnakeGym/PoleFamily-v1``: ``train`` draws pipes (a third of its episodes, on bores ``test_pipe`` never
      draws) and steps from 25 s and tapers from 35 s (the named tasks' 30 and 40 s inside the range); a
      ``validation`` split (poles and pipes of its own) for every choice; ``test_interpolation`` keeps half of
      v0's diameters (the other half are ``validation``'s); ``test_pipe`` and ``test_extrapolation`` draw v0's
      contexts; the observation adds the wall element (:mod:`snake_gym.envs.family` has the table).
    * ``SnakeGym/PoleFamily-v0``: initial release.  The six task ids went to v1 with it (their version
      histories say what changed: the success criterion and the reward's goal and fall terms).
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 20}

    def __init__(self, contexts="train", *, config: EnvConfig | None = None, **arguments):
        self.contexts: ContextDistribution = context_distribution(contexts)
        if config is None:
            config = EnvConfig.from_arguments(**arguments)
        elif arguments:
            raise ValueError(f"pass the arguments {sorted(arguments)} in the config, or no config")
        elif not isinstance(config, EnvConfig):
            raise ValueError(f"config must be an EnvConfig, got {config!r}")
        #: The environment's configuration (:class:`~snake_gym.envs.config.EnvConfig`), checked.
        self.config = config
        self.success = config.success
        self.phase_reference, self.amplitude_reference = config.phase_reference, config.amplitude_reference
        self.max_rho_a, self.max_rho_phi = config.max_rho_a_rad, config.max_rho_phi_rad
        self.n_start_phases, self.start_phase = config.n_start_phases, config.start_phase_rad
        self.render_mode, self.width, self.height = config.render_mode, config.width_px, config.height_px
        self.randomization, self.sensor_faults = config.randomization, config.sensor_faults
        self.reward_weights = config.reward_weights
        #: Seconds spent in each of the step's parts (:data:`STEP_PARTS`) since it was set to a dict of zeros
        #: (a profile: ``scripts/benchmark.py``); None (the default) times nothing.
        self.part_times: dict[str, float] | None = None

        fixed = self.contexts.fixed_worlds()
        #: The world the environment starts in: a fixed distribution's (first) world, else PoleClimb's.
        first = fixed[0] if fixed else NAMED_CONTEXTS["PoleClimb"].context
        #: What every world shares (the robot, rates, noise); each context sets the pole, hold, start and nu.
        self._nominal = WorldCache.key(SimConfig(robot=config.robot, pole=first.pole, control_dt_s=config.control_dt_s,
                                                 physics_dt_s=config.physics_dt_s,
                                                 encoder_noise_rad=config.encoder_noise_rad), first)
        #: The control period asked for (s); :attr:`dt` is the current one, which a drawn feedback rate changes.
        self.control_dt = config.control_dt_s
        #: The built worlds (:class:`~snake_gym.envs.worlds.WorldCache`, :data:`WORLD_CACHE_SIZE` of them).
        self.worlds = WorldCache(WORLD_CACHE_SIZE, 0.0 if self.start_phase is None else self.start_phase)
        #: The context of the current episode (before the first reset: the starting world's).
        self.context: EpisodeContext = first
        #: The current episode's time limit (s): its context's ``duration_s``; before the first reset, the fixed
        #: context's, or the mean of 64 draws of a drawing distribution (a rough cost of an episode).
        self.episode_duration = first.duration_s if fixed else float(np.mean(
            [self.contexts.sample(np.random.default_rng(k)).duration_s for k in range(64)]))
        # Every phase a reset may start from is solved now for each fixed world, so that no seed can make
        # reset() fail later (and each placement is then remembered).  A drawing distribution's worlds are
        # known to wrap at every phase from the shipped table (snake_gym.envs.windows).
        for world in fixed or (first,):
            sim = self.worlds.get(WorldCache.key(self._nominal, world), world)
            for phi0 in config.start_phases():
                try:
                    sim.check_placement(phi0)
                except ValueError as err:
                    raise placement_error(world, err, f"at start phase {phi0:.3f} rad: ") from None
        self.sim = self.worlds.get(self._nominal, first)
        if self.randomization is not None and self.randomization.pole_diameter is not None:
            self._check_pole_randomization(self.randomization.pole_diameter, fixed)
        try:
            self.loop = GaitControlLoop(self.sim, phase_reference=self.phase_reference,
                                        amplitude_reference=self.amplitude_reference, sensor_faults=self.sensor_faults,
                                        fault_detection=config.fault_detection)
        except ValueError as err:
            raise ValueError(f"sensor_faults: {err}") from None
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / self.dt))}

        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.observation_space = observation_space()

        self._frames = TrackingRenderer(self.width, self.height)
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
    def last_observation(self) -> np.ndarray:
        """A copy of the observation the last ``reset`` or ``step`` returned (zeros before the first reset): what
        a wrapper that maps the action from the observation reads (:class:`snake_gym.wrappers.ResidualAction`
        on a scheduled rho)."""
        return self._obs.copy()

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
        a = np.clip(self.check_action(action), -1.0, 1.0)
        return float(a[0] * self.max_rho_a), float(a[1] * self.max_rho_phi)

    @staticmethod
    def check_action(action) -> np.ndarray:
        """``action`` as a float64 array of shape ``(2,)`` (not yet clipped).

        Raises:
            ValueError: another shape, or an element that is not finite.
        """
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (2,):
            raise ValueError(f"action must have shape (2,), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action must be finite, got {a.tolist()}")
        return a

    # ---------------------------------------------------------------------------------------- worlds
    @property
    def world_cache_size(self) -> int:
        """How many built worlds the cache keeps (:data:`WORLD_CACHE_SIZE`; a vector env of many worlds keeps
        fewer a world).  Which worlds are cached never changes an episode, only the time a reset takes."""
        return self.worlds.size

    @world_cache_size.setter
    def world_cache_size(self, size: int) -> None:
        self.worlds.size = size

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
                for phi0 in self.config.start_phases():
                    sim.check_placement(phi0)
            except ValueError as err:
                raise ValueError(f"domain_randomization.pole_diameter = {bounds}: {diameter} m cannot be "
                                 f"wrapped at every start phase: {err}") from None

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
            phi0 = phase_arg("options['start_phase']", options["start_phase"])
        else:
            phases = self.config.start_phases()
            phi0 = phases[int(rng.integers(len(phases)))] if len(phases) > 1 else phases[0]
        noise_seed = int(rng.integers(2**63))
        # Drawn after the noise seed, so that a fixed context draws exactly what the v0 tasks drew.
        context = episode_context(options["context"]) if "context" in options else self.contexts.sample(rng)
        if diameter is not None:
            context = dataclasses.replace(context, pole=dataclasses.replace(  # a pipe keeps its class and staves
                context.pole, height_m=(0.0, context.pole.top_m), diameter_m=(diameter, diameter)))
        if config is not None:  # a drawn world, placed straight at the drawn phase
            try:
                sim = SnakePoleSim(dataclasses.replace(WorldCache.key(config, context), phi0=phi0))
            except ValueError as err:
                raise placement_error(context, err) from None
        else:
            sim = self.worlds.get(WorldCache.key(self._nominal, context), context)
        if sim is not self.sim:
            self.sim = self.loop.sim = sim
            self._frames.close()  # bound to the old model
            self.metadata["render_fps"] = int(round(1.0 / self.dt))
        self.context, self.episode_duration = context, context.duration_s
        hold = context.hold
        try:
            self.loop.reset(seed=noise_seed, phi0=phi0, hold_start_s=None if hold is None else hold.start_s,
                            hold_duration_s=None if hold is None else hold.duration_s)
        except ValueError as err:
            raise placement_error(context, err) from None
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
        self.begin_step(action)
        self.physics()
        return self.end_step()

    # ---------------------------------------------------------------------------------------- the step's parts
    # A step is three parts (the seam of snake_gym.vector and scripts/benchmark.py): begin_step (the Python
    # before the physics: the action checked, mapped to offsets, and the commanded gait computed), physics (one
    # control period of MuJoCo, which releases the GIL, so other worlds' parts run beside it on other threads)
    # and end_step (the Python after it: the filter's update, the monitor, the reward, the observation and info).
    # step() is the three in a row, so a world stepped in parts steps as step() does, bit for bit.  Each part
    # reads and writes this world's state only; a batched step (many worlds' begin or end as one call) must
    # give each world what these give it.
    def begin_step(self, action) -> None:
        """The step's first part: check ``action`` (:meth:`check_action`), clip it, and set the commands of the
        control period that :meth:`physics` runs.

        Raises:
            gymnasium.error.ResetNeeded: before the first :meth:`reset`.
            ValueError: a bad action (nothing changes).
        """
        started = time.perf_counter() if self.part_times is not None else 0.0
        self.sim.begin_step(self._command(action))
        if self.part_times is not None:
            self.part_times["begin"] += time.perf_counter() - started

    def begin_command(self, action) -> np.ndarray:
        """:meth:`begin_step` but the world's part of it: the gait commanded for the period (``(phi, A, nu)``),
        which a :class:`~snake_gym.physics.Physics` back end then sets in the world (:meth:`Physics.begin
        <snake_gym.physics.Physics.begin>`); ``begin_command`` and the back end's ``begin`` are
        :meth:`begin_step`, bit for bit.

        Raises:
            gymnasium.error.ResetNeeded: before the first :meth:`reset`.
            ValueError: a bad action (nothing changes).
        """
        started = time.perf_counter() if self.part_times is not None else 0.0
        alpha = self._command(action)
        if self.part_times is not None:
            self.part_times["begin"] += time.perf_counter() - started
        return alpha

    def _command(self, action) -> np.ndarray:
        if self._estimate is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        a0, a1 = self.check_action(action).tolist()  # plain floats from here: this runs every step
        c0, c1 = min(max(a0, -1.0), 1.0), min(max(a1, -1.0), 1.0)
        n_clipped = (c0 != a0) + (c1 != a1)
        rho_a, rho_phi = c0 * self.max_rho_a, c1 * self.max_rho_phi
        if self.phase_reference == "command":  # a phase velocity rho_phi / control_dt, whatever period a drawn rate gives
            rho_phi_step = rho_phi * (self.dt / self.control_dt)
        else:
            rho_phi_step = rho_phi
        self._last_action = np.array([c0, c1])
        self._pending = (rho_a, rho_phi, n_clipped)
        return self.loop.command(rho_a, rho_phi_step)

    def physics(self) -> None:
        """The step's second part: one control period of the simulation, at the commands :meth:`begin_step` set
        (MuJoCo releases the GIL: another thread may run another world's parts meanwhile)."""
        if self.part_times is None:
            self.sim.physics()
            return
        started = time.perf_counter()
        self.sim.physics()
        self.part_times["physics"] += time.perf_counter() - started

    def end_step(self):
        """The step's last part: the feedback, the filter's update, the reward and the episode's end; returns
        what :meth:`step` returns, ``(observation, reward, terminated, truncated, info)``."""
        if self.part_times is None:  # finish_step called from here: its warnings' stacklevel counts on it
            return self.finish_step(self.loop.end_step())
        started = time.perf_counter()
        result = self.finish_step(self.loop.end_step())
        self.part_times["end"] += time.perf_counter() - started
        return result

    def finish_step(self, result: LoopStep):
        """:meth:`end_step` after the control loop's part of it: the reward, the episode's end, the observation
        and ``info`` from the loop's ``result`` (:meth:`GaitControlLoop.end_step
        <snake_gym.control_loop.GaitControlLoop.end_step>`; a vector environment makes its worlds' results
        together, :func:`snake_gym.control_loop.end_steps`)."""
        rho_a, rho_phi, n_clipped = self._pending
        dt = self.dt
        if result.failed:  # the state is not the robot's any more: report, score nothing
            info = dict(self._info, **dict.fromkeys(REWARD_TERMS, 0.0), motor_energy=0.0, servo_saturation=0.0,
                        time=self.sim.time_s, rho_a=float(rho_a),
                        rho_phi=float(rho_phi), alpha_cmd=self._alpha_cmd.copy(), action_clipped=n_clipped,
                        is_success=False, sim_unstable=result.unstable, estimator_failed=result.estimator_failed,
                        physics_warnings=self.sim.describe_warnings(), **feedback_info(result))
            self._info = info
            if result.unstable:
                self._warn_unstable("during this step; the episode ends (info['sim_unstable'])", stacklevel=5)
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
            **feedback_info(loop_step),
            **terms, **self._goal.info(), "context": self.context,
        }

    def _observation(self) -> np.ndarray:
        """A new observation array, in :data:`~snake_gym.envs.outputs.OBSERVATION_ELEMENTS`' order."""
        return observation(self._estimate, self._alpha_cmd, self._last_action, self.context.pole.inside)

    # ---------------------------------------------------------------------------------------- rendering
    @property
    def camera(self) -> mujoco.MjvCamera | None:
        """The ``rgb_array`` renderer's tracking camera (set its ``distance``, ``azimuth``, ``elevation``), or
        None before the first :meth:`render` and after a reset that takes another world."""
        return self._frames.camera

    def render(self):
        """A frame from a camera that follows the robot (``rgb_array``: ``(height, width, 3)`` uint8), or an
        update of the interactive viewer (``human``)."""
        if self.render_mode is None:
            gym.logger.warn("render() was called with render_mode=None: pass render_mode to gym.make")
            return None
        return self._frames.render(self.render_mode, self.model, self.data)

    def close(self):
        self._frames.close()

    def __getstate__(self):
        state = self.__dict__.copy()
        state["_frames"] = TrackingRenderer(self.width, self.height)  # GL contexts and windows do not pickle
        return state
