"""Checks of user arguments: each failure is a ``ValueError`` that names the argument and its valid range."""

from __future__ import annotations

import dataclasses

import numpy as np


def real_arg(name: str, value, ok, valid: str) -> float:
    """``value`` as a float if it is a finite real number (not a bool) with ``ok(value)``; else a
    ``ValueError`` naming the argument and its valid range."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} must be {valid}, got {value!r}")
    v = float(value)
    if not (np.isfinite(v) and ok(v)):
        raise ValueError(f"{name} must be {valid}, got {value!r}")
    return v


def int_arg(name: str, value, ok, valid: str) -> int:
    """``value`` as an int if it is an integer (not a bool) with ``ok(value)``; else a ``ValueError``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or not ok(int(value)):
        raise ValueError(f"{name} must be {valid}, got {value!r}")
    return int(value)


def robot_kwarg(kwargs: dict) -> None:
    """Turn ``kwargs["robot"]``, if a dict, into the :class:`~snake_gym.robot.SnakeRobotConfig` it describes, in
    place: for a task that needs the robot before :class:`SnakePoleEnv` itself reads its arguments."""
    from snake_gym.robot import SnakeRobotConfig

    if kwargs.get("robot") is not None:
        kwargs["robot"] = config_arg("robot", kwargs["robot"], SnakeRobotConfig)


def config_arg(name: str, value, cls):
    """``value`` as a ``cls`` (a dataclass): an instance passes as it is, None stays None, and a plain dict (as
    a YAML or JSON config carries it) builds one, its lists becoming tuples and dicts under a field whose
    default is itself a dataclass (such as :class:`~snake_gym.sim.HoldConfig`'s ``hand``) building that.

    Raises:
        ValueError: anything else, a key ``cls`` has no field for (naming the fields it has), or a value the
            dataclass itself refuses.
    """
    if value is None or isinstance(value, cls):
        return value
    if not isinstance(value, dict):
        raise ValueError(f"{name} must be a {cls.__name__}, a dict of its fields, or None; got {value!r}")
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(value) - set(fields))
    if unknown:
        raise ValueError(f"{name} has no field(s) {unknown}; {cls.__name__}'s fields are {sorted(fields)}")
    kwargs = {}
    for key, item in value.items():
        field = fields[key]
        default = (field.default_factory() if field.default_factory is not dataclasses.MISSING
                   else field.default)
        if isinstance(item, dict) and dataclasses.is_dataclass(default):
            item = config_arg(f"{name}.{key}", item, type(default))
        elif isinstance(item, list):
            item = tuple(item)
        kwargs[key] = item
    try:
        return cls(**kwargs)
    except TypeError as err:
        raise ValueError(f"{name}: {err}") from None
