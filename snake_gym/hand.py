"""A human hand that holds the robot: a compliant arm, a friction grip of finite squeeze, a grasp that closes.

The vise (:class:`~snake_gym.sim.HoldConfig` ``grip="vise"``) welds a link to a fixed point: whatever the robot
does, it stops, and the force it takes is whatever the weld must supply.  A person's hand is not that.  This
hand (``grip="hand"``) is, from the person's shoulder to the robot's module:

* **an arm**: the palm hangs from the shoulder (a mocap body put where the module is when the hand closes) by
  three translational springs and a rotational (ball-joint) spring, each with damping.  The palm carries the
  arm's endpoint inertia; the person supports the arm's weight (gravity compensation on the hand's bodies
  only: the robot's weight is not compensated).  The force and torque those springs and dampers supply are
  what the person feels (``SimTruth.hold_force_n``, ``hold_torque_nm``), their stretch the arm's
  displacement;
* **a grip**: the module is welded to a grip body that can slide along the module's axis and turn about it
  relative to the palm, each against Coulomb friction (MuJoCo ``frictionloss``) of the grip's total normal
  force times skin friction: it holds up to ``mu N`` along the axis and ``mu N r`` about it (``r`` the module's
  radius) and slips beyond.  The other four directions (across the module, and bending) are held by the
  hand's shape, through the arm.  The two friction limits are independent, a simplification: a real grip
  under both loads at once slips earlier (its friction is shared).  Slip is reported as
  ``SimTruth.hold_slip_m`` and ``hold_twist_rad``;
* **a grasp that closes**: the squeeze rises linearly from 0 to ``squeeze_n`` over ``close_time_s`` after the
  hand closes (updated once per control period, to its value at the period's end), and drops to 0 when it
  lets go.

The hand holds the link at its frame origin, the module's end at the joint below it, with the grip's axes on
the module's axis: slip and turn do not depend on where along the module it holds, the lever arm of the
wrist's torque does a little.  The grip's joints carry the module's mass and axial inertia as armature (next
paragraph), which slows the module a little while it slips.

Parameters, SI units (each an assumption inside the published range it cites; all exposed):

=============================  =======  ====================================================================
squeeze_n                      100      total grip normal force.  Adults' maximum power grip averages about
                                        250-500 N (Mathiowetz et al., "Grip and pinch strength: normative
                                        data for adults", Arch. Phys. Med. Rehabil. 1985); 100 N is a firm
                                        grip a person can keep up for seconds (assumption)
skin_friction                  0.8      skin on smooth plastic, dry: reported coefficients mostly 0.4-1.0
                                        (Derler & Gerhardt, "Tribology of skin", Tribol. Lett. 2012)
arm_stiffness_n_per_m          1000     hand endpoint stiffness in held posture, hundreds of N/m relaxed and
                                        more when bracing (Mussa-Ivaldi, Hogan & Bizzi, J. Neurosci. 1985;
                                        Tsuji et al., Biol. Cybern. 1995): a braced arm (assumption)
arm_damping_n_s_per_m          20       hand endpoint viscosity, of order 5-30 N s/m (Tsuji et al. 1995)
arm_mass_kg                    1.0      hand endpoint inertia, of order 0.5-2 kg (Tsuji et al. 1995)
wrist_stiffness_nm_per_rad     10       rotational stiffness of hand and forearm while gripping
                                        (assumption: passive wrist stiffness is of order 1 N m/rad and rises
                                        several-fold with co-contraction)
wrist_damping_nm_s_per_rad     0.5      (assumption)
close_time_s                   0.3      a grasp closing on an object (assumption, of the order of the grip
                                        aperture closure in reach-to-grasp, Jeannerod 1984)
=============================  =======  ====================================================================

Numerics: a frictionloss joint between light bodies creeps, because MuJoCo regularises it by the joint's
inverse inertia.  The grip's slide and hinge therefore carry the held module's own mass and axial inertia
as armature (the module moves with the grip while it sticks), and their friction constraints are stiff
(``solreffriction`` 5 ms, twice the default 2.5 ms physics step, the stiffest MuJoCo allows there without
switching off its safety limit; ``solimpfriction`` 0.9999): below the limit the grip crept under 0.1 mm/s along
and 0.01 rad/s about the axis on a free module while this model was built, and ``tests/test_hand.py`` checks
that the slip starts at the predicted loads.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

#: Names of the hand's joints in the MJCF (arm: three slides and a ball; grip: slide along, hinge about the
#: module's axis, which is the held link's x axis when the hand closes).
ARM_SLIDES = ("hand_arm_x", "hand_arm_y", "hand_arm_z")
WRIST = "hand_wrist"
SLIP_ALONG, SLIP_ABOUT = "hand_slip_along", "hand_slip_about"
#: The grip's friction constraints: stiff, so that a grip below its limit holds (see the module docstring).
_FRICTION_SOLREF, _FRICTION_SOLIMP = "0.005 1", "0.9999 0.9999 0.001"


@dataclass(frozen=True)
class HumanHand:
    """A person's hand and arm (SI units; defaults and sources in the module docstring)."""

    squeeze_n: float = 100.0
    skin_friction: float = 0.8
    arm_stiffness_n_per_m: float = 1000.0
    arm_damping_n_s_per_m: float = 20.0
    arm_mass_kg: float = 1.0
    wrist_stiffness_nm_per_rad: float = 10.0
    wrist_damping_nm_s_per_rad: float = 0.5
    close_time_s: float = 0.3

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
                raise ValueError(f"hand.{f.name} must be a finite number, got {value!r}")
            positive = f.name in ("arm_stiffness_n_per_m", "arm_mass_kg", "wrist_stiffness_nm_per_rad")
            if value < 0 or (positive and value == 0):
                raise ValueError(f"hand.{f.name} must be {'positive' if positive else '>= 0'}, got {value!r}")

    def axial_grip_n(self, squeeze_fraction: float = 1.0) -> float:
        """Largest force along the module's axis the grip holds by friction (N)."""
        return self.skin_friction * self.squeeze_n * squeeze_fraction

    def twist_grip_nm(self, module_radius_m: float, squeeze_fraction: float = 1.0) -> float:
        """Largest torque about the module's axis the grip holds by friction (N m)."""
        return self.skin_friction * self.squeeze_n * module_radius_m * squeeze_fraction


