"""Test-wide set-up.  MuJoCo picks its OpenGL back end when first imported: EGL renders headless (method.md
section 5), so it is chosen here, before any test module imports mujoco, unless the caller chose one."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

# Property tests (tests/test_properties.py): the default profile draws the same examples on every run (a fixed
# seed, so CI is repeatable) with no per-example deadline (an environment's first reset settles the robot);
# HYPOTHESIS_PROFILE=explore draws at random, to look for new failures, and ten times as many examples per
# property (tests/test_properties.py's examples(); a test's own max_examples overrides a profile's).
from hypothesis import settings  # noqa: E402

settings.register_profile("default", deadline=None, derandomize=True, print_blob=True)
settings.register_profile("explore", deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))
