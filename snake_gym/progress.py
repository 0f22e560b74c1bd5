"""Progress of a long job, on a terminal or in a log.

On a terminal the scripts draw a tqdm bar.  A bar is no use in a log file, CI or ``nohup``'s output (tqdm
draws nothing there, and a redrawn line would fill the log), so there :class:`ProgressLines` prints one
line each time another tenth of the work is done, with the time elapsed and an estimate of the rest::

    episodes: 27/270 (10 %), 19 s elapsed, about 171 s left

:func:`progress` picks between the two by whether the stream is a terminal.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO


class ProgressLines:
    """A progress report of plain lines: one when the job starts, one each time the finished share of
    ``total`` passes another ``step`` (a tenth by default), and the last at ``total``.

    The estimate of the time left is the elapsed time over the units finished in this run (units done before
    it, ``initial``, as when a job resumes, cost nothing here) times the units left.

    Args:
        total: the units of work (episodes, steps), > 0.
        desc: what the units are, the start of each line.
        initial: units already done when the job starts.
        step: the share of ``total`` between two lines, in (0, 1].
        file: where the lines go (stderr by default).
        clock: seconds now (``time.perf_counter``; a test passes its own).

    Raises:
        ValueError: ``total`` < 1, ``initial`` outside [0, total] or ``step`` outside (0, 1].
    """

    def __init__(self, total: int, desc: str = "done", initial: int = 0, step: float = 0.1,
                 file: TextIO | None = None, clock=time.perf_counter):
        if total < 1:
            raise ValueError(f"total = {total}: a progress report needs at least one unit of work")
        if not 0 <= initial <= total:
            raise ValueError(f"initial = {initial}: must be in [0, total = {total}]")
        if not 0 < step <= 1:
            raise ValueError(f"step = {step}: must be in (0, 1]")
        self.total, self.desc, self.step = total, desc, step
        self.file = file if file is not None else sys.stderr
        self._clock = clock
        self._start = clock()
        self._initial = self.n = initial
        self._passed = self._steps_passed(initial)
        self._line(initial)

    def _steps_passed(self, done: int) -> int:
        """How many multiples of ``step * total`` ``done`` has reached."""
        return int(done / (self.step * self.total) + 1e-9)

    def _line(self, done: int) -> None:
        elapsed = self._clock() - self._start
        text = f"{self.desc}: {done}/{self.total} ({100 * done / self.total:.0f} %), {elapsed:.0f} s elapsed"
        if done >= self.total:
            text += ", done"
        elif done > self._initial:
            left = elapsed / (done - self._initial) * (self.total - done)
            text += f", about {left:.0f} s left"
        print(text, file=self.file, flush=True)

    def update_to(self, done: int) -> None:
        """Report that ``done`` units are finished (a count, not an increment; it never goes back)."""
        done = min(max(done, self.n), self.total)
        if done == self.n:
            return
        self.n = done
        passed = self._steps_passed(done)
        if passed > self._passed or done == self.total:
            self._line(done)
            self._passed = passed

    def close(self) -> None:
        """Nothing to release; for the same interface as a tqdm bar."""

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class _Bar:
    """A tqdm bar with :meth:`ProgressLines.update_to`'s interface."""

    def __init__(self, total: int, desc: str, initial: int, file: TextIO):
        from tqdm import tqdm

        self._bar = tqdm(total=total, initial=initial, desc=desc, unit="", file=file)

    def update_to(self, done: int) -> None:
        self._bar.update(max(0, min(done, self._bar.total) - self._bar.n))  # as ProgressLines: never back

    def close(self) -> None:
        self._bar.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def progress(total: int, desc: str, initial: int = 0, file: TextIO | None = None):
    """A progress report on ``file`` (stderr by default): a tqdm bar where it is a terminal,
    :class:`ProgressLines` where it is not.  Use it as a context manager and call ``update_to(done)``."""
    file = file if file is not None else sys.stderr
    is_terminal = getattr(file, "isatty", lambda: False)()
    if is_terminal:
        return _Bar(total, desc, initial, file)
    return ProgressLines(total, desc, initial=initial, file=file)


__all__ = ["ProgressLines", "progress"]
