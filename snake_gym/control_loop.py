"""The robot's control loop, once: measured joint angles -> gait EKF -> command law -> servos, at 20 Hz.

Everything that drives the simulated robot in gait space runs this loop: the Gymnasium environments
(:class:`~snake_gym.envs.snake_pole_env.SnakePoleEnv`, one step per control period) and the paper's
experiments (:func:`snake_gym.experiments.rollout`).  So a controller scored in an environment and the same
controller in a paper table are the same computation.

The command law (:func:`commanded_gait`) turns two gait offsets ``(rho_A, rho_phi)`` (rad) into the commanded
gait ``alpha_cmd = (phi, A, nu)``, the paper's eq. 18-19 and their open-loop variants:

=======================  ==============================================  =========================================
reference                ``"estimate"`` (compliant, default)             the other choice (open loop)
=======================  ==============================================  =========================================
``phase_reference``      ``phi_cmd = phi_est + rho_phi`` (eq. 19,        ``"command"``: ``phi_cmd = phi_cmd_prev +
                         position compliance)                            rho_phi``, a phase velocity
                                                                         ``rho_phi / dt`` whatever the world does
``amplitude_reference``  ``A_cmd = A_est + rho_A`` (eq. 18, curvature    ``"placement"``: ``A_cmd = A_0 + rho_A``
                         compliance)                                     with ``A_0`` the placement amplitude
=======================  ==============================================  =========================================

Inside a pipe (:class:`~snake_gym.pole.PipeProfile`) two signs turn over, and the law applies them, so that an
offset means the same thing on either side of a wall: ``rho_A > 0`` presses the robot against the surface
(round a pole a larger amplitude tightens the coil; inside a pipe a smaller one opens it against the wall) and
``rho_phi > 0`` rolls it up (inside, the modules roll on their outer side, so the same roll screws the other
way: a negative phase rate climbs, measured in ``tests/test_pipe.py``).  The commanded gait is
``A_ref + s_A rho_A`` and ``phi_ref + s_phi rho_phi`` with ``s_A``, ``s_phi`` the wall's
:attr:`~snake_gym.pole.PoleProfile.press_sign` and :attr:`~snake_gym.pole.PoleProfile.climb_sign` (+1 on a
pole, -1 in a pipe).

``nu`` is held at the placement gait's.  The law does not clamp: an amplitude beyond the joint range is clipped
joint by joint by the servos (:meth:`SnakePoleSim.step <snake_gym.sim.SnakePoleSim.step>`).

:class:`GaitControlLoop` owns the filter, the commanded gait and the fall detector (:data:`LOST_GRIP_S`), and
reports divergence of the physics (``unstable``) and failure of the filter (``estimator_failed``) as flags,
never as exceptions.  The filter is built from the simulator's encoder noise and starts at the placement gait
with zero rates.

Faulty feedback (:mod:`snake_gym.sensor_faults`, injected between the encoders and the filter) is handled
here, unless ``fault_detection=False``: a lost sample is predicted through; encoders that read no number,
flat-line or lie are left out of the update until they recover; an update whose NIS is beyond belief is
refused (the prediction kept), and after a second of refusals the filter is re-initialised at the commanded
gait (the monitors and their thresholds: :mod:`snake_gym.estimation.monitor`).  Without faults none of this
fires and the loop is the plain filter (``tests/test_faults.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from snake_gym.estimation.ekf import GaitEKF, GaitEstimate
from snake_gym.estimation.monitor import DivergenceMonitor, EncoderMonitor, FaultMonitorConfig
from snake_gym.gait import canonical_alpha
from snake_gym.physics import PeriodEnd, end_period
from snake_gym.sensor_faults import FaultyEncoders, SensorFaults
from snake_gym.sim import SimTruth, SnakePoleSim

PHASE_REFERENCES = ("estimate", "command")
AMPLITUDE_REFERENCES = ("estimate", "placement")
#: A robot with no pole contact for this long has let go (s).  With a link on the ground, it has fallen.
LOST_GRIP_S = 0.25


def check_references(phase_reference: str, amplitude_reference: str) -> None:
    """Raise ``ValueError`` naming the argument if either reference is not one of the law's."""
    if phase_reference not in PHASE_REFERENCES:
        raise ValueError(f"phase_reference must be 'estimate' or 'command', got {phase_reference!r}")
    if amplitude_reference not in AMPLITUDE_REFERENCES:
        raise ValueError(f"amplitude_reference must be 'estimate' or 'placement', got {amplitude_reference!r}")


