"""The snake robot: its parameters, with sources, and the MJCF of the chain generated from them.

The chain is the one of :mod:`snake_gym.kinematics`: ``n_joints + 1`` capsule links of joint-to-joint length
``module_length_m``, link 0 the head, joint ``j`` lateral (about the link's z axis) for even ``j`` and dorsal
(about y) for odd ``j``.  The robot's mass is ``n_joints`` modules, spread evenly over the links.

Each joint is driven as the real modules are: an on-board position servo with a low proportional gain and a
torque limit, behind a gearbox whose motor back-EMF caps the speed.  In MuJoCo that is a ``position``
actuator (``kp``, ``forcerange``) plus joint damping ``b = peak_torque / max_speed``: a DC motor's torque at
full command falls linearly from the stall torque at rest to zero at the no-load speed, which is exactly
``clip(kp e, +-tau_peak) - b omega``.  The speed cap is part of the physics: without it position compliance
runs away (method.md section 5).

Defaults and their sources (CMU SEA snake, method.md section 1, from public URDFs and spec pages):

========================  =========  ==========================================================
module_length_m           0.065      joint-to-joint 6.4-6.6 cm
module_radius_m           0.0254     module diameter 5.08 cm
module_mass_kg            0.205      per module
joint_limit_rad           pi/2       joint range +-pi/2
peak_torque_nm            7.0        peak torque 7 N m
max_speed_rad_s           2.2        2.2 rad/s
kp_nm_per_rad             20.0       *tuned*: the paper's squeeze rho_A = 0.1 rad then asks ~2 N m, under
                                     a third of peak ("enough squeeze to grip the pole, without straining
                                     the modules", paper IV-A); SnakeLib's "gain 5" has no published unit.
                                     5 barely climbs, 10 climbs but halves position compliance's speed
                                     (docs/paper.md, the servo gain table)
armature_kg_m2            0.01       *estimate*: a small motor's rotor inertia through a ~300:1 gearbox
friction                  1.0        *assumed*: rubber-skinned modules on PVC; configurable
========================  =========  ==========================================================
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from snake_gym.gait import HALF_PI, HelixGait, lateral_mask

#: The largest sliding friction coefficient taken: ten times rubber on PVC (about 1), beyond any real skin.
#: Far larger ones blew the physics up (friction 1e300, the property tests' draw, sent MuJoCo's state to NaN,
#: and inside a pipe it then crashed the process).
MAX_FRICTION = 10.0


@dataclass(frozen=True)
class SnakeRobotConfig:
    """Parameters of the simulated snake (SI units; defaults and sources in the module docstring)."""

    n_joints: int = 16
    module_length_m: float = 0.065
    module_radius_m: float = 0.0254
    module_mass_kg: float = 0.205
    joint_limit_rad: float = HALF_PI
    peak_torque_nm: float = 7.0
    max_speed_rad_s: float = 2.2
    kp_nm_per_rad: float = 20.0
    armature_kg_m2: float = 0.01
    friction: float = 1.0

    def __post_init__(self):
        HelixGait(self.n_joints)  # validates the joint count
        for name in ("module_length_m", "module_radius_m", "module_mass_kg", "joint_limit_rad",
                     "peak_torque_nm", "max_speed_rad_s", "kp_nm_per_rad", "friction"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be positive and finite, got {value!r}")
        if self.friction > MAX_FRICTION:
            raise ValueError(f"friction must be at most {MAX_FRICTION:g}, got {self.friction!r}")
        if not (np.isfinite(self.armature_kg_m2) and self.armature_kg_m2 >= 0):
            raise ValueError(f"armature_kg_m2 must be non-negative, got {self.armature_kg_m2!r}")
        if self.joint_limit_rad > np.pi:
            raise ValueError(f"joint_limit_rad must be at most pi, got {self.joint_limit_rad!r}")

    @property
    def n_links(self) -> int:
        """Number of links: one more than the joints."""
        return self.n_joints + 1

    @property
    def link_mass_kg(self) -> float:
        """Mass of one link: ``n_joints`` modules spread over ``n_joints + 1`` links."""
        return self.module_mass_kg * self.n_joints / self.n_links

    @property
    def total_mass_kg(self) -> float:
        """Mass of the whole robot (kg): ``n_joints`` modules."""
        return self.module_mass_kg * self.n_joints

    @property
    def joint_damping(self) -> float:
        """Back-EMF damping (N m s/rad): the stall torque over the no-load speed."""
        return self.peak_torque_nm / self.max_speed_rad_s


#: The two shades of neighbouring modules (RGBA).
MODULE_RGBA = ("0.85 0.35 0.1 1", "0.98 0.72 0.25 1")


def robot_body_xml(cfg: SnakeRobotConfig, pos, quat) -> str:
    """MJCF of the chain as nested bodies, the head at ``pos`` with orientation ``quat`` (w, x, y, z)."""
    L, r = cfg.module_length_m, cfg.module_radius_m
    lateral = lateral_mask(cfg.n_joints)
    # Neighbouring modules in two shades, so that the module boundaries show (looks only: no physics).
    link_geom = (f'<geom name="link_{{i}}" class="snake" fromto="0 0 0 {L:.12g} 0 0" size="{r:.12g}" '
                 f'mass="{cfg.link_mass_kg:.12g}" rgba="{{rgba}}"/>')
    opening = [f'<body name="link_0" pos="{pos[0]:.9g} {pos[1]:.9g} {pos[2]:.9g}" '
               f'quat="{quat[0]:.12g} {quat[1]:.12g} {quat[2]:.12g} {quat[3]:.12g}">',
               '<freejoint name="root"/>', link_geom.format(i=0, rgba=MODULE_RGBA[0])]
    for j in range(cfg.n_joints):
        axis = "0 0 1" if lateral[j] else "0 1 0"
        opening += [f'<body name="link_{j + 1}" pos="{L:.12g} 0 0">',
                    f'<joint name="joint_{j}" class="servo" axis="{axis}"/>', link_geom.format(i=j + 1, rgba=MODULE_RGBA[(j + 1) % 2])]
    return "\n".join(opening + ["</body>"] * cfg.n_links)


def robot_defaults_xml(cfg: SnakeRobotConfig) -> str:
    """MJCF ``<default>`` classes for the links and servo joints."""
    lim = cfg.joint_limit_rad
    return (f'<default class="snake"><geom type="capsule" condim="4" friction="{cfg.friction:.12g} 0.005 0.0001" '
            f'rgba="0.85 0.35 0.1 1"/></default>\n'
            f'<default class="servo"><joint type="hinge" range="{-lim:.9g} {lim:.9g}" '
            f'damping="{cfg.joint_damping:.12g}" armature="{cfg.armature_kg_m2:.12g}"/>'
            f'<position kp="{cfg.kp_nm_per_rad:.12g}" forcerange="{-cfg.peak_torque_nm:.12g} {cfg.peak_torque_nm:.12g}" '
            f'ctrlrange="{-lim:.9g} {lim:.9g}"/></default>')


def robot_actuators_xml(cfg: SnakeRobotConfig) -> str:
    """MJCF ``<actuator>`` entries: one position servo per joint."""
    return "\n".join(f'<position name="servo_{j}" class="servo" joint="joint_{j}"/>' for j in range(cfg.n_joints))
