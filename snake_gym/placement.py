"""Where the robot starts: wrapped round the pole in the helix its diameter asks for (geometry only).

At reset the robot is put on the pole already wrapped, its joints at the helix gait that
:func:`~snake_gym.kinematics.helix_for_pole` computes for the pole's diameter at the start height, its helix
axis on the pole's axis (world z through the origin), the closest link touching the pole and none inside it,
the head at the bottom.  :func:`place_on_pole` computes that pose without building a world; the simulator then
lets the robot settle (:meth:`~snake_gym.sim.SnakePoleSim.reset`).  With this placement a positive phi rate
climbs and a negative one descends (checked in ``tests/test_paper_experiments.py``).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import mujoco
import numpy as np

from snake_gym.gait import HelixGait
from snake_gym.kinematics import (
    PlacementError,
    PoleWrap,
    forward_kinematics,
    helix_for_pipe,
    helix_for_pole,
)

#: :func:`~snake_gym.kinematics.helix_for_pole`, remembered (same arguments): it costs about 0.1 s (a root search over helix
#: fits) and depends only on the pole's diameter, the modules' size and the placement gait, so simulations
#: rebuilt with other servo gains, masses or rates (domain randomisation) or re-placed at a phase seen before
#: reuse it.  The returned :class:`~snake_gym.kinematics.PoleWrap` is frozen; nothing mutates its arrays.
wrap_for_pole = functools.lru_cache(maxsize=1024)(helix_for_pole)
#: :func:`~snake_gym.kinematics.helix_for_pipe`, remembered in the same way.
wrap_for_pipe = functools.lru_cache(maxsize=1024)(helix_for_pipe)


def wrap_for(profile, diameter_m: float, robot, *, nu=None, amplitude=None, phi: float = 0.0) -> PoleWrap:
    """The remembered helix for ``diameter_m`` (m) on ``profile``'s side: round a pole, or inside a pipe
    (:class:`~snake_gym.pole.PipeProfile`), for ``robot`` (a :class:`~snake_gym.robot.SnakeRobotConfig`)."""
    solve = wrap_for_pipe if profile.inside else wrap_for_pole
    return solve(float(diameter_m), robot.module_length_m, robot.module_radius_m, n_joints=robot.n_joints, nu=nu,
                 amplitude=amplitude, phi=float(phi))


@dataclass(frozen=True)
class Placement:
    """The robot wrapped on the pole at a temporal position.

    Attributes:
        wrap: the helix it is placed with (its ``alpha`` seeds an estimator as "the commanded gait").
        head_pos: the head's position (m, world).
        head_quat: the head's orientation (MuJoCo's ``w, x, y, z``).
        span_m: the height range (m) its backbone spans.
    """

    wrap: PoleWrap
    head_pos: np.ndarray
    head_quat: np.ndarray
    span_m: tuple[float, float]


def _rotation_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation taking unit vector ``a`` to unit vector ``b``."""
    v, c = np.cross(a, b), float(a @ b)
    if c < -1 + 1e-12:  # opposite: half a turn about any perpendicular axis
        p = np.cross(a, [1.0, 0, 0] if abs(a[0]) < 0.9 else [0, 1.0, 0])
        p /= np.linalg.norm(p)
        return 2 * np.outer(p, p) - np.eye(3)
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + vx + vx @ vx / (1 + c)


def place_on_pole(config, gait: HelixGait, phi0: float) -> Placement:
    """The placement of ``config``'s robot (a :class:`~snake_gym.world.SimConfig`) at temporal position
    ``phi0`` (rad).

    Raises:
        ValueError: ``phi0`` is not finite.
        PlacementError: the pole cannot be wrapped there, the robot would span a change of the pole's diameter,
            or it would reach above the pole's top (a ``ValueError`` with the reason and where as fields).
    """
    if not np.isfinite(phi0):
        raise ValueError(f"phi0 must be finite, got {phi0!r}")
    robot = config.robot
    start_diameter = float(config.pole.diameter_at(config.start_height_m))
    wrap = wrap_for(config.pole, start_diameter, robot, nu=config.nu, amplitude=config.wrap_amplitude_rad,
                    phi=float(phi0))
    head_pos, head_quat, span = _head_pose(config, gait, wrap)
    z_check = np.linspace(span[0], span[1], 50)
    where = {"diameter_m": start_diameter, "nu": config.nu, "phase_rad": float(phi0), "inside": config.pole.inside}
    if np.ptp(config.pole.diameter_at(z_check)) > 0:
        raise PlacementError(f"the robot is placed across a change of {config.pole.noun} diameter (it spans "
                             f"{span[0]:.3f}-{span[1]:.3f} m); move the change above {span[1]:.3f} m or lower "
                             "start_height_m", reason="across change", **where)
    if span[1] + robot.module_radius_m > config.pole.top_m:
        raise PlacementError(f"the robot reaches {span[1]:.3f} m, above the {config.pole.noun}'s top "
                             f"({config.pole.top_m} m)", reason="above top", **where)
    return Placement(wrap, head_pos, head_quat, span)


def _head_pose(config, gait: HelixGait, wrap: PoleWrap) -> tuple[np.ndarray, np.ndarray, tuple[float, float]]:
    """Head pose that puts the wrapped chain's helix axis on the pole axis (world z through the origin)."""
    points, _ = forward_kinematics(gait.angles(wrap.alpha), config.robot.module_length_m)
    # The head is at the bottom, the backbone running up the pole (head -> tail along +z): with the helix
    # gait's handedness this makes a positive phi rate climb (checked in tests/test_paper_experiments.py).
    rot = _rotation_between(wrap.fit.axis_dir, np.array([0.0, 0.0, 1.0]))
    offset = -rot @ wrap.fit.axis_point
    offset[2] = 0.0
    world = points @ rot.T + offset
    offset[2] = config.start_height_m + config.robot.module_radius_m - world[:, 2].min()
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, rot.ravel())
    z = world[:, 2] + offset[2]
    return offset, quat, (float(z.min()), float(z.max()))
