"""The world's definition and its MJCF: the robot, the pole, the ground, the scene, and what holds.

Physics (method.md sections 1 and 5).  Capsule links with condim 4 (sliding and torsional friction; rolling
is free, as a round module rolls on a pole), an elliptic friction cone and ``impratio`` 10 so that a squeezed
grip holds with little creep, the ``implicitfast`` integrator for the servo and back-EMF damping, gravity
9.81 m/s^2, a 2.5 ms step, MuJoCo's sparse Jacobian (the same results as dense, faster), and the pole's
constant stretches built from capsules (:mod:`snake_gym.pole`).  ``probes/physics_settings.py`` is the
evidence for the step and the options.  Nothing pushes the robot along the pole: it climbs only if rolling
inside a helix that squeezes the pole, with friction, makes it climb.

:class:`SimConfig` defines a simulation; :func:`world_mjcf` writes its world with the robot at a placement
(:mod:`snake_gym.placement`).  The hold's part of the MJCF is :func:`snake_gym.hold.hold_mjcf`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from snake_gym.hold import HoldConfig, hold_mjcf
from snake_gym.pole import POLE_PRIMITIVES, PoleProfile
from snake_gym.robot import SnakeRobotConfig, robot_actuators_xml, robot_body_xml, robot_defaults_xml


#: The command and feedback period (s): the paper's ~20 Hz.  The simulator's, the environments' and the
#: baselines' default.
CONTROL_DT_S = 0.05

# The ranges of the simulation's settings, defined once: SimConfig checks them, and so do the environments
# (naming their own arguments) and the domain randomisation (its ranges).
#: Longest physics step (s) taken; the default 2.5 ms and the 1-5 ms checked (probes/physics_settings.py)
#: lie well inside it.
MAX_PHYSICS_DT_S = 0.01
#: Longest control period (s): 20 times the paper's 50 ms.  Far longer ones overflowed MuJoCo's step count
#: (control_dt = 1e300 did, in the property tests' explore run).
MAX_CONTROL_DT_S = 1.0
#: Largest encoder noise (standard deviation, rad) the environments and the simulator take.
MAX_ENCODER_NOISE_RAD = 0.2
#: ``(test, in words)`` of a physics step and of an encoder noise the filter can work with (above 0).
PHYSICS_DT_RANGE = (lambda v: 0 < v <= MAX_PHYSICS_DT_S, f"in (0, {MAX_PHYSICS_DT_S:g}] s")
ENCODER_NOISE_RANGE = (lambda v: 0 < v <= MAX_ENCODER_NOISE_RAD, f"in (0, {MAX_ENCODER_NOISE_RAD:g}] rad")


@dataclass(frozen=True)
class SimConfig:
    """Everything that defines a simulation (SI units).

    Attributes:
        robot: the snake.
        pole: the pole's diameter profile.
        physics_dt_s: MuJoCo time step.  2.5 ms, the coarsest step dividing the 50 ms period whose results
            stay within 2 % (climb speeds) and 5 % (held forces) of a 1 ms step (``probes/physics_settings.py``).
        control_dt_s: command and feedback period (0.05 s: the paper's ~20 Hz); a multiple of the physics step.
        encoder_noise_rad: standard deviation of the Gaussian noise on every reported joint angle.
        feedback_latency_s: age of the reported joint angles at the end of a control period (s): the encoders
            are read this long before the period ends (a whole number of physics steps, less than a period).
        nu: spatial frequency of the gait the robot is placed with (rad/joint), its amplitude solved for the
            pole; ``None`` lets :func:`~snake_gym.kinematics.helix_for_pole` (inside a pipe
            :func:`~snake_gym.kinematics.helix_for_pipe`) choose both.
        wrap_amplitude_rad: with ``nu = None``, fixes the placement amplitude and solves ``nu``; ``None`` (the
            default) solves both along ``A = 3 nu`` (in a pipe ``A = 5 nu``), which keeps a squeeze tightening
            the coil (a press opening it).
        phi0: temporal position (rad) of the placement gait: where the modules sit along the helix at the start.
        start_height_m: height of the robot's lowest point above the ground at placement.
        settle_s: time to settle on the pole at reset, squeezing by ``settle_squeeze_rad``: the first half with
            the robot's weight carried (as a hand places it), the second hanging on by friction.
        settle_squeeze_rad: amplitude above the placement gait held while settling (below it inside a pipe:
            the press opens the coil against the wall, :attr:`~snake_gym.pole.PoleProfile.press_sign`).  0.2 rad, twice the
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
    control_dt_s: float = CONTROL_DT_S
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
        for name, most in (("physics_dt_s", MAX_PHYSICS_DT_S), ("control_dt_s", MAX_CONTROL_DT_S)):
            value = getattr(self, name)
            if not (np.isfinite(value) and 0 < value <= most):
                raise ValueError(f"{name} must be in (0, {most:g}] s, got {value!r}")
        ratio = self.control_dt_s / self.physics_dt_s
        if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
            raise ValueError(f"control_dt_s ({self.control_dt_s}) must be a whole multiple of physics_dt_s "
                             f"({self.physics_dt_s})")
        latency = self.feedback_latency_s / self.physics_dt_s
        if not (0 <= self.feedback_latency_s < self.control_dt_s and abs(latency - round(latency)) < 1e-6):
            raise ValueError(f"feedback_latency_s ({self.feedback_latency_s}) must be a whole number of physics "
                             f"steps ({self.physics_dt_s} s), at least 0 and under control_dt_s "
                             f"({self.control_dt_s})")
        if not 0 <= self.encoder_noise_rad <= MAX_ENCODER_NOISE_RAD:
            raise ValueError(f"encoder_noise_rad must be in [0, {MAX_ENCODER_NOISE_RAD:g}] rad, got "
                             f"{self.encoder_noise_rad!r}")
        if not (self.settle_s >= 0 and self.start_height_m >= 0 and self.impratio >= 1 and self.noslip_iterations >= 0):
            raise ValueError("settle_s, start_height_m, noslip_iterations must be >= 0 and impratio >= 1")
        if self.pole_primitive not in POLE_PRIMITIVES:
            raise ValueError(f"pole_primitive must be one of {POLE_PRIMITIVES}, got {self.pole_primitive!r}")
        if self.hold is not None and not 0 <= self.hold.link <= self.robot.n_joints:
            raise ValueError(f"hold.link must name a link 0..{self.robot.n_joints}, got {self.hold.link}")

    @property
    def n_substeps(self) -> int:
        """Physics steps per control period: ``control_dt_s / physics_dt_s``."""
        return int(round(self.control_dt_s / self.physics_dt_s))

    @property
    def n_latency_steps(self) -> int:
        """The feedback latency in physics steps: ``feedback_latency_s / physics_dt_s``."""
        return int(round(self.feedback_latency_s / self.physics_dt_s))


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


def world_mjcf(config: SimConfig, head_pos, head_quat) -> str:
    """The whole world as MJCF, the robot's head at ``head_pos``, ``head_quat`` (its joints at zero: the
    simulator sets them at reset)."""
    cfg, robot = config, config.robot
    pole_assets, pole_geoms = cfg.pole.mjcf(cfg.pole_primitive)
    hand, hold = hold_mjcf(cfg.hold, robot) if cfg.hold is not None else ("", "")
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
{robot_body_xml(robot, head_pos, head_quat)}
{hand}
</worldbody>
{hold}
<actuator>
{robot_actuators_xml(robot)}
</actuator>
</mujoco>"""
