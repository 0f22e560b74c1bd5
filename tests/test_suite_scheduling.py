"""The suite's own scheduling (tests/conftest.py): on xdist's workers, a ``timing`` test runs after every other
test, alone, and an xdist group's tests run on one worker.  A small suite of sleeping tests, with this
conftest, is run on two workers; each test writes when it ran and where."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

CONFTEST = Path(__file__).with_name("conftest.py")

SUITE = '''
import json, os, time, pytest
LOG = os.path.join(os.path.dirname(__file__), "log.jsonl")
def record(name):
    start = time.time(); time.sleep(0.2); end = time.time()
    with open(LOG, "a") as f:
        f.write(json.dumps([name, start, end, os.environ.get("PYTEST_XDIST_WORKER")]) + "\\n")
@pytest.mark.parametrize("i", range(6))
def test_plain(i): record("plain")
@pytest.mark.xdist_group("ray")
@pytest.mark.parametrize("i", range(3))
def test_grouped(i): record("grouped")
@pytest.mark.timing
@pytest.mark.parametrize("i", range(2))
def test_timed(i): record("timing")
'''


def run(folder, *args):
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTEST_XDIST")}  # not this worker's name
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--strict-markers",
                           "-o", "markers=timing: t", *args], cwd=folder, capture_output=True, text=True,
                          timeout=300, env=env)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    rows = [json.loads(line) for line in (folder / "log.jsonl").read_text().splitlines()]
    (folder / "log.jsonl").unlink()
    return rows


def test_timing_tests_run_last_and_alone_and_a_group_on_one_worker(tmp_path):
    shutil.copy(CONFTEST, tmp_path / "conftest.py")
    (tmp_path / "test_small.py").write_text(SUITE)
    (tmp_path / "pytest.ini").write_text("[pytest]\n")
    rows = run(tmp_path, "-n", "2", "--dist", "loadgroup")
    assert len(rows) == 11 and {r[3] for r in rows} == {"gw0", "gw1"}  # both workers took tests
    timed = [r for r in rows if r[0] == "timing"]
    others = [r for r in rows if r[0] != "timing"]
    assert len({r[3] for r in timed}) == 1 and len({r[3] for r in rows if r[0] == "grouped"}) == 1
    assert min(r[1] for r in timed) >= max(r[2] for r in others)  # after every other test had ended
    # without xdist, one process runs them all
    rows = run(tmp_path, "-n", "0")
    assert len(rows) == 11 and {r[3] for r in rows} == {None}
