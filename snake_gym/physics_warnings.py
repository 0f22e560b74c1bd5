"""MuJoCo's warnings in one episode: which were issued since reset, in words, and whether the state diverged."""

from __future__ import annotations

import mujoco
import numpy as np

#: MuJoCo's warnings that the state diverged (it resets the data when it issues them).
_BADQPOS, _BADQVEL, _BADQACC = (int(mujoco.mjtWarning.mjWARN_BADQPOS), int(mujoco.mjtWarning.mjWARN_BADQVEL),
                                int(mujoco.mjtWarning.mjWARN_BADQACC))
#: MuJoCo's warning names by index into ``data.warning`` (``mjWARN_BADQACC`` -> ``"BADQACC"``), and what each
#: one's ``lastinfo`` counts (MuJoCo's own messages: ``engine_io.c``'s ``mju_warningText``).
_WARNING_NAMES = tuple(name[len("mjWARN_"):] for name, value in sorted(mujoco.mjtWarning.__members__.items(),
                                                                       key=lambda kv: int(kv[1]))
                       if name != "mjNWARNING")
_WARNING_INFO = {"INERTIA": "body", "CONTACTFULL": "contacts", "CNSTRFULL": "constraints", "BADQPOS": "DOF",
                 "BADQVEL": "DOF", "BADQACC": "DOF", "BADCTRL": "actuator"}


class PhysicsWarnings:
    """MuJoCo's warning counters of ``data``, counted from a mark (:meth:`mark`, at every reset)."""

    def __init__(self, data: mujoco.MjData):
        self.data = data
        self._counts = data.warning.number  # a view of MuJoCo's own counters
        self._divergences_at_mark = 0
        self._at_mark = np.zeros_like(self._counts)
        self._n_at_mark = 0

    def __getstate__(self):
        state = self.__dict__.copy()
        del state["_counts"]  # a view into data: rebuilt on the unpickled data
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._counts = self.data.warning.number

    def mark(self) -> None:
        """Count from now on."""
        self._divergences_at_mark = self._divergences()
        self._at_mark = self._counts.copy()
        self._n_at_mark = int(self._at_mark.sum())

    def _divergences(self) -> int:
        counts = self._counts  # np.take would copy them
        return int(counts[_BADQPOS]) + int(counts[_BADQVEL]) + int(counts[_BADQACC])

    def diverged(self) -> bool:
        """Whether one of MuJoCo's bad position, velocity or acceleration warnings came since the mark."""
        return self._divergences() != self._divergences_at_mark

    def counts(self) -> dict[str, int]:
        """Name (``"BADQACC"``, ``"CONTACTFULL"``, ...) -> how many times since the mark; empty when there
        were none (the usual case, checked in a microsecond)."""
        counts = self._counts
        if int(counts.sum()) == self._n_at_mark:
            return {}
        new = counts - self._at_mark
        return {_WARNING_NAMES[i]: int(n) for i, n in enumerate(new) if n > 0}

    def describe(self) -> str:
        """:meth:`counts` in words, with MuJoCo's index of the last one (``"BADQACC x1 (last at DOF 6)"``);
        ``""`` when there were none."""
        parts = []
        for name, n in self.counts().items():
            i = _WARNING_NAMES.index(name)
            parts.append(f"{name} x{n} (last at {_WARNING_INFO.get(name, 'index')} "
                         f"{int(self.data.warning[i].lastinfo)})")
        return ", ".join(parts)