def hand_body_xml(hand: HumanHand, module_mass_kg: float, module_radius_m: float) -> str:
    """MJCF of the hand: a mocap shoulder ``hand`` (parked below the ground until it closes), the palm on the
    arm's springs, and the ``hand_grip`` body on the two friction joints; no geom of it collides."""
    k, c = hand.arm_stiffness_n_per_m, hand.arm_damping_n_s_per_m
    slides = "".join(f'<joint name="{name}" type="slide" axis="{axis}" stiffness="{k:.9g}" damping="{c:.9g}"/>'
                     for name, axis in zip(ARM_SLIDES, ("1 0 0", "0 1 0", "0 0 1")))
    axial_inertia = 0.5 * module_mass_kg * module_radius_m**2  # the held module's, about its own axis
    friction = f'solreffriction="{_FRICTION_SOLREF}" solimpfriction="{_FRICTION_SOLIMP}" frictionloss="0"'
    return (
        '<body name="hand" mocap="true" pos="0 0 -1">'
        f'<body name="hand_palm" gravcomp="1">{slides}'
        f'<joint name="{WRIST}" type="ball" stiffness="{hand.wrist_stiffness_nm_per_rad:.9g}" '
        f'damping="{hand.wrist_damping_nm_s_per_rad:.9g}"/>'
        f'<geom type="sphere" size="0.04" mass="{hand.arm_mass_kg:.9g}" contype="0" conaffinity="0" '
        'rgba="0.9 0.75 0.6 0.5"/>'
        '<body name="hand_grip" gravcomp="1">'
        f'<joint name="{SLIP_ALONG}" type="slide" axis="1 0 0" armature="{module_mass_kg:.9g}" {friction}/>'
        f'<joint name="{SLIP_ABOUT}" type="hinge" axis="1 0 0" armature="{axial_inertia:.9g}" {friction}/>'
        '<geom type="sphere" size="0.01" mass="0.001" contype="0" conaffinity="0" rgba="0.9 0.75 0.6 0.5"/>'
        '</body></body></body>'
    )
