"""A hold on the robot: a vise or a person's hand, its MJCF, and what it does and feels at run time.

The hold (:class:`HoldConfig`) closes on one link where it is when the hold begins (at the first control
period starting at or after its start time) and lets go when its time window ends.  A ``"vise"`` grip (the
default; a MuJoCo ``weld`` to a mocap body) holds the link's position and orientation, a ``"translation"``
grip (``connect``) only its midpoint; their constraint's force and torque are what the vise must supply
(``hold_force_n``, ``hold_torque_nm``), and they are stiff (``timeconst_s`` 0.01 s): the held point moves
under a millimetre.  A ``"hand"`` grip is a person's (:mod:`snake_gym.hand`): the force and torque reported
are what the person's arm and wrist supply, and the arm gives way by centimetres.

:class:`Hold` is the hold at run time inside a :class:`~snake_gym.sim.SnakePoleSim`: it closes and opens
the grip, closes the hand's squeeze over time, counts the grip's work, and reports its part of the truth
(:meth:`Hold.truth`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import mujoco
import numpy as np

from snake_gym.hand import ARM_SLIDES, SLIP_ABOUT, SLIP_ALONG, WRIST, HumanHand, hand_body_xml
from snake_gym.robot import SnakeRobotConfig
from snake_gym.setups import HOLD_DURATION_S, HOLD_START_S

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

    def active(self, time_s: float, start_s: float | None = None, duration_s: float | None = None) -> bool:
        """Whether the hand holds at ``time_s`` (s), for a hold starting at ``start_s`` and lasting ``duration_s``
        (defaults ``self.start_s``, ``self.duration_s``)."""
        start = self.start_s if start_s is None else start_s
        duration = self.duration_s if duration_s is None else duration_s
        eps = 1e-9  # time is a count of control periods times their length: allow its rounding
        return start - eps <= time_s < start + duration - eps


def hold_anchor_local(hold: HoldConfig, robot: SnakeRobotConfig) -> np.ndarray:
    """The held point in the held link's frame (m): a weld holds the link's frame (its origin), a connect one
    point, mid-link.  The hand's mocap frame is put on the link's when the hold begins, so it is the same
    point in the hand's frame."""
    if hold.grip == "translation":
        return np.array([robot.module_length_m / 2, 0.0, 0.0])
    return np.zeros(3)


def hold_mjcf(hold: HoldConfig, robot: SnakeRobotConfig) -> tuple[str, str]:
    """``(bodies, equality)``: the MJCF of what holds (a mocap body, or the person's hand and arm) for the
    world body, and the equality constraint that holds the link (inactive until the hold begins)."""
    anchor = " ".join(f"{v:.12g}" for v in hold_anchor_local(hold, robot))
    kind, extra = ("weld", f' anchor="{anchor}" relpose="0 0 0 1 0 0 0"') if hold.grip != "translation" \
        else ("connect", f' anchor="{anchor}"')
    held_by = "hand_grip" if hold.grip == "hand" else "hand"
    equality = (f'<equality><{kind} name="hold" body1="link_{hold.link}" body2="{held_by}"'
                f'{extra} active="false" solref="{hold.timeconst_s:.6g} 1" solimp="0.99 0.999 0.001"/>'
                '</equality>')
    bodies = (hand_body_xml(hold.hand, robot.link_mass_kg, robot.module_radius_m)
              if hold.grip == "hand" else '<body name="hand" mocap="true" pos="0 0 -1"/>')
    return bodies, equality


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


#: :meth:`Hold.truth` while nothing holds the robot (read-only: every open hold returns this one).
NOT_HOLDING = MappingProxyType({"hold_force_n": 0.0, "hold_torque_nm": 0.0, "hold_displacement_m": 0.0, "hold_slip_m": 0.0,
               "hold_twist_rad": 0.0, "arm_displacement_m": 0.0, "hold_squeeze_n": 0.0,
                               "grip_work_j": 0.0})


