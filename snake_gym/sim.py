"""The simulator proper: a snake robot on a pole in MuJoCo, reset, settled, stepped and measured.

:class:`SnakePoleSim` is what the environments and the control loop (:mod:`snake_gym.control_loop`) drive.
One :meth:`~SnakePoleSim.step` holds a joint-angle command (from a commanded gait or given directly) for one
control period (20 Hz by default) while the physics runs at its own finer step, then returns the joint angles
the robot's encoders report, with noise.  Privileged truth for scoring (centre-of-mass height, contact and
holding forces, joint torques, mechanical energy) comes from :meth:`~SnakePoleSim.truth`.

Its rooms: the world and its MJCF (:mod:`snake_gym.world`: :class:`~snake_gym.world.SimConfig`, the physics
options), where the robot starts (:mod:`snake_gym.placement`), and the hold at run time (:mod:`snake_gym.hold`).
This module resets (placement, then the settle: ``settle_s`` while the servos squeeze by
``settle_squeeze_rad``, the first half with the robot's weight carried, as a hand places a robot, the second
hanging on by friction; settled states are remembered per placement phase), steps, measures and reports
MuJoCo's warnings and the truth.  Time (``time_s`` and MuJoCo's ``data.time``) restarts at zero after
settling.
"""

from __future__ import annotations

import math
import warnings
import mujoco
import numpy as np

from snake_gym._fast import all_finite
from snake_gym.gait import HelixGait
from snake_gym.hold import HOLD_GRIPS, NOT_HOLDING, Hold, HoldConfig, equality_wrench  # noqa: F401  (public here too)
from snake_gym.kinematics import PoleWrap
from snake_gym.placement import Placement, place_on_pole, wrap_for_pole  # noqa: F401  (wrap_for_pole: public here too)
from snake_gym.physics_warnings import PhysicsWarnings
from snake_gym.truth import SimTruth
from snake_gym.world import SimConfig, world_mjcf

#: A slide while settling beyond this (m) means the placement does not grip: :meth:`SnakePoleSim.reset` warns.
SETTLE_DROP_WARN_M = 0.02

#: Kinds of geom, as :meth:`SnakePoleSim.truth` sorts contacts.
_ROBOT, _POLE, _GROUND, _NOT_ROBOT = 1, 2, 3, -1
#: What :meth:`SnakePoleSim.reset` keeps of a settled robot: everything the next physics step reads (positions,
#: velocities, controls, the solver's warm start, mocap and equality state, time), from which ``mj_forward``
#: recomputes the rest exactly.
_SETTLED_STATE = mujoco.mjtState.mjSTATE_INTEGRATION


