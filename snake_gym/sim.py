"""The simulated snake on a pole: the MuJoCo world, placement at reset, the control loop and what it reports.

:class:`SnakePoleSim` is what the environments wrap.  One :meth:`~SnakePoleSim.step` holds a joint-angle
command (from a commanded gait or given directly) for one control period (20 Hz by default) while the physics
runs at its own finer step, then returns the joint angles the robot's encoders report, with noise.  Privileged
truth for scoring (centre-of-mass height, contact and holding forces, joint torques, mechanical energy) comes
from :meth:`~SnakePoleSim.truth`.

Physics (method.md sections 1 and 5).  Capsule links with condim 4 (sliding and torsional friction; rolling
is free, as a round module rolls on a pole), an elliptic friction cone and ``impratio`` 10 so that a squeezed
grip holds with little creep, the ``implicitfast`` integrator for the servo and back-EMF damping, gravity
9.81 m/s^2, a 2.5 ms step, MuJoCo's sparse Jacobian (the same results as dense, faster), and the pole's
constant stretches built from capsules (:mod:`snake_gym.pole`).  ``scripts/physics_settings.py`` is the
evidence for the step and the options.  Nothing pushes the robot along the pole: it climbs only if rolling
inside a helix that squeezes the pole, with friction, makes it climb.

The hold (:class:`HoldConfig`) closes on one link where it is when the hold begins (at the first control
period starting at or after its start time) and lets go when its time window ends.  A ``"vise"`` grip (the
default; a MuJoCo ``weld`` to a mocap body) holds the link's position and orientation, a ``"translation"``
grip (``connect``) only its midpoint; their constraint's force and torque are what the vise must supply
(``hold_force_n``, ``hold_torque_nm``), and they are stiff (``timeconst_s`` 0.01 s): the held point moves
under a millimetre.  A ``"hand"`` grip is a person's (:mod:`snake_gym.hand`): the force and torque reported
are what the person's arm and wrist supply, and the arm gives way by centimetres.

Placement: at reset the robot is put on the pole already wrapped, its joints at the helix gait that
:func:`~snake_gym.kinematics.helix_for_pole` computes for the pole's diameter there, its helix axis on the
pole's axis, the closest link touching the pole and none inside it, the head at the bottom; then it settles
for ``settle_s`` while its servos squeeze by ``settle_squeeze_rad``: the first half with its weight carried
(gravity off, as a hand places a robot), the second hanging on by friction.  Time (``time_s`` and MuJoCo's
``data.time``) restarts at zero after settling.  With this placement a positive phi rate climbs and a
negative one descends.
"""

from __future__ import annotations

import functools
import math
import warnings
from dataclasses import dataclass, field

import mujoco
import numpy as np

from snake_gym._fast import all_finite
from snake_gym.gait import HelixGait
from snake_gym.hand import ARM_SLIDES, SLIP_ABOUT, SLIP_ALONG, WRIST, HumanHand, hand_body_xml
from snake_gym.kinematics import PoleWrap, forward_kinematics, helix_for_pole
from snake_gym.pole import POLE_PRIMITIVES, PoleProfile
from snake_gym.setups import HOLD_DURATION_S, HOLD_START_S
from snake_gym.robot import SnakeRobotConfig, robot_actuators_xml, robot_body_xml, robot_defaults_xml


#: A slide while settling beyond this (m) means the placement does not grip: :meth:`SnakePoleSim.reset` warns.
SETTLE_DROP_WARN_M = 0.02

#: :func:`~snake_gym.kinematics.helix_for_pole`, remembered (same arguments): it costs about 0.1 s (a root search over helix
#: fits) and depends only on the pole's diameter, the modules' size and the placement gait, so simulations
#: rebuilt with other servo gains, masses or rates (domain randomisation) or re-placed at a phase seen before
#: reuse it.  The returned :class:`~snake_gym.kinematics.PoleWrap` is frozen; nothing mutates its arrays.
wrap_for_pole = functools.lru_cache(maxsize=1024)(helix_for_pole)
#: MuJoCo's warnings that the state diverged (it resets the data when it issues them).
_BADQPOS, _BADQVEL, _BADQACC = (int(mujoco.mjtWarning.mjWARN_BADQPOS), int(mujoco.mjtWarning.mjWARN_BADQVEL),
                                int(mujoco.mjtWarning.mjWARN_BADQACC))
#: MuJoCo's warning names by index into ``data.warning`` (``mjWARN_BADQACC`` -> ``"BADQACC"``), and what each
#: one's ``lastinfo`` counts (MuJoCo's own messages: ``engine_io.c``'s ``mju_warningText``).
_WARNING_NAMES = tuple(name[len("mjWARN_"):] for name, value in sorted(mujoco.mjtWarning.__members__.items(),
                                                                       key=lambda kv: int(kv[1]))
                       if name != "mjNWARNING")
