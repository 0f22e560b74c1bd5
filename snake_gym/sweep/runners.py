"""Where a sweep's trials run: one interface (submit, wait, running, close, describe), two back ends, as
stable-baselines3's ``VecEnv`` has two: :class:`SerialRunner` in this process, :class:`RayRunner` as Ray tasks."""

from __future__ import annotations

import os
import sys
import traceback

from snake_gym.sweep.trials import SweepError, run_trial


def _error_text(err: BaseException) -> str:
    cause = getattr(err, "cause", None)  # a RayTaskError carries the trial's own exception
    head = f"{type(cause or err).__name__}: {cause or err}".strip()
    lines = str(err).strip().splitlines() if cause is not None else traceback.format_exception(err)
    tail = "".join(line if line.endswith("\n") else line + "\n" for line in lines[-12:])
    return head.splitlines()[0][:500] + "\n" + tail[-3000:]


class SerialRunner:
    """Runs the trials in this process, one after another, each when the driver waits for it: the reference.

    The runner interface: ``submit(key, config, attempt)``; ``wait()``, the ``(key, result, error)`` of trials
    that finished since (a result, or the error's text); ``running()``, how many are out; ``close(cancel)``;
    ``describe()``, where the trials run, in words."""

    name = "serial"

    def __init__(self, cpus_per_trial: int, gpus_per_trial: float):
        self.cpus, self.gpus, self.queue = cpus_per_trial, gpus_per_trial, []

    def submit(self, key, config: dict, attempt: int, workdir=None) -> None:
        """Queue trial ``key`` (attempt ``attempt``) to run at a later :meth:`wait`, in ``workdir`` where given
        (:func:`~snake_gym.sweep.trials.run_trial`: resumable).

        Raises:
            SweepError: ``config`` asks for ``crash_attempts``, which would end this process.
        """
        if config.get("crash_attempts"):
            raise SweepError("crash_attempts would end this process: it tests Ray's workers, not backend='serial'")
        self.queue.append((key, config, attempt, workdir))

    def wait(self):
        """Run the next submitted trial and return it, so that the driver keeps each result before the next
        trial starts (an interrupted serial sweep loses only the trial it was running)."""
        if not self.queue:
            return []
        key, config, attempt, workdir = self.queue.pop(0)
        try:
            return [(key, run_trial(config, attempt, self.cpus, self.gpus, workdir), None)]
        except Exception as err:  # a failing trial is the sweep's to report, not to stop at
            return [(key, None, _error_text(err))]

    def running(self) -> int:
        """How many submitted trials have not run yet."""
        return len(self.queue)

    def close(self, cancel: bool = False) -> None:
        """Nothing to release: trials run only inside :meth:`wait` (``cancel`` is ignored)."""
        pass

    def describe(self) -> str:
        """Where the trials run, in words."""
        return "in this process, one trial after another"


class RayRunner:
    """Submits each trial as a Ray task with its resources; the driver retries, so Ray's own retries are off."""

    name = "ray"

    def __init__(self, cpus_per_trial: int, gpus_per_trial: float, address: str | None, num_cpus: int | None,
                 runtime_env: dict | None):
        try:
            import ray
        except ImportError:
            raise SweepError("the Ray backend needs Ray: pip install -e '.[ray]' (or backend='serial')") from None
        self.ray = ray
        self.started = not ray.is_initialized()
        if self.started:
            address = address or os.environ.get("RAY_ADDRESS") or "local"
            kwargs = {"num_cpus": num_cpus} if address == "local" and num_cpus else {}
            ray.init(address=address, runtime_env=runtime_env, include_dashboard=False,
                     logging_level="warning", **kwargs)
        resources = ray.cluster_resources()
        short = [f"{need:g} {name}(s) per trial, the cluster has {resources.get(key, 0):g}"
                 for name, key, need in (("CPU", "CPU", cpus_per_trial), ("GPU", "GPU", gpus_per_trial))
                 if need > resources.get(key, 0)]
        if short:
            if self.started and address == "local":  # a local instance does not grow: nothing would ever run
                ray.shutdown()
                raise SweepError(f"no trial fits on this machine's Ray: {'; '.join(short)}")
            print(f"warning: no node has room for a trial yet ({'; '.join(short)}); the trials wait for an "
                  "autoscaling cluster to add one", file=sys.stderr)
        self.remote = ray.remote(run_trial).options(num_cpus=cpus_per_trial, num_gpus=gpus_per_trial,
                                                    max_retries=0, retry_exceptions=False)
        self.cpus, self.gpus = cpus_per_trial, gpus_per_trial
        self.pending: dict = {}

    def submit(self, key, config: dict, attempt: int, workdir=None) -> None:
        """Start trial ``key`` (attempt ``attempt``) as a Ray task with the per-trial CPUs and GPUs.

        Raises:
            SweepError: a ``workdir`` (resumable trials keep their checkpoints on the driver's machine, which
                a task on another node cannot reach).
        """
        if workdir is not None:
            raise SweepError("resumable trials run with backend='serial' only (their work folders are the driver's)")
        self.pending[self.remote.remote(config, attempt, self.cpus, self.gpus)] = key

    def wait(self):
        """The ``(key, result, error)`` of at most one finished trial (a result, or the error's text): waits up
        to 1 s for one, so that Ctrl-C gets through, and returns an empty list if none finished by then (at once
        if none is out)."""
        if not self.pending:
            return []
        ready, _ = self.ray.wait(list(self.pending), num_returns=1, timeout=1.0)  # 1 s: Ctrl-C gets through
        out = []
        for ref in ready:
            key = self.pending.pop(ref)
            try:
                out.append((key, self.ray.get(ref), None))
            except Exception as err:  # RayTaskError (the trial raised), WorkerCrashedError, NodeDiedError...
                out.append((key, None, _error_text(err)))
        return out

    def running(self) -> int:
        """How many submitted trials have not been returned by :meth:`wait`."""
        return len(self.pending)

    def close(self, cancel: bool = False) -> None:
        """Forget the trials still out (with ``cancel``, force-cancel their tasks first) and shut Ray down if
        this runner started it."""
        if cancel:
            for ref in self.pending:
                try:
                    self.ray.cancel(ref, force=True)
                except Exception:  # already finished or gone with its worker
                    pass
        self.pending.clear()
        if self.started:
            self.ray.shutdown()

    def describe(self) -> str:
        """The cluster in words: its live nodes, CPUs and GPUs, and each trial's share."""
        resources = self.ray.cluster_resources()
        nodes = len([n for n in self.ray.nodes() if n.get("Alive")])
        return (f"on Ray: {nodes} node(s), {resources.get('CPU', 0):g} CPUs, {resources.get('GPU', 0):g} GPUs; "
                f"{self.cpus} CPU(s) and {self.gpus:g} GPU(s) per trial")


#: The back ends by name (``run_sweep``'s ``backend``).
RUNNERS = {"ray": RayRunner, "serial": SerialRunner}