def commanded_gait(estimate_alpha, previous_command, placement_alpha, rho_a: float, rho_phi: float, *,
                   phase_reference: str = "estimate", amplitude_reference: str = "estimate", press_sign: int = 1,
                   climb_sign: int = 1) -> np.ndarray:
    """The commanded gait ``(phi, A, nu)`` for the next control period (the module docstring has the law).

    Args:
        estimate_alpha: the filter's ``(phi, A, nu)``.
        previous_command: the last commanded gait (the placement gait before the first command).
        placement_alpha: the gait the robot was placed with.
        rho_a: the amplitude offset (rad).
        rho_phi: the phase offset (rad); with ``phase_reference="command"`` this period's phase step.
        press_sign: the wall's sign of the press (+1 round a pole, -1 inside a pipe; module docstring).
        climb_sign: the wall's sign of the climb (+1 round a pole, -1 inside a pipe).
    """
    if phase_reference == "estimate":
        phi = float(estimate_alpha[0]) + climb_sign * rho_phi
    else:
        phi = float(previous_command[0]) + climb_sign * rho_phi
    amplitude = (float(estimate_alpha[1] if amplitude_reference == "estimate" else placement_alpha[1])
                 + press_sign * rho_a)
    return np.array([phi, amplitude, float(placement_alpha[2])])


@dataclass(frozen=True, slots=True, kw_only=True)
class LoopStep:
    """What one control period produced (built by keyword only: a dropped argument cannot shift the others).

    Attributes:
        alpha_cmd: the gait commanded for the period ``(3,)``.
        estimate: the filter's estimate after it (the previous one if the period ended in a failure).
        truth: the simulator's truth at its end (None if the physics diverged or the filter failed).
        fell: the robot has fallen (a link on the ground, or no pole contact for :data:`LOST_GRIP_S`).
        unstable: the physics diverged; estimator_failed: the filter refused the measurement.
        sample_dropped: the period's sample was lost; the filter predicted through it.
        encoders_left_out: joints the filter's update left out (:class:`~snake_gym.estimation.monitor.EncoderMonitor`).
        estimator_reset: the filter had diverged and was re-initialised at the commanded gait
            (:class:`~snake_gym.estimation.monitor.DivergenceMonitor`).
        feedback_delay_periods: how old the reported angles were (a latency fault), in control periods.
        update_refused: the update's NIS was beyond belief, and the filter kept its prediction.
    """

    alpha_cmd: np.ndarray
    estimate: GaitEstimate
    truth: SimTruth | None
    fell: bool
    unstable: bool
    estimator_failed: bool
    sample_dropped: bool = False
    encoders_left_out: tuple = ()
    estimator_reset: bool = False
    feedback_delay_periods: int = 0
    update_refused: bool = False

    @property
    def failed(self) -> bool:
        """The state is no longer the robot's: nothing after this step means anything."""
        return self.unstable or self.estimator_failed


@dataclass(frozen=True, slots=True, kw_only=True)
class Feedback:
    """What a control period's end read before the filter (:meth:`GaitControlLoop.read_feedback`).

    Attributes:
        theta: the joint angles the filter is given (rad; None for a lost sample).
        dropped: the sample was lost (the filter predicts through it).
        delay: how old the reported angles are (a latency fault), in control periods.
        use: the encoders the monitor judged usable (None without fault detection, or for a lost sample).
        truth: the simulator's truth at the period's end.
        dt: the control period (s).
        error: what the monitor's judgement of the reading raised, if anything (:meth:`filter_feedback` fails
            the step with it, as a failure of the filter's update).
    """

    theta: np.ndarray | None
    dropped: bool
    delay: int
    use: np.ndarray | None
    truth: SimTruth
    dt: float
    error: ValueError | None = None

    @property
    def plain(self) -> bool:
        """The filter's update is its plain step, ``ekf.step(theta, dt)``, every joint used: the case
        :func:`end_steps` stacks."""
        return self.error is None and not self.dropped and (self.use is None or bool(self.use.all()))