class SnakePoleSim:
    """A snake robot on a pole in MuJoCo.

    Args:
        config: the simulation's definition.
        seed: seed of the generator for the encoder noise (re-seed with :meth:`reset`).

    Raises:
        ValueError: at construction, for bad configuration, including a pole the robot cannot wrap at its start.

    Example:
        >>> sim = SnakePoleSim(SimConfig(pole=PoleProfile.constant(0.10)), seed=0)
        >>> theta = sim.reset()
        >>> theta = sim.step(sim.placement.alpha + [0.05, 0.1, 0.0])
        >>> sim.truth().com_height_m  # doctest: +SKIP
    """

    def __init__(self, config: SimConfig | None = None, seed: int | None = None):
        self.config = config = config if config is not None else SimConfig()
        robot = config.robot
        self.gait = HelixGait(robot.n_joints)
        self._set_placement(config.phi0)
        self.model = mujoco.MjModel.from_xml_string(self.mjcf())
        self.data = mujoco.MjData(self.model)
        self._warnings = PhysicsWarnings(self.data)
        m = self.model
        # Where the joints sit in qpos and qvel: consecutive after the free joint, so slices (views, not copies).
        qadr = [m.jnt_qposadr[m.joint(f"joint_{j}").id] for j in range(robot.n_joints)]
        dadr = [m.jnt_dofadr[m.joint(f"joint_{j}").id] for j in range(robot.n_joints)]
        n = robot.n_joints
        if qadr != list(range(qadr[0], qadr[0] + n)) or dadr != list(range(dadr[0], dadr[0] + n)):
            raise AssertionError("the servo joints are expected consecutive in qpos and qvel")
        self._qadr = slice(qadr[0], qadr[0] + robot.n_joints)
        self._dadr = slice(dadr[0], dadr[0] + robot.n_joints)
        self._root_body = m.body("link_0").id
        self._root_qpos = m.jnt_qposadr[m.joint("root").id]
        # For sorting contacts in truth(): for each pair of geoms, what the robot touches (_ROBOT for itself,
        # _POLE, _GROUND, 0 for anything else), or _NOT_ROBOT if neither geom is a link.
        kind = np.zeros(m.ngeom, dtype=np.int8)
        for i in range(m.ngeom):
            name = m.geom(i).name
            kind[i] = _ROBOT if name.startswith("link_") else _POLE if name.startswith("pole_") else 0
        kind[m.geom("ground").id] = _GROUND
        is_link = kind == _ROBOT
        self._pair_kind = np.where(is_link[:, None], kind[None, :], np.where(is_link[None, :], kind[:, None],
                                                                           _NOT_ROBOT)).astype(np.int8)
        if m.opt.cone != mujoco.mjtCone.mjCONE_ELLIPTIC:
            raise AssertionError("truth() reads normal forces as an elliptic cone stores them")
        #: The hold at run time (:class:`~snake_gym.hold.Hold`), or None without one.
        self.hold = Hold(m, self.data, config.hold, robot) if config.hold is not None else None
        self._limit = robot.joint_limit_rad
        self._rng = np.random.default_rng(seed)
        self._n_steps = 0
        self._grip_before = self._theta = None  # carried between a step's parts (begin_step, physics, end_step)
        self.joint_targets_clipped = 0
        #: How far the centre of mass slid (m) between letting go and the end of settling (> 0: down); NaN
        #: before the first :meth:`reset`.
        self.settle_drop_m = float("nan")
        #: Whether :meth:`reset` remembers the settled state per placement phase and restores it next time
        #: (bit-identical to settling again: the settle has no noise and the world is fixed for the life of
        #: this object).  Set False to settle afresh at every reset.  Whoever edits :attr:`model` after a
        #: reset must call :meth:`forget_settled`, or resets would restore states settled in the old world.
        self.cache_settled = True
        self._settled: dict[float, tuple[np.ndarray, float]] = {}

    def forget_settled(self) -> None:
        """Drop the remembered settled states: the next reset at each phase settles again."""
        self._settled.clear()

    # ------------------------------------------------------------------ model
    def check_placement(self, phi0: float) -> None:
        """Raise ``ValueError`` if the robot cannot be placed at temporal position ``phi0`` (rad); the
        placement is remembered, so a later ``reset(phi0=phi0)`` costs nothing extra."""
        self._placement_at(phi0)

    def _set_placement(self, phi0: float) -> None:
        """Wrap the robot round the pole at temporal position ``phi0``; raises (changing nothing) if it cannot."""
        placed = self._placement_at(phi0)
        #: The helix the robot is placed with: its ``alpha`` seeds an estimator as "the commanded gait".
        self.placement: PoleWrap = placed.wrap
        #: Height range (m) the robot's backbone spans at placement.
        self.placement_span_m = placed.span_m
        self._head_pos, self._head_quat = placed.head_pos, placed.head_quat

    def _placement_at(self, phi0: float) -> Placement:
        return place_on_pole(self.config, self.gait, phi0)

    def mjcf(self) -> str:
        """The whole world as MJCF (for inspection: ``print(sim.mjcf())``)."""
        return world_mjcf(self.config, self._head_pos, self._head_quat)

    @property
    def time_s(self) -> float:
        """Simulation time since reset (s): a whole number of control periods, counted, so it does not drift."""
        return self._n_steps * self.config.control_dt_s

    # ------------------------------------------------------------------ loop
    def reset(self, seed: int | None = None, phi0: float | None = None,
              hold_start_s: float | None = None, hold_duration_s: float | None = None) -> np.ndarray:
        """Place the robot wrapped on the pole, let it settle, and return the first measured joint angles.

        ``seed`` re-seeds the encoder noise; ``phi0`` (rad) places the robot at that temporal position from now
        on (by default the last placement's, at first ``config.phi0``).  Placements are remembered, so
        re-placing at a phase seen before costs nothing extra; so are settled states (:attr:`cache_settled`):
        the first reset at a phase runs the settle (``settle_s`` of physics), later ones restore its end state,
        with identical results, in well under a millisecond.

        ``hold_start_s`` moves this episode's hold to start then, ``hold_duration_s`` makes it last that long (s;
        defaults ``config.hold.start_s`` and ``duration_s``), for a task that draws them: neither is part of
        the world, so one world serves every hold time.

        Raises:
            ValueError: ``phi0`` or ``hold_start_s`` is not finite (or negative), ``hold_duration_s`` is not a
                finite positive time, or the robot cannot be placed at ``phi0`` (left as it was).
        """
        if hold_start_s is not None and not (np.isfinite(hold_start_s) and hold_start_s >= 0):
            raise ValueError(f"hold_start_s must be a finite time >= 0, got {hold_start_s!r}")
        if hold_duration_s is not None and not (np.isfinite(hold_duration_s) and hold_duration_s > 0):
            raise ValueError(f"hold_duration_s must be a finite time > 0, got {hold_duration_s!r}")
        if phi0 is not None and phi0 != self.placement.phi:
            self._set_placement(phi0)
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        if self.hold is not None:
            self.hold.reset(hold_start_s, hold_duration_s)
        self._warnings.mark()  # a divergence while settling counts
        settled = self._settled.get(self.placement.phi) if self.cache_settled else None
        if settled is not None:  # the same world, placement and settle as before: its end state, restored
            state, self.settle_drop_m = settled
            mujoco.mj_setState(m, d, state, _SETTLED_STATE)
            mujoco.mj_forward(m, d)
        else:
            self._settle()
            if self.cache_settled and not self.unstable:
                state = np.empty(mujoco.mj_stateSize(m, _SETTLED_STATE))
                mujoco.mj_getState(m, d, state, _SETTLED_STATE)
                self._settled[self.placement.phi] = (state, self.settle_drop_m)
        d.time = 0.0
        self._n_steps = 0
        theta = self.measure()
        if self.settle_drop_m > SETTLE_DROP_WARN_M:  # last, so that an error-raising filter leaves a clean reset
            warnings.warn(f"the robot slid {self.settle_drop_m:.3f} m while settling: it does not grip the "
                          f"{self.config.pole.noun} "
                          "from this placement (try a larger settle_squeeze_rad)", RuntimeWarning, stacklevel=2)
        return theta

    def _settle(self) -> None:
        """Put the robot on the pole at the current placement and let it settle (from reset data)."""
        m, d, cfg = self.model, self.data, self.config
        theta0 = self.gait.angles(self.placement.alpha)
        root = self._root_qpos
        d.qpos[root:root + 3], d.qpos[root + 3:root + 7] = self._head_pos, self._head_quat
        d.qpos[self._qadr] = theta0
        if self.hold is not None:
            self.hold.release()
        # Inside a pipe the coil presses the wall by opening: the squeeze's sign is the wall's.
        squeeze = self.placement.alpha + np.array([0.0, cfg.pole.press_sign * cfg.settle_squeeze_rad, 0.0])
        d.ctrl[:] = np.clip(self.gait.angles(squeeze), -self._limit, self._limit)
        mujoco.mj_forward(m, d)
        # Settle as one puts a robot on a pole by hand: it squeezes first, with its weight carried (gravity
        # off), then is let go for the second half and must hold on by friction alone.
        n_settle = int(round(cfg.settle_s / cfg.physics_dt_s))
        if n_settle:
            gravity = m.opt.gravity.copy()
            m.opt.gravity[:] = 0.0
            try:
                mujoco.mj_step(m, d, nstep=n_settle // 2)
            finally:
                m.opt.gravity[:] = gravity
            mujoco.mj_kinematics(m, d)
            z_released = float(d.subtree_com[self._root_body, 2])
            mujoco.mj_step(m, d, nstep=n_settle - n_settle // 2)
            mujoco.mj_forward(m, d)
            self.settle_drop_m = z_released - float(d.subtree_com[self._root_body, 2])
        else:
            self.settle_drop_m = 0.0

    def step(self, alpha_command=None, *, joint_command=None) -> np.ndarray:
        """Hold a command for one control period and return the measured joint angles (rad, ``(n_joints,)``).

        Give either ``alpha_command = (phi, A, nu)``, turned into joint angles by the helix gait, or
        ``joint_command`` (rad, ``(n_joints,)``).  Commands beyond the joint limits are clipped to them.

        A step is three calls, which a vector environment makes separately (:mod:`snake_gym.vector`):
        :meth:`begin_step` (the command and the hold: Python), :meth:`physics` (MuJoCo, which lets other
        threads run) and :meth:`end_step` (the encoders' reading).
        """
        self.begin_step(alpha_command, joint_command=joint_command)
        self.physics()
        return self.end_step()

    def begin_step(self, alpha_command=None, *, joint_command=None) -> None:
        """The first part of :meth:`step`: set the servos' targets and the hold for the coming period."""
        if (alpha_command is None) == (joint_command is None):
            raise ValueError("give exactly one of alpha_command and joint_command")
        if joint_command is None:
            target = self.gait.angles(alpha_command)
        else:
            target = np.asarray(joint_command, dtype=float)
            if target.shape != (self.gait.n_joints,):
                raise ValueError(f"joint_command must have shape ({self.gait.n_joints},), got {target.shape}")
        if not all_finite(target):
            raise ValueError("the command has non-finite joint angles")
        d = self.data
        np.maximum(np.minimum(target, self._limit, out=d.ctrl), -self._limit, out=d.ctrl)  # np.clip, cheaper
        #: How many joint targets of the last command lay beyond the joint range and were clipped to it.
        self.joint_targets_clipped = int(np.count_nonzero(d.ctrl != target))
        self._grip_before = None
        if self.hold is not None:
            self.hold.update(self.time_s, self.config.control_dt_s)
            self._grip_before = self.hold.grip_position()
        self._theta = None

    def physics(self) -> None:
        """The second part of :meth:`step`: one control period of MuJoCo's physics (with a feedback latency,
        the encoders are read the latency before its end)."""
        cfg = self.config
        latency = cfg.n_latency_steps
        if latency:
            mujoco.mj_step(self.model, self.data, nstep=cfg.n_substeps - latency)
            self._theta = self.measure()
            mujoco.mj_step(self.model, self.data, nstep=latency)
        else:
            mujoco.mj_step(self.model, self.data, nstep=cfg.n_substeps)

    def end_step(self) -> np.ndarray:
        """The last part of :meth:`step`: the measured joint angles (rad)."""
        theta = self._theta if self._theta is not None else self.measure()
        self._theta = None
        if self._grip_before is not None:
            self.hold.add_grip_work(self._grip_before)
        self._n_steps += 1
        return theta

    @property
    def hand_closed(self) -> bool:
        """True while the hand holds the robot."""
        return self.hold is not None and self.hold.closed

    @property
    def hold_start_s(self) -> float | None:
        """When this episode's hold starts (s; see :meth:`reset`), or None without a hold."""
        return self.hold.start_s if self.hold is not None else None

    @property
    def hold_duration_s(self) -> float | None:
        """How long this episode's hold lasts (s; see :meth:`reset`), or None without a hold."""
        return self.hold.duration_s if self.hold is not None else None

    def physics_warnings(self) -> dict[str, int]:
        """MuJoCo's warnings issued since the last :meth:`reset` (the settle included): name (``"BADQACC"``,
        ``"CONTACTFULL"``, ...) -> how many times; empty when there were none.  MuJoCo also prints each kind's
        first one to stdout and ``MUJOCO_LOG.TXT``."""
        return self._warnings.counts()

    def describe_warnings(self) -> str:
        """The warnings of :meth:`physics_warnings` in words, with MuJoCo's index of the last one
        (``"BADQACC x1 (last at DOF 6)"``); ``""`` when there were none."""
        return self._warnings.describe()

    @property
    def unstable(self) -> bool:
        """True if the physics has diverged since the last :meth:`reset`: a non-finite state, or one of MuJoCo's
        bad position, velocity or acceleration warnings (MuJoCo then resets the data itself, so the state is no
        longer the robot's)."""
        d = self.data
        return (self._warnings.diverged()
                or not (all_finite(d.qpos) and all_finite(d.qvel)))

    def measure(self) -> np.ndarray:
        """Joint angles as the encoders report them: truth plus Gaussian noise (rad, ``(n_joints,)``)."""
        theta = self.data.qpos[self._qadr]
        noise = self.config.encoder_noise_rad
        return theta + noise * self._rng.standard_normal(theta.size) if noise > 0 else theta.copy()

    # ------------------------------------------------------------------ truth
    def truth(self) -> SimTruth:
        """Privileged state for scoring (see :class:`SimTruth`)."""
        m, d = self.model, self.data
        com_x, com_y, com_z = d.subtree_com[self._root_body].tolist()
        normal, n_contacts, n_ground, penetration = 0.0, 0, 0, 0.0
        if d.ncon:
            contacts = d.contact
            geom = contacts.geom
            pair = self._pair_kind[geom[:, 0], geom[:, 1]]  # what touches the robot, if it is one of the two
            with_robot = pair != _NOT_ROBOT
            touching = contacts.dist[with_robot]
            if touching.size:
                penetration = -float(np.minimum.reduce(touching))
            on_pole = pair == _POLE
            # With an elliptic cone a contact's first constraint row is its normal force (what
            # mj_contactForce reads); a contact outside the solver (efc_address -1) carries none.
            rows = contacts.efc_address[on_pole]
            normal = float(np.add.reduce(d.efc_force[rows[rows >= 0]]))
            n_contacts = int(np.count_nonzero(on_pole))
            n_ground = int(np.count_nonzero(pair == _GROUND))
        held = self.hold.truth() if self.hold is not None else NOT_HOLDING
        # Energy on demand, not MuJoCo's energy flag, which would compute it at every physics step.
        mujoco.mj_energyPos(m, d)
        mujoco.mj_energyVel(m, d)
        potential, kinetic = float(d.energy[0]), float(d.energy[1])
        return SimTruth(
            time_s=self.time_s,
            com_height_m=com_z,
            com_radius_m=math.hypot(com_x, com_y),
            joint_angles_rad=d.qpos[self._qadr].copy(),
            joint_velocity_rad_s=d.qvel[self._dadr].copy(),
            joint_torque_nm=d.actuator_force + d.qfrc_damper[self._dadr],
            servo_torque_nm=d.actuator_force.copy(),
            contact_normal_force_n=normal,
            n_pole_contacts=n_contacts,
            n_ground_contacts=n_ground,
            max_penetration_m=max(penetration, 0.0),
            **held,
            kinetic_energy_j=kinetic,
            potential_energy_j=potential,
        )