_WARNING_INFO = {"INERTIA": "body", "CONTACTFULL": "contacts", "CNSTRFULL": "constraints", "BADQPOS": "DOF",
                 "BADQVEL": "DOF", "BADQACC": "DOF", "BADCTRL": "actuator"}
#: Kinds of geom, as :meth:`SnakePoleSim.truth` sorts contacts.
_ROBOT, _POLE, _GROUND, _NOT_ROBOT = 1, 2, 3, -1
#: What :meth:`SnakePoleSim.reset` keeps of a settled robot: everything the next physics step reads (positions,
#: velocities, controls, the solver's warm start, mocap and equality state, time), from which ``mj_forward``
#: recomputes the rest exactly.
_SETTLED_STATE = mujoco.mjtState.mjSTATE_INTEGRATION


#: How a hold grips: a vise of position and orientation, a vise of position only, a person's hand.
HOLD_GRIPS = ("vise", "translation", "hand")


@dataclass(frozen=True)
class HoldConfig:
    """A hand that holds the robot: ``link`` is held from ``start_s`` for ``duration_s`` (s, simulation time
    after reset).

    ``grip="vise"`` is a vise: it holds the link's position and orientation rigidly (MuJoCo ``weld`` to a fixed
    point), ``"translation"`` only its midpoint, leaving it free to turn (``connect``).  ``timeconst_s`` sets
    their softness (MuJoCo solref time constant; for ``"hand"`` that of the grip's hold across the module).
    ``grip="hand"`` is a person's hand, ``hand`` (:class:`~snake_gym.hand.HumanHand`): a compliant arm and a
    friction grip of finite squeeze that closes over time and lets the module slip (:mod:`snake_gym.hand`).
    The default holds link 0, the lowest module (the head is at the bottom), as one holds a climbing snake
    back by its end."""

    link: int = 0
    start_s: float = HOLD_START_S
    duration_s: float = HOLD_DURATION_S
    timeconst_s: float = 0.01
    grip: str = "vise"
    hand: HumanHand = field(default_factory=HumanHand)

    def __post_init__(self):
        if self.start_s < 0 or self.duration_s <= 0 or self.timeconst_s <= 0:
            raise ValueError("hold start_s must be >= 0 and duration_s, timeconst_s > 0")
        if self.grip not in HOLD_GRIPS:
            raise ValueError(f"hold grip must be one of {HOLD_GRIPS}, got {self.grip!r}")
        if not isinstance(self.hand, HumanHand):
            raise ValueError(f"hold hand must be a HumanHand, got {self.hand!r}")

    def active(self, time_s: float, start_s: float | None = None) -> bool:
        """Whether the hand holds at ``time_s`` (s), for a hold starting at ``start_s`` (default ``self.start_s``)."""
        start = self.start_s if start_s is None else start_s
        eps = 1e-9  # time is a count of control periods times their length: allow its rounding
        return start - eps <= time_s < start + self.duration_s - eps