def _stepped(ekf: GaitEKF, theta, dt: float, stepped) -> GaitEstimate:
    """``ekf.step(theta, dt)``, or the result a stacked step made of it already (its error raised)."""
    if stepped is None:
        return ekf.step(theta, dt)
    if isinstance(stepped, ValueError):
        raise stepped
    return stepped


def end_steps(loops, feedback: list | None = None) -> list[LoopStep]:
    """:meth:`GaitControlLoop.end_step` of many loops (a vector environment's worlds, after their physics),
    with the plain filter steps of those that share a control period stacked into one
    (:func:`snake_gym.estimation.stacked.step_filters`): every loop's result is the one its own
    :meth:`~GaitControlLoop.end_step` gives, to the last bit.  ``feedback``: each loop's
    :meth:`~GaitControlLoop.read_feedback` already read (a vector environment reads each world's as soon as its
    physics ends), else read here."""
    from snake_gym.estimation.stacked import step_filters

    readings = [loop.read_feedback() for loop in loops] if feedback is None else list(feedback)
    if len(readings) != len(loops):
        raise ValueError(f"feedback must have one entry per loop ({len(loops)}), got {len(readings)}")
    groups: dict[tuple, list[int]] = {}
    for k, reading in enumerate(readings):
        if isinstance(reading, Feedback) and reading.plain:
            groups.setdefault((reading.dt, np.shape(reading.theta)), []).append(k)
    stepped: dict[int, object] = {}
    for (dt, _), ks in groups.items():
        results = step_filters([loops[k].ekf for k in ks], np.stack([readings[k].theta for k in ks]), dt)
        stepped.update(zip(ks, results))
    return [reading if isinstance(reading, LoopStep) else loop.filter_feedback(reading, stepped.get(k))
            for k, (loop, reading) in enumerate(zip(loops, readings))]


