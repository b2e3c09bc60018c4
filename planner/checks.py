"""Argument checks shared by every layer: each returns the cleaned value or raises a
``ValueError`` that names the argument, the accepted values and what it got.

>>> check_number("finger_radius", 0.003, lo=0.0, unit="m")
0.003
>>> check_number("finger_radius", -1, lo=0.0, unit="m")
Traceback (most recent call last):
...
ValueError: finger_radius must be a finite number in [0.0, inf] (m), got -1
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Iterable

import numpy as np

__all__ = [
    "check_bool",
    "check_choice",
    "check_integer",
    "check_number",
    "check_output_file",
    "check_pair",
    "check_points",
    "check_unknown",
    "UnknownArgumentError",
]


def _is_real(value: object) -> bool:
    return not isinstance(value, (bool, np.bool_)) and isinstance(
        value, (int, float, np.integer, np.floating)
    )


def check_number(
    name: str,
    value: object,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
    unit: str = "",
) -> float:
    """A finite real in ``[lo, hi]`` (either end open or absent), as a float: a Python or
    numpy number, not a string or a boolean."""
    try:
        if isinstance(value, (str, bytes, bool, np.bool_)):
            raise TypeError
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number{_unit(unit)}, got {value!r}") from None
    bad = (
        not math.isfinite(v)
        or (lo is not None and (v < lo or (lo_open and v == lo)))
        or (hi is not None and (v > hi or (hi_open and v == hi)))
    )
    if bad:
        rng = (
            ""
            if lo is None and hi is None
            else f" in {'(' if lo_open else '['}{lo if lo is not None else '-inf'}, "
            f"{hi if hi is not None else 'inf'}{')' if hi_open else ']'}"
        )
        raise ValueError(f"{name} must be a finite number{rng}{_unit(unit)}, got {value!r}")
    return v


def check_integer(name: str, value: object, lo: int | None = None, hi: int | None = None) -> int:
    """An integer (not a bool) in ``[lo, hi]``."""
    ok = not isinstance(value, (bool, np.bool_)) and isinstance(value, (int, np.integer))
    if ok:
        ok = (lo is None or value >= lo) and (hi is None or value <= hi)  # type: ignore[operator]
    if not ok:
        if lo is not None and hi is not None:
            rng = f"in [{lo}, {hi}]"
        elif lo is not None:
            rng = f">= {lo}"
        elif hi is not None:
            rng = f"<= {hi}"
        else:
            rng = ""
        raise ValueError(f"{name} must be an integer {rng}, got {value!r}".replace("  ", " "))
    return int(value)  # type: ignore[arg-type]


def check_bool(name: str, value: object) -> bool:
    """A boolean: ``True``/``False`` (numpy's too) or the integers 0 and 1."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)) and value in (0, 1):
        return bool(value)
    raise ValueError(f"{name} must be True or False, got {value!r}")


def check_choice(name: str, value: object, choices: Iterable[object]) -> object:
    """One of ``choices``."""
    choices = tuple(choices)
    if value not in choices:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, choices))}, got {value!r}")
    return value


def check_pair(
    name: str, value: object, lo: float, hi: float, integer: bool = False, unit: str = ""
) -> tuple:
    """A pair ``(a, b)`` with ``lo <= a <= b <= hi``: integers, or finite reals."""
    try:
        a, b = value  # type: ignore[misc]
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a pair (lo, hi){_unit(unit)}, got {value!r}") from None
    if integer:
        ok = all(
            not isinstance(x, (bool, np.bool_)) and isinstance(x, (int, np.integer)) for x in (a, b)
        )
        if not ok:
            raise ValueError(f"{name} must be a pair of integers (lo, hi), got {value!r}")
        a, b = int(a), int(b)
    else:
        if not (_is_real(a) and _is_real(b)):
            raise ValueError(
                f"{name} must be a pair of numbers (lo, hi){_unit(unit)}, got {value!r}"
            )
        a, b = float(a), float(b)
    if not (math.isfinite(a) and math.isfinite(b) and lo <= a <= b <= hi):
        raise ValueError(
            f"{name} must satisfy {lo} <= lo <= hi <= {hi}{_unit(unit)}, got {value!r}"
        )
    return a, b


MAX_FINGER_RADIUS = 0.05  # m: the largest tip radius (a 10 cm ball)
_NAME_MAX = 255  # bytes in one file name (Linux, macOS, Windows)


def check_output_file(name: str, path: object, suffixes: Iterable[str] | None = None):
    """A file path to write: of one of ``suffixes`` (case-insensitive) where given, not an
    existing directory, in a writable directory that exists, every name in it short enough
    for the file system. Returns it as a ``pathlib.Path``. (The file is written whole or not
    at all: ``stable_support.planner.output.atomic_output``.)"""
    p = _output_path(name, path)
    if suffixes is not None:
        suffixes = tuple(suffixes)
        if p.suffix.lower() not in suffixes:
            raise ValueError(f"{name}: the file must end in {', '.join(suffixes)}, got {str(p)!r}")
    if _looked_at(name, p, p.is_dir):
        raise ValueError(f"{name}: {str(p)!r} is a directory; give a file name")
    _check_writable_dir(name, p.parent)
    return p


def check_output_dir(name: str, path: object, parents: bool = False):
    """A directory to write files into: not an existing file, its names short enough for the
    file system, writable where it exists; otherwise it is made, one level under a writable
    directory (``parents``: under its nearest existing ancestor, which must be writable).
    Returns it as a ``pathlib.Path``."""
    p = _output_path(name, path)
    if _looked_at(name, p, p.exists):
        if not p.is_dir():
            raise ValueError(f"{name}: {str(p)!r} is a file, not a directory")
        _check_writable_dir(name, p)
        return p
    base = p.parent
    while parents and not _looked_at(name, base, base.exists) and base != base.parent:
        base = base.parent
    _check_writable_dir(name, base)
    return p


def _output_path(name: str, path: object):
    from pathlib import Path

    try:
        p = Path(path)  # type: ignore[arg-type]
    except TypeError:
        raise ValueError(f"{name} must be a file path, got {path!r}") from None
    too_long = [part for part in p.parts if len(os.fsencode(part)) > _NAME_MAX]
    if too_long:
        raise ValueError(
            f"{name}: the name {too_long[0][:40]!r}... is {len(os.fsencode(too_long[0]))} bytes "
            f"long; file names take at most {_NAME_MAX}"
        )
    return p


def _looked_at(name: str, p, test) -> bool:
    """``test()`` (a path query), or a ValueError where the system refuses to look."""
    try:
        return bool(test())
    except OSError as exc:
        raise ValueError(f"{name}: cannot use {str(p)[:80]!r}: {exc.strerror}") from None


def _check_writable_dir(name: str, folder) -> None:
    """An existing directory that takes a file: the one sure test is to make one there (a
    read-only mount, /proc, a full inode table)."""
    if not _looked_at(name, folder, folder.is_dir):
        raise ValueError(f"{name}: the directory {str(folder)!r} does not exist")
    try:
        fd, probe = tempfile.mkstemp(prefix=".probe.", dir=folder)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise ValueError(
            f"{name}: cannot write in the directory {str(folder)!r}: {exc.strerror}"
        ) from None


def short_repr(value: object, limit: int = 80) -> str:
    """``repr(value)``, cut to ``limit`` characters for a message."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def dtype_name(dtype: np.dtype) -> str:
    """What an array of ``dtype`` holds, in words, for a message."""
    names = {"U": "text", "S": "bytes", "c": "complex", "b": "boolean", "O": "object"}
    return names.get(dtype.kind, str(dtype))


def check_keys(prefix: str, mapping: object, accepted: Iterable[object], noun: str = "key(s)"):
    """Refuse keys of ``mapping`` outside ``accepted`` with a ValueError that lists the
    unknown ones (any type: sorted by their text) and the accepted ones, in their order."""
    accepted = tuple(accepted)
    unknown = sorted((k for k in mapping if k not in accepted), key=str)  # type: ignore[union-attr]
    if unknown:
        raise ValueError(
            f"{prefix}unknown {noun} {', '.join(map(repr, unknown))}; accepted: "
            f"{', '.join(map(str, accepted))}"
        )


class UnknownArgumentError(TypeError, ValueError):
    """An unknown keyword argument: a ``TypeError`` worded as Python words its own (clients
    such as TorchRL retry without an argument on that message) that is also a
    ``ValueError``, as every other refused argument is."""


def check_points(
    name: str, value: object, what: str, shape: str, max_ndim: int | None = None
) -> np.ndarray:
    """A float array of 2-vectors over leading axes (at most ``max_ndim`` axes in all), every
    entry finite; ``what`` and ``shape`` describe what is accepted in the messages."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {what}, got {value!r}") from None
    if a.shape[-1:] != (2,) or (max_ndim is not None and a.ndim > max_ndim):
        raise ValueError(f"{name} must have shape {shape}, got shape {a.shape}")
    if not np.isfinite(a).all():
        bad = tuple(np.argwhere(~np.isfinite(a))[0].tolist())
        raise ValueError(f"{name} must be finite; entry {bad} is {a[bad]}")
    return a


def check_unknown(owner: str, given: Iterable[str], accepted: Iterable[str]) -> None:
    """Refuse keyword arguments outside ``accepted`` with ``UnknownArgumentError``, listing the
    accepted ones."""
    unknown = sorted(set(given) - set(accepted))
    if unknown:
        more = f" (and {', '.join(map(repr, unknown[1:]))})" if len(unknown) > 1 else ""
        raise UnknownArgumentError(
            f"{owner}() got an unexpected keyword argument {unknown[0]!r}{more}; "
            f"accepted: {', '.join(sorted(accepted))}"
        )


def _unit(unit: str) -> str:
    return f" ({unit})" if unit else ""