@dataclass(frozen=True)
class SimConfig:
    """Everything that defines a simulation (SI units).

    Attributes:
        robot: the snake.
        pole: the pole's diameter profile.
        physics_dt_s: MuJoCo time step.  2.5 ms, the coarsest step dividing the 50 ms period whose results
            stay within 2 % (climb speeds) and 5 % (held forces) of a 1 ms step (``scripts/physics_settings.py``).
        control_dt_s: command and feedback period (0.05 s: the paper's ~20 Hz); a multiple of the physics step.
        encoder_noise_rad: standard deviation of the Gaussian noise on every reported joint angle.
        feedback_latency_s: age of the reported joint angles at the end of a control period (s): the encoders
            are read this long before the period ends (a whole number of physics steps, less than a period).
        nu: spatial frequency of the gait the robot is placed with (rad/joint), its amplitude solved for the
            pole; ``None`` lets :func:`~snake_gym.kinematics.helix_for_pole` choose both.
        wrap_amplitude_rad: with ``nu = None``, fixes the placement amplitude and solves ``nu``; ``None`` (the
            default) solves both along ``A = 3 nu``, which keeps a squeeze tightening the coil.
        phi0: temporal position (rad) of the placement gait: where the modules sit along the helix at the start.
        start_height_m: height of the robot's lowest point above the ground at placement.
        settle_s: time to settle on the pole at reset, squeezing by ``settle_squeeze_rad``: the first half with
            the robot's weight carried (as a hand places it), the second hanging on by friction.
        settle_squeeze_rad: amplitude above the placement gait held while settling.  0.2 rad, twice the
            paper's rho_A: the discrete chain's coil is uneven (at placement its links sit 0-12 mm off the
            pole), and at some phases 0.1 rad did not close the gap on a 5 cm pole; 0.2 gripped at every one
            of 12 phases tried on 5-15 cm poles, 6 of which ``tests/test_sim.py`` checks.
        impratio: MuJoCo's frictional-to-normal impedance ratio (elliptic cones).
        noslip_iterations: MuJoCo's noslip solver iterations (0: off); cuts the creep of a held grip.
        hold: a hand holding the robot, or ``None``.
        pole_primitive: what the pole's constant stretches are built from, ``"capsule"`` (the default: exact
            and analytic against the capsule links) or ``"cylinder"`` (MuJoCo's general convex collider, about
            five times slower in the narrow phase); see :mod:`snake_gym.pole`.
    """

    robot: SnakeRobotConfig = field(default_factory=SnakeRobotConfig)
    pole: PoleProfile = field(default_factory=lambda: PoleProfile.constant(0.10))
    physics_dt_s: float = 0.0025
    control_dt_s: float = 0.05
    encoder_noise_rad: float = 0.01
    feedback_latency_s: float = 0.0
    nu: float | None = None
    wrap_amplitude_rad: float | None = None
    phi0: float = 0.0
    start_height_m: float = 0.4
    settle_s: float = 1.0
    settle_squeeze_rad: float = 0.2
    impratio: float = 10.0
    noslip_iterations: int = 0
    hold: HoldConfig | None = None
    pole_primitive: str = "capsule"

    def __post_init__(self):
        for name in ("physics_dt_s", "control_dt_s"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be positive, got {value!r}")
        ratio = self.control_dt_s / self.physics_dt_s
        if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
            raise ValueError(f"control_dt_s ({self.control_dt_s}) must be a whole multiple of physics_dt_s "
                             f"({self.physics_dt_s})")
        latency = self.feedback_latency_s / self.physics_dt_s
        if not (0 <= self.feedback_latency_s < self.control_dt_s and abs(latency - round(latency)) < 1e-6):
            raise ValueError(f"feedback_latency_s ({self.feedback_latency_s}) must be a whole number of physics "
                             f"steps ({self.physics_dt_s} s), at least 0 and under control_dt_s "
                             f"({self.control_dt_s})")
        if not (self.encoder_noise_rad >= 0 and self.settle_s >= 0 and self.start_height_m >= 0
                and self.impratio >= 1 and self.noslip_iterations >= 0):
            raise ValueError("encoder_noise_rad, settle_s, start_height_m, noslip_iterations must be >= 0 and "
                             "impratio >= 1")
        if self.pole_primitive not in POLE_PRIMITIVES:
            raise ValueError(f"pole_primitive must be one of {POLE_PRIMITIVES}, got {self.pole_primitive!r}")
        if self.hold is not None and not 0 <= self.hold.link <= self.robot.n_joints:
            raise ValueError(f"hold.link must name a link 0..{self.robot.n_joints}, got {self.hold.link}")

    @property
    def n_substeps(self) -> int:
        return int(round(self.control_dt_s / self.physics_dt_s))

    @property
    def n_latency_steps(self) -> int:
        return int(round(self.feedback_latency_s / self.physics_dt_s))


@dataclass(frozen=True)
class SimTruth:
    """Privileged state for scoring, at the end of a control period (SI units).

    Joint angles and velocities are those after the period's last physics step; quantities MuJoCo computes
    inside a step (centre of mass, contacts and their forces, constraint forces) are those of the start of that
    last step, one physics step (2.5 ms by default) earlier.  Recomputing them would cost half a step per
    period.  The potential energy is that of the start of the last step too; the kinetic energy is computed
    from the final velocities (with the mass matrix of the start of the step).

    Attributes:
        time_s: simulation time since reset.
        com_height_m: height of the robot's centre of mass.
        com_radius_m: horizontal distance of the centre of mass from the pole axis.
        joint_angles_rad: true joint angles, ``(n_joints,)``.
        joint_velocity_rad_s: ``(n_joints,)``.
        joint_torque_nm: torque the motors apply (servo torque less back-EMF), ``(n_joints,)``.
        servo_torque_nm: the servos' torque command before back-EMF, ``clip(kp e, +-peak_torque_nm)``,
            ``(n_joints,)``: at ``+-peak_torque_nm`` a servo is saturated.
        contact_normal_force_n: sum of the normal forces between the robot and the pole.
        n_pole_contacts: number of robot-pole contacts.
        n_ground_contacts: number of robot-ground contacts.
        max_penetration_m: deepest penetration of any contact of the robot, with the pole, the ground or itself
            (0 if none).
        hold_force_n: magnitude of the force the hand applies (0 when not holding); for a ``"hand"`` grip, the
            force the person's arm supplies (its springs and dampers), which is what the person feels.
        hold_torque_nm: magnitude of the torque the hand applies about the held point (a ``"vise"`` grip, the
            link's frame origin; a translation grip applies none); for a ``"hand"`` grip the torque the
            person's wrist supplies.
        hold_displacement_m: how far the held point has moved from where the hand closed (0 when not holding).
        hold_slip_m, hold_twist_rad: how far the module has slipped along and turned about its axis in the grip
            since the hand closed (a ``"hand"`` grip; 0 otherwise).
        arm_displacement_m: how far the person's palm has been pushed from where it closed (``"hand"``).
        hold_squeeze_n: the grip's normal force now (``"hand"``; it rises over ``close_time_s``).
        grip_work_j: the work the module's slipping and turning has done against the grip's friction since the
            hand closed (J): the rubbing the person's skin takes.  Summed per control period from the friction
            limit and how far the module moved in the grip, so motion back and forth within one period counts
            only its net.
        kinetic_energy_j, potential_energy_j: mechanical energy of the world (potential from the ground): the
            robot's, and for a ``"hand"`` grip also the hand's (its palm's weight, parked 1 m below the ground
            until it closes, and its arm's springs), which jumps when the hand closes.
    """

    time_s: float
    com_height_m: float
    com_radius_m: float
    joint_angles_rad: np.ndarray
    joint_velocity_rad_s: np.ndarray
    joint_torque_nm: np.ndarray
    servo_torque_nm: np.ndarray
    contact_normal_force_n: float
    n_pole_contacts: int
    n_ground_contacts: int
    max_penetration_m: float
    hold_force_n: float
    hold_torque_nm: float
    hold_displacement_m: float
    hold_slip_m: float
    hold_twist_rad: float
    arm_displacement_m: float
    hold_squeeze_n: float
    grip_work_j: float
    kinetic_energy_j: float
    potential_energy_j: float

    @property
    def mechanical_energy_j(self) -> float:
        return self.kinetic_energy_j + self.potential_energy_j


def _rotation_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation taking unit vector ``a`` to unit vector ``b``."""
    v, c = np.cross(a, b), float(a @ b)
    if c < -1 + 1e-12:  # opposite: half a turn about any perpendicular axis
        p = np.cross(a, [1.0, 0, 0] if abs(a[0]) < 0.9 else [0, 1.0, 0])
        p /= np.linalg.norm(p)
        return 2 * np.outer(p, p) - np.eye(3)
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + vx + vx @ vx / (1 + c)


def equality_wrench(model: mujoco.MjModel, data: mujoco.MjData, eq_id: int, point) -> tuple[np.ndarray, np.ndarray]:
    """Force (N) and torque (N m, about ``point``) that equality constraint ``eq_id`` applies to its first body.

    Read from the constraint's generalised force ``J^T f`` rather than from ``efc_force`` itself, whose rows
    are in MuJoCo's internal scaling (a weld's rotational rows carry a factor of two).  Exact whenever the body
    has six degrees of freedom above it, as every link of the free-floating snake has.  Both in world axes.
    """
    rows = (data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY) & (data.efc_id == eq_id)
    f = np.where(rows, data.efc_force, 0.0)
    qfrc = np.zeros(model.nv)
    mujoco.mj_mulJacTVec(model, data, qfrc, f)
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    mujoco.mj_jac(model, data, jacp, jacr, np.asarray(point, dtype=float), model.eq_obj1id[eq_id])
    jac_t = np.vstack([jacp, jacr]).T
    wrench, *_ = np.linalg.lstsq(jac_t, qfrc, rcond=None)
    if np.linalg.norm(jac_t @ wrench - qfrc) > 1e-8 * max(np.linalg.norm(qfrc), 1e-12):
        raise ValueError("the constraint force is not a wrench on the body (does it have six degrees of freedom "
                         "above it?)")
    return wrench[:3], wrench[3:]


#: What the world looks like (no physics in it): a sky, a tiled ground whose 0.5 m tiles show scale and
#: motion, soft headlight and haze.  The textures are small, so that rebuilding a drawn world stays cheap.
SCENE_VISUAL_XML = """<visual>
<headlight ambient="0.25 0.25 0.25" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>
<rgba haze="0.55 0.65 0.75 1"/>
<global azimuth="60" elevation="-15"/>
<quality shadowsize="2048"/>
</visual>"""
SCENE_ASSETS_XML = """<texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.7 0.85" rgb2="0.1 0.15 0.25" width="64" height="384"/>
<texture name="ground" type="2d" builtin="checker" rgb1="0.32 0.36 0.3" rgb2="0.26 0.3 0.25" mark="edge" markrgb="0.5 0.55 0.45" width="128" height="128"/>
<material name="ground" texture="ground" texuniform="true" texrepeat="2 2" reflectance="0.05"/>"""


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
        # The held point, in the link's frame: a weld holds the link's frame (its origin), a connect one point,
        # mid-link.  The hand's mocap frame is put on the link's when the hold begins, so it is the same point
        # in the hand's frame.
        self._hold_anchor_local = np.zeros(3)
        if config.hold is not None and config.hold.grip == "translation":
            self._hold_anchor_local = np.array([robot.module_length_m / 2, 0.0, 0.0])
        self.model = mujoco.MjModel.from_xml_string(self.mjcf())
        self.data = mujoco.MjData(self.model)
        self._warning_counts = self.data.warning.number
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
        self._hold_eq = m.equality("hold").id if config.hold is not None else None
        self._hand = config.hold.hand if config.hold is not None and config.hold.grip == "hand" else None
        if self._hand is not None:
            jnt = {name: m.joint(name).id for name in (*ARM_SLIDES, WRIST, SLIP_ALONG, SLIP_ABOUT)}
            self._arm_dofs = np.array([m.jnt_dofadr[jnt[n]] for n in ARM_SLIDES])
            self._wrist_dofs = m.jnt_dofadr[jnt[WRIST]] + np.arange(3)
            self._slip_dofs = np.array([m.jnt_dofadr[jnt[SLIP_ALONG]], m.jnt_dofadr[jnt[SLIP_ABOUT]]])
            self._arm_qpos = np.array([m.jnt_qposadr[jnt[n]] for n in ARM_SLIDES])
            self._slip_qpos = np.array([m.jnt_qposadr[jnt[SLIP_ALONG]], m.jnt_qposadr[jnt[SLIP_ABOUT]]])
            first, last = m.jnt_qposadr[jnt[ARM_SLIDES[0]]], m.jnt_qposadr[jnt[SLIP_ABOUT]] + 1
            dof0, dof1 = m.jnt_dofadr[jnt[ARM_SLIDES[0]]], m.jnt_dofadr[jnt[SLIP_ABOUT]] + 1
            if (last - first, dof1 - dof0) != (3 + 4 + 2, 3 + 3 + 2):  # slides, ball, slip slide and hinge
                raise AssertionError("the hand's joints are expected consecutive in qpos and qvel")
            self._hand_qpos = slice(first, last)  # the hand's joints, in model order
            self._hand_qpos0 = m.qpos0[first:last].copy()
            self._hand_dofs = slice(dof0, dof1)
            self._grip_limits = np.array([self._hand.axial_grip_n(), self._hand.twist_grip_nm(robot.module_radius_m)])
        self._hand_closed_at, self._squeeze_n, self._grip_work_j = None, 0.0, 0.0
        #: When this episode's hold starts (s; see :meth:`reset`).
        self.hold_start_s = config.hold.start_s if config.hold is not None else None
        if self._hold_eq is not None:
            self._hand_mocap = m.body_mocapid[m.body("hand").id]
            if m.eq_type[self._hold_eq] == mujoco.mjtEq.mjEQ_CONNECT:
                m.eq_data[self._hold_eq, 3:6] = self._hold_anchor_local  # MuJoCo computed it from qpos0
        self._limit = robot.joint_limit_rad
        self._rng = np.random.default_rng(seed)
        self._n_steps = 0
        self._divergence_warnings = 0
        self._warnings_at_reset = np.zeros_like(self._warning_counts)
        self._n_warnings_at_reset = 0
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

    def __getstate__(self):
        state = self.__dict__.copy()
        del state["_warning_counts"]  # a view into self.data: rebuilt on the unpickled data
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._warning_counts = self.data.warning.number

    # ------------------------------------------------------------------ model
    def check_placement(self, phi0: float) -> None:
        """Raise ``ValueError`` if the robot cannot be placed at temporal position ``phi0`` (rad); the
        placement is remembered, so a later ``reset(phi0=phi0)`` costs nothing extra."""
        self._placement_at(phi0)

    def _set_placement(self, phi0: float) -> None:
        """Wrap the robot round the pole at temporal position ``phi0``; raises (changing nothing) if it cannot."""
        wrap, head_pos, head_quat, span = self._placement_at(phi0)
        #: The helix the robot is placed with: its ``alpha`` seeds an estimator as "the commanded gait".
        self.placement: PoleWrap = wrap
        #: Height range (m) the robot's backbone spans at placement.
        self.placement_span_m = span
        self._head_pos, self._head_quat = head_pos, head_quat

    def _placement_at(self, phi0: float) -> tuple[PoleWrap, np.ndarray, np.ndarray, tuple[float, float]]:
        if not np.isfinite(phi0):
            raise ValueError(f"phi0 must be finite, got {phi0!r}")
        config, robot = self.config, self.config.robot
        start_diameter = float(config.pole.diameter_at(config.start_height_m))
        wrap = wrap_for_pole(start_diameter, robot.module_length_m, robot.module_radius_m,
                              n_joints=robot.n_joints, nu=config.nu, amplitude=config.wrap_amplitude_rad,
                              phi=float(phi0))
        head_pos, head_quat, span = self._place(wrap)
        z_check = np.linspace(span[0], span[1], 50)
        if np.ptp(config.pole.diameter_at(z_check)) > 0:
            raise ValueError(f"the robot is placed across a change of pole diameter (it spans {span[0]:.3f}-"
                             f"{span[1]:.3f} m); move the change above {span[1]:.3f} m or lower start_height_m")
        if span[1] + robot.module_radius_m > config.pole.top_m:
            raise ValueError(f"the robot reaches {span[1]:.3f} m, above the pole's top ({config.pole.top_m} m)")
        return wrap, head_pos, head_quat, span

    def _place(self, wrap: PoleWrap) -> tuple[np.ndarray, np.ndarray, tuple[float, float]]:
        """Head pose that puts the wrapped chain's helix axis on the pole axis (world z through the origin)."""
        cfg = self.config
        points, _ = forward_kinematics(self.gait.angles(wrap.alpha), cfg.robot.module_length_m)
        # The head is at the bottom, the backbone running up the pole (head -> tail along +z): with the helix
        # gait's handedness this makes a positive phi rate climb (checked in tests/test_paper_experiments.py).
        rot = _rotation_between(wrap.fit.axis_dir, np.array([0.0, 0.0, 1.0]))
        offset = -rot @ wrap.fit.axis_point
        offset[2] = 0.0
        world = points @ rot.T + offset
        offset[2] = cfg.start_height_m + cfg.robot.module_radius_m - world[:, 2].min()
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, rot.ravel())
        z = world[:, 2] + offset[2]
        return offset, quat, (float(z.min()), float(z.max()))

    def mjcf(self) -> str:
        """The whole world as MJCF (for inspection: ``print(sim.mjcf())``)."""
        cfg, robot = self.config, self.config.robot
        pole_assets, pole_geoms = cfg.pole.mjcf(cfg.pole_primitive)
        hold, hand = "", ""
        if cfg.hold is not None:
            anchor = " ".join(f"{v:.12g}" for v in self._hold_anchor_local)
            kind, extra = ("weld", f' anchor="{anchor}" relpose="0 0 0 1 0 0 0"') if cfg.hold.grip != "translation" \
                else ("connect", f' anchor="{anchor}"')
            held_by = "hand_grip" if cfg.hold.grip == "hand" else "hand"
            hold = (f'<equality><{kind} name="hold" body1="link_{cfg.hold.link}" body2="{held_by}"'
                    f'{extra} active="false" solref="{cfg.hold.timeconst_s:.6g} 1" solimp="0.99 0.999 0.001"/>'
                    '</equality>')
            hand = (hand_body_xml(cfg.hold.hand, robot.link_mass_kg, robot.module_radius_m)
                    if cfg.hold.grip == "hand" else '<body name="hand" mocap="true" pos="0 0 -1"/>')
        noslip = f' noslip_iterations="{cfg.noslip_iterations}"' if cfg.noslip_iterations else ""
        return f"""<mujoco model="snake_on_pole">
<compiler angle="radian" autolimits="true"/>
<option timestep="{cfg.physics_dt_s:.9g}" integrator="implicitfast" cone="elliptic" impratio="{cfg.impratio:.6g}"
        gravity="0 0 -9.81" jacobian="sparse"{noslip}/>
<default>
{robot_defaults_xml(robot)}
<default class="pole"><geom condim="4" friction="{robot.friction:.6g} 0.005 0.0001" rgba="0.8 0.8 0.75 1"/></default>
</default>
{SCENE_VISUAL_XML}
<asset>
{SCENE_ASSETS_XML}
{pole_assets}
</asset>
<worldbody>
<light pos="0 0 3" dir="0 0 -1" directional="true" diffuse="0.6 0.6 0.6" specular="0.2 0.2 0.2"/>
<light pos="1 -1 2.5" dir="-0.4 0.4 -1" diffuse="0.35 0.35 0.35" specular="0 0 0" castshadow="false"/>
<geom name="ground" type="plane" size="3 3 0.1" material="ground"/>
{pole_geoms}
{robot_body_xml(robot, self._head_pos, self._head_quat)}
{hand}
</worldbody>
{hold}
<actuator>
{robot_actuators_xml(robot)}
</actuator>
</mujoco>"""

    @property
    def time_s(self) -> float:
        """Simulation time since reset (s): a whole number of control periods, counted, so it does not drift."""
        return self._n_steps * self.config.control_dt_s

    # ------------------------------------------------------------------ loop
    def reset(self, seed: int | None = None, phi0: float | None = None,
              hold_start_s: float | None = None) -> np.ndarray:
        """Place the robot wrapped on the pole, let it settle, and return the first measured joint angles.

        ``seed`` re-seeds the encoder noise; ``phi0`` (rad) places the robot at that temporal position from now
        on (by default the last placement's, at first ``config.phi0``).  Placements are remembered, so
        re-placing at a phase seen before costs nothing extra; so are settled states (:attr:`cache_settled`):
        the first reset at a phase runs the settle (``settle_s`` of physics), later ones restore its end state,
        with identical results, in well under a millisecond.

        ``hold_start_s`` moves this episode's hold to start then (s; default ``config.hold.start_s``), for a
        task that draws it.

        Raises:
            ValueError: ``phi0`` or ``hold_start_s`` is not finite (or negative), or the robot cannot be placed
                at ``phi0`` (left as it was).
        """
        if hold_start_s is not None and not (np.isfinite(hold_start_s) and hold_start_s >= 0):
            raise ValueError(f"hold_start_s must be a finite time >= 0, got {hold_start_s!r}")
        if phi0 is not None and phi0 != self.placement.phi:
            self._set_placement(phi0)
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        if self.config.hold is not None:
            self.hold_start_s = self.config.hold.start_s if hold_start_s is None else float(hold_start_s)
        if self._hand is not None:  # the hand open, as it is until the hold begins
            self._set_squeeze(0.0)
            self._hand_closed_at, self._grip_work_j = None, 0.0
        self._divergence_warnings = self._count_divergence_warnings()  # a divergence while settling counts
        self._warnings_at_reset = self._warning_counts.copy()
        self._n_warnings_at_reset = int(self._warnings_at_reset.sum())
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
            warnings.warn(f"the robot slid {self.settle_drop_m:.3f} m while settling: it does not grip the pole "
                          "from this placement (try a larger settle_squeeze_rad)", RuntimeWarning, stacklevel=2)
        return theta

    def _settle(self) -> None:
        """Put the robot on the pole at the current placement and let it settle (from reset data)."""
        m, d, cfg = self.model, self.data, self.config
        theta0 = self.gait.angles(self.placement.alpha)
        root = self._root_qpos
        d.qpos[root:root + 3], d.qpos[root + 3:root + 7] = self._head_pos, self._head_quat
        d.qpos[self._qadr] = theta0
        if self._hold_eq is not None:
            d.eq_active[self._hold_eq] = 0
        squeeze = self.placement.alpha + np.array([0.0, cfg.settle_squeeze_rad, 0.0])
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
        """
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
        d, hold = self.data, self.config.hold
        np.maximum(np.minimum(target, self._limit, out=d.ctrl), -self._limit, out=d.ctrl)  # np.clip, cheaper
        #: How many joint targets of the last command lay beyond the joint range and were clipped to it.
        self.joint_targets_clipped = int(np.count_nonzero(d.ctrl != target))
        if hold is not None:
            self._update_hold(hold)
        cfg = self.config
        holding = self._hand is not None and d.eq_active[self._hold_eq]
        if holding:
            slip_before = d.qpos[self._slip_qpos]  # a copy (fancy index)
        latency = cfg.n_latency_steps
        if latency:
            mujoco.mj_step(self.model, d, nstep=cfg.n_substeps - latency)
            theta = self.measure()
            mujoco.mj_step(self.model, d, nstep=latency)
        else:
            mujoco.mj_step(self.model, d, nstep=cfg.n_substeps)
            theta = self.measure()
        if holding:  # the grip's friction times how far the module slid and turned in it this period
            moved = np.abs(d.qpos[self._slip_qpos] - slip_before)
            self._grip_work_j += float(self.model.dof_frictionloss[self._slip_dofs] @ moved)
        self._n_steps += 1
        return theta

    @property
    def hand_closed(self) -> bool:
        """True while the hand holds the robot."""
        return self._hold_eq is not None and bool(self.data.eq_active[self._hold_eq])

    def _count_divergence_warnings(self) -> int:
        counts = self._warning_counts  # a view of MuJoCo's own counters (np.take would copy them)
        return int(counts[_BADQPOS]) + int(counts[_BADQVEL]) + int(counts[_BADQACC])

    def physics_warnings(self) -> dict[str, int]:
        """MuJoCo's warnings issued since the last :meth:`reset` (the settle included): name (``"BADQACC"``,
        ``"CONTACTFULL"``, ...) -> how many times; empty when there were none (the usual case, checked in a
        microsecond).  MuJoCo also prints each kind's first one to stdout and ``MUJOCO_LOG.TXT``."""
        counts = self._warning_counts
        if int(counts.sum()) == self._n_warnings_at_reset:
            return {}
        new = counts - self._warnings_at_reset
        return {_WARNING_NAMES[i]: int(n) for i, n in enumerate(new) if n > 0}

    def describe_warnings(self) -> str:
        """The warnings of :meth:`physics_warnings` in words, with MuJoCo's index of the last one
        (``"BADQACC x1 (last at DOF 6)"``); ``""`` when there were none."""
        parts = []
        for name, n in self.physics_warnings().items():
            i = _WARNING_NAMES.index(name)
            parts.append(f"{name} x{n} (last at {_WARNING_INFO.get(name, 'index')} "
                         f"{int(self.data.warning[i].lastinfo)})")
        return ", ".join(parts)

    @property
    def unstable(self) -> bool:
        """True if the physics has diverged since the last :meth:`reset`: a non-finite state, or one of MuJoCo's
        bad position, velocity or acceleration warnings (MuJoCo then resets the data itself, so the state is no
        longer the robot's)."""
        d = self.data
        return (self._count_divergence_warnings() != self._divergence_warnings
                or not (all_finite(d.qpos) and all_finite(d.qvel)))

    def _update_hold(self, hold: HoldConfig) -> None:
        d, m, eq = self.data, self.model, self._hold_eq
        want = hold.active(self.time_s, self.hold_start_s)
        if want and not d.eq_active[eq]:  # the hand closes on the link where it is now
            mujoco.mj_kinematics(m, d)  # poses after mj_step are one physics step old
            body = m.eq_obj1id[eq]
            d.mocap_pos[self._hand_mocap] = d.xpos[body]
            d.mocap_quat[self._hand_mocap] = d.xquat[body]
            if self._hand is not None:  # the arm relaxed, the palm on the module
                d.qpos[self._hand_qpos] = self._hand_qpos0
                d.qvel[self._hand_dofs] = 0.0
                self._hand_closed_at, self._grip_work_j = self.time_s, 0.0
        d.eq_active[eq] = int(want)
        if self._hand is not None:
            self._set_squeeze(self._squeeze_fraction() if want else 0.0)

    def _squeeze_fraction(self) -> float:
        """How far the grasp has closed by the end of the coming control period (0 to 1)."""
        close = self._hand.close_time_s
        if close == 0:
            return 1.0
        return min(1.0, (self.time_s - self._hand_closed_at + self.config.control_dt_s) / close)

    def _set_squeeze(self, fraction: float) -> None:
        """The grip's friction limits for a squeeze of ``fraction`` of the hand's (along, about the axis)."""
        self.model.dof_frictionloss[self._slip_dofs] = fraction * self._grip_limits
        self._squeeze_n = fraction * self._hand.squeeze_n

    def _held_point(self) -> tuple[np.ndarray, np.ndarray]:
        """World position of the held point on the link and of the same point on the hand."""
        m, d, eq = self.model, self.data, self._hold_eq
        link = m.eq_obj1id[eq]
        on_link = d.xpos[link] + d.xmat[link].reshape(3, 3) @ self._hold_anchor_local
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, d.mocap_quat[self._hand_mocap])
        on_hand = d.mocap_pos[self._hand_mocap] + rot.reshape(3, 3) @ self._hold_anchor_local
        return on_link, on_hand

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
        hold_force, hold_torque, hold_moved = 0.0, 0.0, 0.0
        slip, twist, arm, squeeze, work = 0.0, 0.0, 0.0, 0.0, 0.0
        if self._hold_eq is not None and d.eq_active[self._hold_eq]:
            on_link, on_hand = self._held_point()
            hold_moved = float(np.linalg.norm(on_link - on_hand))
            if self._hand is None:
                force, torque = equality_wrench(m, d, self._hold_eq, on_link)
            else:  # what the person's arm and wrist supply: their springs and dampers
                force = d.qfrc_spring[self._arm_dofs] + d.qfrc_damper[self._arm_dofs]
                torque = d.qfrc_spring[self._wrist_dofs] + d.qfrc_damper[self._wrist_dofs]
                slip, twist = d.qpos[self._slip_qpos].tolist()
                arm = float(np.linalg.norm(d.qpos[self._arm_qpos]))
                squeeze, work = self._squeeze_n, self._grip_work_j
            hold_force, hold_torque = float(np.linalg.norm(force)), float(np.linalg.norm(torque))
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
            hold_force_n=hold_force,
            hold_torque_nm=hold_torque,
            hold_displacement_m=hold_moved,
            hold_slip_m=slip,
            hold_twist_rad=twist,
            arm_displacement_m=arm,
            hold_squeeze_n=squeeze,
            grip_work_j=work,
            kinetic_energy_j=kinetic,
            potential_energy_j=potential,
        )
