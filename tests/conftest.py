"""Test-wide set-up.  MuJoCo picks its OpenGL back end when first imported: EGL renders headless (method.md
section 5), so it is chosen here, before any test module imports mujoco, unless the caller chose one."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
