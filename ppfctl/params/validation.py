"""The rules a parameter set's ``__post_init__`` applies to its fields.

Each raises :class:`ValueError` naming the field (``owner.name``), its value and
the rule it breaks, so that a bad value on the command line or in a sweep is
reported on one line before anything runs.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any


def _fail(owner: str, name: str, value: Any, rule: str) -> None:
    raise ValueError(f"{owner}.{name} = {value!r} is invalid: must be {rule}")


def _finite(owner: str, obj: Any) -> None:
    """Every float field of `obj` must be finite (NaN and inf are rejected)."""
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            continue
        if not math.isfinite(v):
            _fail(owner, f.name, v, "a finite number")


def _positive(owner: str, obj: Any, *names: str) -> None:
    for n in names:
        if not getattr(obj, n) > 0:
            _fail(owner, n, getattr(obj, n), "> 0")


def _nonnegative(owner: str, obj: Any, *names: str) -> None:
    for n in names:
        if not getattr(obj, n) >= 0:
            _fail(owner, n, getattr(obj, n), ">= 0")


def _choice(owner: str, obj: Any, name: str, options: tuple[str, ...]) -> None:
    v = getattr(obj, name)
    if v not in options:
        _fail(owner, name, v, "one of " + ", ".join(repr(o) for o in options))
