"""Progress reports: plain lines at every tenth with elapsed time and an estimate where the stream is not a
terminal, a bar where it is."""

import io

import pytest

from snake_gym.progress import ProgressLines, progress


class Clock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def test_a_line_at_the_start_at_every_tenth_and_at_the_end_with_an_estimate_of_the_rest():
    clock, out = Clock(), io.StringIO()
    report = ProgressLines(40, "episodes", file=out, clock=clock)
    for done in range(1, 41):
        clock.now += 2.0  # 2 s an episode
        report.update_to(done)
    lines = out.getvalue().splitlines()
    assert lines[0] == "episodes: 0/40 (0 %), 0 s elapsed"
    assert [int(line.split()[1].split("/")[0]) for line in lines] == list(range(0, 41, 4))
    assert lines[1] == "episodes: 4/40 (10 %), 8 s elapsed, about 72 s left"
    assert lines[5] == "episodes: 20/40 (50 %), 40 s elapsed, about 40 s left"
    assert lines[-1] == "episodes: 40/40 (100 %), 80 s elapsed, done"


def test_jumps_repeats_and_overshoots_give_one_line_each_and_never_go_back():
    clock, out = Clock(), io.StringIO()
    report = ProgressLines(10, "steps", file=out, clock=clock)
    clock.now += 5
    report.update_to(7)  # seven tenths at once: one line
    report.update_to(7)
    report.update_to(3)  # a count never goes back
    clock.now += 5
    report.update_to(12)
    assert out.getvalue().splitlines()[1:] == ["steps: 7/10 (70 %), 5 s elapsed, about 2 s left",
                                               "steps: 10/10 (100 %), 10 s elapsed, done"]
    assert report.n == 10


def test_a_resumed_job_estimates_from_the_units_done_in_this_run_only():
    clock, out = Clock(), io.StringIO()
    report = ProgressLines(100, "episodes", initial=50, file=out, clock=clock)
    clock.now += 30
    report.update_to(60)  # 10 in 30 s: 40 left take 120 s
    assert out.getvalue().splitlines() == ["episodes: 50/100 (50 %), 0 s elapsed",
                                           "episodes: 60/100 (60 %), 30 s elapsed, about 120 s left"]


@pytest.mark.parametrize("kwargs, match", [({"total": 0}, "total = 0"), ({"total": 5, "initial": 6}, "initial = 6"),
                                           ({"total": 5, "step": 0}, "step = 0")])
def test_bad_arguments_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ProgressLines(desc="x", file=io.StringIO(), **kwargs)


class Terminal(io.StringIO):
    def isatty(self):
        return True


def test_lines_where_the_stream_is_not_a_terminal_and_a_bar_where_it_is():
    plain = io.StringIO()
    with progress(5, "episodes", file=plain) as report:
        report.update_to(5)
    assert isinstance(report, ProgressLines) and plain.getvalue().splitlines()[-1].endswith("done")
    terminal = Terminal()
    with progress(5, "episodes", file=terminal) as bar:
        bar.update_to(2)
        bar.update_to(5)
    assert not isinstance(bar, ProgressLines)
    assert "\r" in terminal.getvalue() and "5/5" in terminal.getvalue()
