"""The error policy, enforced at one boundary.

Every public function checks its arguments and raises ``InputError`` (a
``ValueError``) whose message names the argument, the allowed range and the
value received; the command line turns it into exit status 2 and one line on
stderr. Real numbers of any type numpy or Python knows (``np.float32(0.5)``,
``np.int64(2)``) are accepted, booleans and strings are not. A run that
diverges or leaves its model's validity is a result, never an exception.
"""
from __future__ import annotations

import difflib
import math
import numbers
import os

import numpy as np


#: a control gain's magnitude at most: beyond it the laws' products overflow
GAIN_MAGNITUDE = 1e9


class InputError(ValueError):
    """Bad input: the message names the argument, what is allowed and what came."""

    def __init__(self, name: str, message: str):
        super().__init__(f"{name}: {message}")
        self.name, self.message = name, message

    def __reduce__(self):  # survives a trip back from a worker process
        return type(self), (self.name, self.message)


class AccuracyWarning(UserWarning):
    """A model that cannot meet the suite's accuracy bar (e.g. the point-mass floor)."""


def show(value) -> str:
    """``repr(value)``, cut to 60 characters for a one-line message."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def real(name: str, value, *, lo: float | None = None, hi: float | None = None,
         lo_open: bool = False, hi_open: bool = False) -> float:
    """``value`` as a finite float within [lo, hi] (open ends where asked)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise InputError(name, f"must be a real number, got {show(value)}")
    x = as_float(name, value)
    if not math.isfinite(x):
        raise InputError(name, f"must be finite, got {x}")
    low_bad = lo is not None and (x <= lo if lo_open else x < lo)
    high_bad = hi is not None and (x >= hi if hi_open else x > hi)
    if low_bad or high_bad:
        left = "(" if lo_open else "["
        right = ")" if hi_open else "]"
        lo_text = "-inf" if lo is None else f"{lo:g}"
        hi_text = "inf" if hi is None else f"{hi:g}"
        raise InputError(name, f"must be in {left}{lo_text}, {hi_text}{right}, got {x:g}")
    return x


def as_float(name: str, value: numbers.Real) -> float:
    """A real number as a float; an integer beyond float range (``10**400``) is an
    error naming ``name``, not Python's ``OverflowError``."""
    try:
        return float(value)
    except OverflowError:
        raise InputError(name, f"must be finite, got an integer of {len(str(abs(int(value))))} "
                         f"digits (beyond float range, about 1.8e308)") from None


def integer(name: str, value, *, lo: int | None = None, hi: int | None = None) -> int:
    """``value`` as an int within [lo, hi]."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise InputError(name, f"must be an integer, got {show(value)}")
    n = int(value)
    if (lo is not None and n < lo) or (hi is not None and n > hi):
        bounds = (f"in [{lo}, {hi}]" if lo is not None and hi is not None
                  else f">= {lo}" if lo is not None else f"<= {hi}")
        raise InputError(name, f"must be an integer {bounds}, got {n}")
    return n


def choice(name: str, value, options) -> str:
    """``value`` if it is one of ``options``, else an error suggesting the closest."""
    options = list(options)
    if isinstance(value, str) and value in options:
        return value
    close = difflib.get_close_matches(str(value), options, n=1)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    raise InputError(name, f"must be one of {', '.join(options)}, got {show(value)}{hint}")


def vector(name: str, value, n: int, *, limit: float | None = None) -> np.ndarray:
    """``value`` as n finite floats (each of magnitude at most ``limit``)."""
    try:
        x = np.asarray(value, dtype=float)
    except OverflowError:
        raise InputError(name, f"must be finite, got an integer beyond float range in "
                         f"{show(value)}") from None
    except (TypeError, ValueError):
        raise InputError(name, f"must be {n} real numbers, got {show(value)}") from None
    if x.shape != (n,):
        raise InputError(name, f"must be {n} real numbers, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise InputError(name, f"must be finite, got {x.tolist()}")
    if limit is not None and np.any(np.abs(x) > limit):
        raise InputError(name, f"must have magnitudes at most {limit:g}, got {x.tolist()}")
    return x


def law(name: str, value, arguments: str = "t, q, qd"):
    """``value`` if it can be called as u(t, q, qd): a law that cannot be called is bad
    input, found before any run (one that fails or returns garbage mid-run is a diverged
    run, with its cause). A callable without a signature Python can read (some builtins)
    is found out when it is called."""
    import inspect

    if not callable(value):
        raise InputError(name, f"must be callable as u({arguments}), got {show(value)}")
    try:
        signature = inspect.signature(value)
    except (TypeError, ValueError):
        return value
    try:
        signature.bind(*arguments.split(", "))
    except TypeError as exc:
        raise InputError(name, f"must be callable as u({arguments}): {exc} for its "
                         f"signature {signature}") from None
    return value


def output_file(name: str, path, suffixes) -> str:
    """A path a file can be written to, with one of ``suffixes``: checked before any work."""
    path = os.fspath(path) if isinstance(path, (str, os.PathLike)) else None
    if not path:
        raise InputError(name, "must be a file path")
    if not any(path.lower().endswith(s) for s in suffixes):
        raise InputError(name, f"must end in {' or '.join(suffixes)}, got {path!r}")
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise InputError(name, f"folder {folder} does not exist")
    if not _writable(folder):
        raise InputError(name, f"folder {folder} is not writable")
    if os.path.isdir(path):
        raise InputError(name, f"{path} is a folder")
    return path


def output_dir(name: str, path) -> str:
    """A folder that exists or can be made, and can be written to: checked before any work."""
    path = os.fspath(path) if isinstance(path, (str, os.PathLike)) else None
    if not path:
        raise InputError(name, "must be a folder path")
    probe = os.path.abspath(path)
    while not os.path.exists(probe):
        probe = os.path.dirname(probe)
    if not os.path.isdir(probe):
        raise InputError(name, f"{probe} is not a folder")
    if not _writable(probe):
        raise InputError(name, f"{probe} is not writable")
    return path


def _writable(folder: str) -> bool:
    """Whether a file can be made in ``folder`` (tried: permissions alone lie for root
    and for /proc)."""
    import tempfile

    try:
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".morphval-probe-"):
            return True
    except OSError:
        return False


def jsonable(obj):
    """``obj`` with every non-finite float (NaN, inf) replaced by None: JSON has neither."""
    if isinstance(obj, dict):
        return {k: jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj
