"""Helpers shared by every configuration dataclass: key checks with "did you mean" hints, typed value checks.

The configuration classes themselves live with what they configure (:class:`pushdata.sim.SimConfig`,
:class:`pushdata.collect.CollectConfig`, ...); each validates its values on construction and raises
:class:`~pushdata.errors.ConfigError` quoting the bad value.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import fields
from typing import Any

from pushdata.errors import ConfigError

__all__ = ["check_config_keys", "check_range", "check_int", "check_xy"]

def check_range(owner: str, name: str, value: Any, low: float, high: float, *, low_open: bool = False) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{owner}.{name}={value!r} is not a number.") from exc
    too_low = number <= low if low_open else number < low
    if not math.isfinite(number) or too_low or number > high:
        bracket = "(" if low_open else "["
        raise ConfigError(f"{owner}.{name}={value!r} is outside {bracket}{low}, {high}].")
    return number


def check_int(owner: str, name: str, value: Any, low: int, high: int) -> int:
    try:
        is_integer = not isinstance(value, bool) and float(value).is_integer()
    except (TypeError, ValueError):
        is_integer = False
    if not is_integer:
        raise ConfigError(f"{owner}.{name}={value!r} must be an integer.")
    number = int(value)
    if not low <= number <= high:
        raise ConfigError(f"{owner}.{name}={value!r} is outside [{low}, {high}].")
    return number


def check_xy(owner: str, name: str, value: Any) -> tuple[float, float]:
    try:
        pair = tuple(float(v) for v in value)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{owner}.{name}={value!r} must be an (x, y) pair in metres.") from exc
    if len(pair) != 2 or not all(math.isfinite(v) for v in pair):
        raise ConfigError(f"{owner}.{name}={value!r} must be a finite (x, y) pair in metres.")
    return pair[0], pair[1]


def check_config_keys(cls: type, data: dict[str, Any]) -> None:
    """Raise :class:`ConfigError` unless ``data`` is a dict whose keys are fields of dataclass ``cls``.

    Unknown keys are quoted with a close valid name when there is one ("did you mean ...?").
    """
    if not isinstance(data, dict):
        raise ConfigError(f"{cls.__name__}.from_dict expects a dict, got {type(data).__name__}.")
    known = {f.name for f in fields(cls)}
    unknown = sorted(set(data) - known)
    if unknown:
        hints = []
        for key in unknown:
            close = difflib.get_close_matches(key, sorted(known), n=1, cutoff=0.6)
            hints.append(f"{key!r}" + (f" (did you mean {close[0]!r}?)" if close else ""))
        raise ConfigError(f"unknown {cls.__name__} keys {', '.join(hints)}; valid keys: {sorted(known)}.")