class GaitControlLoop:
    """The 20 Hz gait-space loop on a :class:`~snake_gym.sim.SnakePoleSim`.

    Args:
        sim: the world (``loop.sim`` may be replaced by a rebuilt one between episodes, as a drawn world is).
        phase_reference: what the phase offset is added to (module docstring).
        amplitude_reference: what the amplitude offset is added to (module docstring).
        ekf: the filter; by default :meth:`GaitEKF.from_encoder_std` with the simulator's encoder noise.

    Raises:
        ValueError: an unknown reference.
    """

    def __init__(self, sim: SnakePoleSim, *, phase_reference: str = "estimate",
                 amplitude_reference: str = "estimate", ekf: GaitEKF | None = None,
                 sensor_faults: SensorFaults | None = None, fault_monitor: FaultMonitorConfig | None = None,
                 fault_detection: bool = True):
        check_references(phase_reference, amplitude_reference)
        self.sim = sim
        self.phase_reference = phase_reference
        self.amplitude_reference = amplitude_reference
        self.ekf = ekf if ekf is not None else GaitEKF.from_encoder_std(sim.gait, sim.config.encoder_noise_rad)
        self.sensor_faults = sensor_faults if sensor_faults is not None and sensor_faults.any else None
        if self.sensor_faults is not None:
            self.sensor_faults.check_joints(sim.gait.n_joints)
        self.fault_detection = bool(fault_detection)
        self.encoder_monitor = EncoderMonitor(sim.gait.n_joints, fault_monitor)
        self.divergence_monitor = DivergenceMonitor(fault_monitor)
        self._encoders: FaultyEncoders | None = None
        self.estimate: GaitEstimate | None = None
        self.alpha_cmd = np.zeros(3)
        self._lost_grip_steps = 0

    def reset(self, seed: int | None = None, phi0: float | None = None,
              hold_start_s: float | None = None, hold_duration_s: float | None = None) -> GaitEstimate:
        """Reset the world (:meth:`SnakePoleSim.reset`'s arguments), start the filter at the placement gait with
        zero rates and update it with the first measurement; the commanded gait starts at the placement gait.
        With sensor faults, their drops are drawn from a generator seeded from ``seed`` (the first reading is
        never faulty: the robot is placed from it)."""
        theta = self.sim.reset(seed=seed, phi0=phi0, hold_start_s=hold_start_s, hold_duration_s=hold_duration_s)
        alpha0 = self.sim.placement.alpha
        self.ekf.reset(alpha0, np.zeros(3))
        self.estimate = self.ekf.update(theta)
        self.alpha_cmd = alpha0.copy()
        self._lost_grip_steps = 0
        self.encoder_monitor.reset()
        self.divergence_monitor.reset()
        if self.sensor_faults is not None:
            rng = np.random.default_rng(None if seed is None else [int(seed), 0x5E75])
            self._encoders = FaultyEncoders(self.sensor_faults, rng)
            self._encoders.read(0.0, theta)
        return self.estimate

    def step(self, rho_a: float, rho_phi: float) -> LoopStep:
        """Command the offsets for one control period, measure, update the filter, and check for a fall.

        The same as :meth:`begin_step`, then the world's :meth:`~snake_gym.sim.SnakePoleSim.physics`, then
        :meth:`end_step` (a vector environment runs the physics of many worlds on threads in between)."""
        self.begin_step(rho_a, rho_phi)
        self.sim.physics()
        return self.end_step()

    def begin_step(self, rho_a: float, rho_phi: float) -> None:
        """The command law (:meth:`command`), and the world's :meth:`~snake_gym.sim.SnakePoleSim.begin_step`
        with it."""
        self.sim.begin_step(self.command(rho_a, rho_phi))

    def command(self, rho_a: float, rho_phi: float) -> np.ndarray:
        """The command law alone: the gait commanded for the coming period (``alpha_cmd``, kept as the loop's),
        which a :class:`~snake_gym.physics.Physics` back end then sets in the world."""
        if self.estimate is None:
            raise RuntimeError("call reset() before step()")
        sim = self.sim
        wall = sim.config.pole
        self.alpha_cmd = commanded_gait(self.estimate.alpha, self.alpha_cmd, sim.placement.alpha, rho_a, rho_phi,
                                        phase_reference=self.phase_reference,
                                        amplitude_reference=self.amplitude_reference, press_sign=wall.press_sign,
                                        climb_sign=wall.climb_sign)
        return self.alpha_cmd

    def end_step(self) -> LoopStep:
        """After the world's physics: measure, update the filter, and check for a fall (:meth:`read_feedback`,
        then :meth:`filter_feedback`; :func:`end_steps` does it for many loops, with their filters stacked)."""
        reading = self.read_feedback()
        return reading if isinstance(reading, LoopStep) else self.filter_feedback(reading)

    def read_feedback(self, period: PeriodEnd | None = None) -> Feedback | LoopStep:
        """The first half of :meth:`end_step`, which no filter takes part in: the encoders read (through the
        faults), the monitor's judgement of the reading, and the world's truth.  A :class:`LoopStep` if the
        physics diverged (the step ends there), else the :class:`Feedback` for :meth:`filter_feedback`.
        ``period``: how a :class:`~snake_gym.physics.Physics` back end ended the period
        (:meth:`~snake_gym.physics.Physics.end_period`); None ends it here, on the loop's world."""
        sim = self.sim
        if period is None:
            period = end_period(sim)
        theta = period.theta
        if period.unstable:
            return LoopStep(alpha_cmd=self.alpha_cmd, estimate=self.estimate, truth=None, fell=False, unstable=True,
                            estimator_failed=False)
        dropped, delay = False, 0
        if self._encoders is not None:
            theta, delay = self._encoders.read(sim.time_s, theta)
            dropped = theta is None
        use, error = None, None
        if not dropped and self.fault_detection:
            try:
                use = self.encoder_monitor.check_reading(theta)
            except ValueError as err:  # as before the split: a failure of the filter's step, not of the world's
                error = err
        return Feedback(theta=theta, dropped=dropped, delay=delay, use=use, truth=period.truth,
                        dt=sim.config.control_dt_s, error=error)

    def filter_feedback(self, feedback: Feedback, stepped: GaitEstimate | ValueError | None = None) -> LoopStep:
        """The second half of :meth:`end_step`: the filter's update with ``feedback``, the monitors, and the
        fall.  ``stepped``: for a :attr:`Feedback.plain` reading, the result of ``ekf.step(theta, dt)`` made
        already (a stacked step, :func:`end_steps`: the estimate or the ``ValueError`` that refused it);
        None: made here."""
        theta, dt, dropped = feedback.theta, feedback.dt, feedback.dropped
        reset, refused, left_out = False, False, None
        monitor = self.encoder_monitor
        try:
            if feedback.error is not None:
                raise feedback.error
            if dropped:
                self.estimate = self.ekf.predict(dt)
            elif not self.fault_detection:  # every reading goes in as it is (a NaN fails the filter)
                self.estimate = _stepped(self.ekf, theta, dt, stepped)
            else:
                use = feedback.use
                if not use.any():  # no encoder is usable: nothing to update with
                    self.estimate = self.ekf.predict(dt)
                    # Judge the readings against the prediction all the same: without an innovation the
                    # monitor could never see a recovered encoder, and none would come back.
                    monitor.observe(theta - self.ekf.gait.angles(self.estimate.alpha))
                    left_out = tuple(range(len(use)))  # this period's update left every joint out
                else:
                    prior = self.estimate
                    # all encoders good: the plain step (a filter without ``use`` still works there)
                    self.estimate = (_stepped(self.ekf, theta, dt, stepped) if use.all()
                                     else self.ekf.step(theta, dt, use=use))
                    monitor.observe(self.ekf.innovation)
                    if not self.divergence_monitor.accept(self.estimate.nis, int(use.sum())):
                        refused = True  # garbage: keep the prediction from the prior instead
                        self.ekf.reset(prior.alpha, prior.alpha_dot, P0=prior.cov)
                        self.estimate = self.ekf.predict(dt)
                        if self.divergence_monitor.diverged:
                            self.estimate = self._reinitialise()
                            reset = True
            failed = False
        except ValueError:
            failed = True
        feedback_info = dict(sample_dropped=dropped, encoders_left_out=monitor.left_out if left_out is None
                             else left_out, estimator_reset=reset, feedback_delay_periods=feedback.delay,
                             update_refused=refused)
        if failed:
            return LoopStep(alpha_cmd=self.alpha_cmd, estimate=self.estimate, truth=None, fell=False, unstable=False,
                            estimator_failed=True, **feedback_info)
        truth = feedback.truth
        self._lost_grip_steps = 0 if truth.n_pole_contacts else self._lost_grip_steps + 1
        fell = (truth.n_ground_contacts > 0
                or self._lost_grip_steps * self.sim.config.control_dt_s >= LOST_GRIP_S - 1e-9)
        return LoopStep(alpha_cmd=self.alpha_cmd, estimate=self.estimate, truth=truth, fell=bool(fell),
                        unstable=False, estimator_failed=False, **feedback_info)

    def _reinitialise(self) -> GaitEstimate:
        """Start the filter afresh at the commanded gait (canonical), zero rates and the initial covariance:
        the command is where the servos are taking the robot, the best guess a diverged filter leaves."""
        alpha, _ = canonical_alpha(self.alpha_cmd)
        if not alpha[1] > 0:  # a commanded amplitude of 0: the placement's shape instead
            alpha = self.sim.placement.alpha
        self.divergence_monitor.reset()
        self.encoder_monitor.reset()
        return self.ekf.reset(alpha, np.zeros(3))