class Hold:
    """The hold of a built world at run time (its MJCF from :func:`hold_mjcf`).

    Args:
        model: the world's MuJoCo model (the hold writes the hand's grip limits into it).
        data: the world's MuJoCo data (the hold writes its mocap pose, joints and the equality's state into it).
        config: the hold.
        robot: the robot (the module's size sets the held point and the twist grip).
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, config: HoldConfig, robot: SnakeRobotConfig):
        self.model, self.data, self.config = model, data, config
        m = model
        self.anchor_local = hold_anchor_local(config, robot)
        self.eq = m.equality("hold").id
        self.hand = config.hand if config.grip == "hand" else None
        if self.hand is not None:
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
            self._grip_limits = np.array([self.hand.axial_grip_n(), self.hand.twist_grip_nm(robot.module_radius_m)])
        self.closed_at, self.squeeze_n, self.grip_work_j = None, 0.0, 0.0
        #: When this episode's hold starts and how long it lasts (s; see :meth:`reset`).
        self.start_s, self.duration_s = config.start_s, config.duration_s
        self._mocap = m.body_mocapid[m.body("hand").id]
        if m.eq_type[self.eq] == mujoco.mjtEq.mjEQ_CONNECT:
            m.eq_data[self.eq, 3:6] = self.anchor_local  # MuJoCo computed it from qpos0

    @property
    def closed(self) -> bool:
        """True while the hold holds the robot."""
        return bool(self.data.eq_active[self.eq])

    def reset(self, start_s: float | None = None, duration_s: float | None = None) -> None:
        """A new episode: the hold starts at ``start_s`` and lasts ``duration_s`` (defaults the configuration's),
        the hand open."""
        self.start_s = self.config.start_s if start_s is None else float(start_s)
        self.duration_s = self.config.duration_s if duration_s is None else float(duration_s)
        if self.hand is not None:  # the hand open, as it is until the hold begins
            self._set_squeeze(0.0)
            self.closed_at, self.grip_work_j = None, 0.0

    def release(self) -> None:
        """Let go at once (the placement puts the robot on the pole unheld)."""
        self.data.eq_active[self.eq] = 0

    def update(self, time_s: float, control_dt_s: float) -> None:
        """Close, keep or open the hold for the control period starting at ``time_s``."""
        d, m, eq = self.data, self.model, self.eq
        want = self.config.active(time_s, self.start_s, self.duration_s)
        if want and not d.eq_active[eq]:  # the hand closes on the link where it is now
            mujoco.mj_kinematics(m, d)  # poses after mj_step are one physics step old
            body = m.eq_obj1id[eq]
            d.mocap_pos[self._mocap] = d.xpos[body]
            d.mocap_quat[self._mocap] = d.xquat[body]
            if self.hand is not None:  # the arm relaxed, the palm on the module
                d.qpos[self._hand_qpos] = self._hand_qpos0
                d.qvel[self._hand_dofs] = 0.0
                self.closed_at, self.grip_work_j = time_s, 0.0
        d.eq_active[eq] = int(want)
        if self.hand is not None:
            self._set_squeeze(self._squeeze_fraction(time_s, control_dt_s) if want else 0.0)

    def grip_position(self) -> np.ndarray | None:
        """Where the module sits in a closed hand's grip (along, about; a copy), or None if no hand holds."""
        if self.hand is not None and self.data.eq_active[self.eq]:
            return self.data.qpos[self._slip_qpos]  # a copy (fancy index)
        return None

    def add_grip_work(self, before: np.ndarray | None) -> None:
        """Count the grip's friction times how far the module slid and turned in it since ``before``
        (:meth:`grip_position` at the start of the period)."""
        if before is not None:
            moved = np.abs(self.data.qpos[self._slip_qpos] - before)
            self.grip_work_j += float(self.model.dof_frictionloss[self._slip_dofs] @ moved)

    def _squeeze_fraction(self, time_s: float, control_dt_s: float) -> float:
        """How far the grasp has closed by the end of the coming control period (0 to 1)."""
        close = self.hand.close_time_s
        if close == 0:
            return 1.0
        return min(1.0, (time_s - self.closed_at + control_dt_s) / close)

    def _set_squeeze(self, fraction: float) -> None:
        """The grip's friction limits for a squeeze of ``fraction`` of the hand's (along, about the axis)."""
        self.model.dof_frictionloss[self._slip_dofs] = fraction * self._grip_limits
        self.squeeze_n = fraction * self.hand.squeeze_n

    def held_point(self) -> tuple[np.ndarray, np.ndarray]:
        """World position of the held point on the link and of the same point on the hand."""
        m, d = self.model, self.data
        link = m.eq_obj1id[self.eq]
        on_link = d.xpos[link] + d.xmat[link].reshape(3, 3) @ self.anchor_local
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, d.mocap_quat[self._mocap])
        on_hand = d.mocap_pos[self._mocap] + rot.reshape(3, 3) @ self.anchor_local
        return on_link, on_hand

    def truth(self) -> Mapping[str, float]:
        """The hold's part of :class:`~snake_gym.sim.SimTruth`: what the vise or the person's arm and wrist
        supply, how far the held point and the module in the grip moved, the squeeze and the grip's work
        (:data:`NOT_HOLDING` while open)."""
        d = self.data
        if not d.eq_active[self.eq]:
            return NOT_HOLDING
        on_link, on_hand = self.held_point()
        slip, twist, arm, squeeze, work = 0.0, 0.0, 0.0, 0.0, 0.0
        if self.hand is None:
            force, torque = equality_wrench(self.model, d, self.eq, on_link)
        else:  # what the person's arm and wrist supply: their springs and dampers
            force = d.qfrc_spring[self._arm_dofs] + d.qfrc_damper[self._arm_dofs]
            torque = d.qfrc_spring[self._wrist_dofs] + d.qfrc_damper[self._wrist_dofs]
            slip, twist = d.qpos[self._slip_qpos].tolist()
            arm = float(np.linalg.norm(d.qpos[self._arm_qpos]))
            squeeze, work = self.squeeze_n, self.grip_work_j
        return {"hold_force_n": float(np.linalg.norm(force)), "hold_torque_nm": float(np.linalg.norm(torque)),
                "hold_displacement_m": float(np.linalg.norm(on_link - on_hand)), "hold_slip_m": slip,
                "hold_twist_rad": twist, "arm_displacement_m": arm, "hold_squeeze_n": squeeze, "grip_work_j": work}
