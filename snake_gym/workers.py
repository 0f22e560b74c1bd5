"""A pool of threads for many worlds' jobs (:class:`Workers`), which the thread vector environment steps its
worlds' physics and resets on (:mod:`snake_gym.vector`), and the cores a process may use."""

from __future__ import annotations

import os
import queue
import threading
from collections.abc import Callable, Sequence
from typing import Any


def available_cores() -> int:
    """The cores this process may run on (its affinity where the OS has one, else the machine's)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


class Workers:
    """``n`` threads that run the jobs given to :meth:`submit`, each taking the next one waiting, and report
    each one's end to :meth:`wait` (in the order they end).  The thread that submits can take a job too
    (:meth:`help`): with ``n`` workers and itself, ``n + 1`` threads run the jobs, and with ``n = 0`` it runs
    them all.  A job's exception is reported, not raised, so that the caller can wait for the rest."""

    def __init__(self, n: int):
        self.n = int(n)
        self._jobs: queue.SimpleQueue = queue.SimpleQueue()
        self._done: queue.SimpleQueue = queue.SimpleQueue()
        self._threads = [threading.Thread(target=self._serve, name=f"snake_gym-world-{k + 1}", daemon=True)
                         for k in range(self.n)]
        for thread in self._threads:
            thread.start()
        self.closed = False

    def _serve(self) -> None:
        jobs = self._jobs
        while True:
            job = jobs.get()
            if job is None:
                return
            self._run(*job)

    def submit(self, fn: Callable[[], Any], tag, here: bool = False) -> None:
        """Queue ``fn()`` (or, ``here``, run it now in this thread); :meth:`wait` returns ``tag`` once it has
        run."""
        if self.closed:
            raise RuntimeError("the vector env is closed")
        if here:
            self._run(fn, tag)
        else:
            self._jobs.put((fn, tag))

    def _run(self, fn, tag) -> None:
        try:
            fn()
            self._done.put((tag, None))
        except BaseException as err:  # noqa: BLE001 -- reported, as a worker's is
            self._done.put((tag, err))

    def help(self) -> bool:
        """Run one queued job in this thread, if one waits (True), else return False."""
        try:
            fn, tag = self._jobs.get_nowait()
        except queue.Empty:
            return False
        self._run(fn, tag)
        return True

    def wait(self) -> tuple[Any, BaseException | None]:
        """The next job to end (its tag, and its exception or None), helping with the queued ones meanwhile."""
        while True:
            try:
                return self._done.get_nowait()
            except queue.Empty:
                if not self.help():
                    return self._done.get()

    def run_all(self, fns: Sequence[Callable[[], Any]], here=frozenset()) -> None:
        """Run every one of ``fns`` (those whose index is in ``here`` in this thread) and return when all are
        done, raising the first exception; every job is waited for, whatever is raised."""
        submitted, error = 0, None
        try:
            for k, fn in enumerate(fns):
                self.submit(fn, k, here=k in here)
                submitted += 1
        finally:
            for _ in range(submitted):
                _, err = self.wait()
                error = error or err
        if error is not None:
            raise error

    def close(self) -> None:
        """Stop the threads (idempotent)."""
        if self.closed:
            return
        self.closed = True
        for _ in self._threads:
            self._jobs.put(None)
        for thread in self._threads:
            thread.join()


__all__ = ["Workers", "available_cores"]
