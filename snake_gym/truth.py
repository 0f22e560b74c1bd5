"""What the simulator reports for scoring: :class:`SimTruth`, privileged state no real robot would measure."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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
        """Kinetic plus potential energy of the world (J)."""
        return self.kinetic_energy_j + self.potential_energy_j
