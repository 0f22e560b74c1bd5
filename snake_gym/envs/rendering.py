"""How an environment draws itself: :class:`TrackingRenderer`, a camera that follows the robot, as frames
(``rgb_array``) or in MuJoCo's interactive viewer (``human``).

Headless frames need an OpenGL backend chosen before MuJoCo is first imported (``MUJOCO_GL=egl`` or
``osmesa``); the viewer needs a display.
"""

from __future__ import annotations

import os
import sys

import gymnasium as gym
import mujoco

#: The tracking camera's default distance from the robot's centre of mass (m), azimuth and elevation (deg).
CAMERA_DISTANCE_M, CAMERA_AZIMUTH_DEG, CAMERA_ELEVATION_DEG = 1.6, 60.0, -15.0


def tracking_camera(model: mujoco.MjModel) -> mujoco.MjvCamera:
    """A camera that tracks the robot's whole subtree (it follows the centre of mass)."""
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    cam.trackbodyid = model.body("link_0").id
    cam.distance, cam.azimuth, cam.elevation = CAMERA_DISTANCE_M, CAMERA_AZIMUTH_DEG, CAMERA_ELEVATION_DEG
    return cam


class TrackingRenderer:
    """The frames of one environment: a renderer (``rgb_array``) or a viewer (``human``), made at the first
    :meth:`render` and bound to that model; :meth:`close` drops them (a reset that takes another world does).

    Args:
        width_px: the frame's width (pixels).
        height_px: the frame's height (pixels).
    """

    def __init__(self, width_px: int, height_px: int):
        self.width_px, self.height_px = width_px, height_px
        #: The ``rgb_array`` renderer's camera, or None before the first frame.
        self.camera: mujoco.MjvCamera | None = None
        self._renderer = None
        self._viewer = None

    def render(self, mode: str, model: mujoco.MjModel, data: mujoco.MjData):
        """A frame (``mode="rgb_array"``: ``(height, width, 3)`` uint8) or an update of the viewer (``"human"``,
        None).

        Raises:
            gymnasium.error.DependencyNotInstalled: ``"human"`` without a display.
        """
        if mode == "rgb_array":
            if self._renderer is None:
                self._renderer = mujoco.Renderer(model, height=self.height_px, width=self.width_px)
                self.camera = tracking_camera(model)
            self._renderer.update_scene(data, camera=self.camera)
            return self._renderer.render()
        if self._viewer is None:
            if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY")
                                                         or os.environ.get("WAYLAND_DISPLAY")):
                # Checked here: without a display MuJoCo's viewer ends the whole process.
                raise gym.error.DependencyNotInstalled(
                    "render_mode='human' needs a display (DISPLAY is not set); render headless with "
                    "render_mode='rgb_array' and MUJOCO_GL=egl")
            from mujoco import viewer  # imported only when asked for

            self._viewer = viewer.launch_passive(model, data)
            cam = tracking_camera(model)
            self._viewer.cam.type, self._viewer.cam.trackbodyid = cam.type, cam.trackbodyid
            self._viewer.cam.distance, self._viewer.cam.azimuth = cam.distance, cam.azimuth
            self._viewer.cam.elevation = cam.elevation
        self._viewer.sync()
        return None

    def close(self) -> None:
        """Close the renderer and the viewer (the next :meth:`render` makes them anew)."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
            self.camera = None
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None


__all__ = ["CAMERA_AZIMUTH_DEG", "CAMERA_DISTANCE_M", "CAMERA_ELEVATION_DEG", "TrackingRenderer", "tracking_camera"]
