"""Test-wide set-up.  MuJoCo picks its OpenGL back end when first imported: EGL renders headless (method.md
section 5), so it is chosen here, before any test module imports mujoco, unless the caller chose one.

The suite runs on pytest-xdist's workers (``addopts`` in pyproject.toml: ``-n auto --dist loadgroup``), with two
kinds of test kept apart (docs/reproducibility.md, "The test suite"):

- ``@pytest.mark.timing``: a test that compares measured timings (one configuration faster than another).
  Such tests run after every other test, alone, on one worker while the others wait
  (:class:`SerialLastScheduling`), so no other test shares the cores with them; without xdist (``-p no:xdist``,
  ``-n 0``) they run in the one process like any other.
- ``@pytest.mark.xdist_group("ray")``: the tests that start a local Ray run on one worker, one after another,
  so that two Ray clusters never start at once on the machine.
"""

import json
import os
import tempfile
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

# Property tests (tests/test_properties.py): the default profile draws the same examples on every run (a fixed
# seed, so CI is repeatable) with no per-example deadline (an environment's first reset settles the robot);
# HYPOTHESIS_PROFILE=explore draws at random, to look for new failures, and ten times as many examples per
# property (tests/test_properties.py's examples(); a test's own max_examples overrides a profile's).
from hypothesis import settings  # noqa: E402

settings.register_profile("default", deadline=None, derandomize=True, print_blob=True)
settings.register_profile("explore", deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))

#: The xdist group of the ``timing`` tests: :class:`SerialLastScheduling` runs it last and alone.
SERIAL_GROUP = "serial_timing"
#: The workers' input that names the folder where each writes its tests' groups (``workerinput``).
GROUPS_KEY = "snake_gym_test_groups"


def group_of(item) -> str | None:
    """The work unit a test belongs to: :data:`SERIAL_GROUP` for a ``timing`` test, the name of its
    ``xdist_group`` mark, or None (a unit of its own)."""
    names = {str(m.args[0] if m.args else m.kwargs.get("name", "default")) for m in item.iter_markers("xdist_group")}
    if item.get_closest_marker("timing") is not None:
        if names:
            raise pytest.UsageError(f"{item.nodeid}: a timing test runs alone; it cannot be in an xdist_group")
        return SERIAL_GROUP
    return "_".join(sorted(names)) or None


@pytest.hookimpl(trylast=True)  # after every other plugin has set the tests' ids
def pytest_collection_modifyitems(config, items):
    """On an xdist worker: write each test's group (:func:`group_of`) where the controller's scheduler reads
    it.  xdist's own ``loadgroup`` appends the group to the test's id, which pytest 9.2's ids no longer allow
    (xdist 3.8 sets ``item._nodeid``, which pytest 9.2 does not read), so the groups travel in this file."""
    folder = getattr(config, "workerinput", {}).get(GROUPS_KEY)
    if folder is None:
        return
    groups = {item.nodeid: group for item in items if (group := group_of(item)) is not None}
    path = Path(folder) / f"{config.workerinput['workerid']}.json"
    path.with_suffix(".tmp").write_text(json.dumps(groups))
    path.with_suffix(".tmp").replace(path)


try:
    from xdist.scheduler import LoadScopeScheduling
except ImportError:  # without pytest-xdist the suite runs in one process: every test is serial anyway
    LoadScopeScheduling = None

if LoadScopeScheduling is not None:

    class SerialLastScheduling(LoadScopeScheduling):
        """``--dist loadgroup`` as this suite runs it: every test a unit of work but an xdist group's tests one
        unit, sent to one worker (xdist's scope scheduling, larger units first), with the group
        :data:`SERIAL_GROUP` (the ``timing`` tests) held back until every other test has finished: the other
        workers are then shut down (a worker runs the last test it was sent only when told to stop), and once
        they have stopped, the group goes to the one left.  The groups come from the file the workers write
        (:func:`pytest_collection_modifyitems`)."""

        def __init__(self, config, log=None, folder=None):
            super().__init__(config, log)
            self.folder = Path(folder)
            self.groups = None
            self.serial_node = None

        def _split_scope(self, nodeid: str) -> str:
            if self.groups is None:  # the workers wrote it before they reported their collection
                written = sorted(self.folder.glob("*.json"))
                self.groups = json.loads(written[0].read_text()) if written else {}
            group = self.groups.get(nodeid)
            return nodeid if group is None else f"@{group}"

        def _serial_waiting(self) -> bool:
            return list(self.workqueue) == [f"@{SERIAL_GROUP}"]

        def _assign_work_unit(self, node):
            serial = f"@{SERIAL_GROUP}"
            if serial in self.workqueue and len(self.workqueue) > 1:
                self.workqueue.move_to_end(serial)
            if not self.workqueue:
                return
            if not self._serial_waiting():
                return super()._assign_work_unit(node)
            if self.serial_node is None:
                self.serial_node = node
                for other in self.nodes:
                    if other is not node and not other.shutting_down:
                        other.shutdown()
            self._start_serial()

        def _start_serial(self):
            """Send the serial unit to its worker once every other worker has run all it was sent."""
            if not self._serial_waiting() or self.serial_node not in self.assigned_work:
                return
            others = [n for n in self.nodes if n is not self.serial_node]
            if all(self._pending_of(self.assigned_work[n]) == 0 for n in others):
                super()._assign_work_unit(self.serial_node)

        def mark_test_complete(self, node, item_index, duration=0):
            super().mark_test_complete(node, item_index, duration)
            if self.serial_node is not None:
                self._start_serial()

        def remove_node(self, node):
            crashed = super().remove_node(node)
            if node is self.serial_node and self._serial_waiting():
                self.serial_node = None  # its worker died: the next one to ask gets the unit
                for other in self.nodes:
                    self._reschedule(other)
            elif self.serial_node is not None:
                self._start_serial()
            return crashed

    def pytest_configure(config):
        if config.getvalue("dist") == "loadgroup" and not hasattr(config, "workerinput"):
            config._snake_gym_groups = tempfile.TemporaryDirectory(prefix="snake_gym_test_groups_")

    def pytest_unconfigure(config):
        folder = getattr(config, "_snake_gym_groups", None)
        if folder is not None:
            folder.cleanup()

    def pytest_configure_node(node):
        folder = getattr(node.config, "_snake_gym_groups", None)
        if folder is not None:
            node.workerinput[GROUPS_KEY] = folder.name

    def pytest_xdist_make_scheduler(config, log):
        folder = getattr(config, "_snake_gym_groups", None)
        if folder is not None:
            return SerialLastScheduling(config, log, folder.name)
        return None
