"""A content-addressed on-disk cache of expensive results (the symbolic derivations).

``stored(name, key, compute)`` returns ``compute()``, or the result a previous call with
the same ``name`` and an equal ``key`` stored, in this process or any other. The entry's
address is the SHA-256 of

* ``name`` and the ``canonical`` text of ``key``: a deterministic writing of the input
  (sympy objects by ``srepr``, dataclasses field by field, classes and functions by
  their qualified names, their own attributes and their byte code, and the source of a
  module outside the package by its digest),
* the versions of Python and sympy, and
* the digest of every ``.py`` file of the package (``source_digest``),

so that any change to the input, to morphval's code or to sympy addresses another entry;
an old one is never read again. A key that cannot be written deterministically (an
object with nothing but its identity to go by) is not cached: ``compute()`` runs.

An entry is a pickle behind a header that holds its SHA-256 and the ``fingerprint`` of the
value stored; sympy expressions are pickled as class and arguments and rebuilt without
being evaluated again (``_rebuilt``: sympy's own pickles are, and -(a + b) can come back
as -a - b), and a value read back must have the stored fingerprint, so a hit is the
derived value, expression for expression. It is written to a temporary file in the cache
directory and renamed into place (``os.replace``, atomic on one file system), so a reader
sees a whole entry or none, whatever a writer's fate (``kill -9`` included). An entry that
cannot be read, is truncated, fails its checksum or its fingerprint or does not unpickle
is computed again and overwritten, silently; a directory that cannot be written
leaves the result uncached. While one process computes an entry it holds an advisory lock
(``fcntl.flock``, released by the kernel when the process dies) on it, and another that
asks for the same entry waits for the result rather than computing it too (up to
``WAIT`` seconds, then it computes).

Where: the directory ``MORPHVAL_CACHE`` names, else ``$XDG_CACHE_HOME/morphval`` (by
default ``~/.cache/morphval``); ``MORPHVAL_CACHE=off`` turns the cache off. Unpickling
runs code: the directory must be the user's own (as ``~/.cache`` is).
"""
from __future__ import annotations

import contextlib
import dataclasses
import functools
import hashlib
import io
import os
import pathlib
import pickle
import sys
import tempfile
import time
import types

#: the environment variable naming the directory (``off``: no cache)
ENVIRONMENT = "MORPHVAL_CACHE"
#: the entries' header: format name and version, then the payload's SHA-256
MAGIC = b"morphval-cache 2\n"
#: the longest wait, in seconds, for another process computing the same entry
WAIT = 1800.0
#: the package whose source is part of every key
PACKAGE = pathlib.Path(__file__).resolve().parent


class Unkeyable(TypeError):
    """A key with a part that cannot be written deterministically."""


def directory() -> pathlib.Path | None:
    """The cache directory (module docstring), None when the cache is off."""
    where = os.environ.get(ENVIRONMENT, "")
    if where.lower() == "off":
        return None
    if where:
        return pathlib.Path(where).expanduser()
    home = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return pathlib.Path(home) / "morphval"


@functools.lru_cache(maxsize=None)
def file_digest(path: str) -> str:
    """SHA-256 of a file's bytes."""
    return hashlib.sha256(pathlib.Path(path).read_bytes()).hexdigest()


@functools.lru_cache(maxsize=None)
def source_digest(root: pathlib.Path) -> str:
    """SHA-256 of every ``.py`` file under ``root`` (its path and bytes, in sorted order)."""
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        h.update(path.relative_to(root).as_posix().encode() + b"\0")
        h.update(path.read_bytes() + b"\0")
    return h.hexdigest()


def versions() -> str:
    """The versions a stored result depends on beyond its key: Python, sympy, the package."""
    import sympy

    return f"python {sys.version_info[0]}.{sys.version_info[1]} sympy {sympy.__version__} " \
           f"source {source_digest(PACKAGE)}"


# ---- the key -------------------------------------------------------------------
def canonical(x) -> str:
    """A deterministic text of ``x`` that two equal inputs share, in any process
    (module docstring); ``Unkeyable`` for a part with nothing but its identity."""
    return _canonical(x, set(), False)


def fingerprint(x) -> str:
    """SHA-256 of ``canonical`` with every object's whole state (a dataclass's cached
    properties too): what a value read back must match to be the value stored."""
    return hashlib.sha256(_canonical(x, set(), True).encode()).hexdigest()


def _canonical(x, seen: set, state: bool) -> str:
    if x is None or isinstance(x, (bool, int, float, complex, str, bytes)):
        return f"{type(x).__name__}:{x!r}"
    if type(x).__module__.split(".")[0] == "sympy":
        import sympy as sp

        return f"sympy:{sp.srepr(x)}"
    if id(x) in seen:  # a cycle (a class naming itself): its name is enough
        return f"cycle:{_name(x)}"
    seen = seen | {id(x)}
    c = functools.partial(_canonical, seen=seen, state=state)
    if isinstance(x, (tuple, list)):
        return f"{type(x).__name__}({', '.join(map(c, x))})"
    if isinstance(x, (set, frozenset)):
        return f"{type(x).__name__}({', '.join(sorted(map(c, x)))})"
    if isinstance(x, dict):
        return f"dict({', '.join(sorted(f'{c(k)}: {c(v)}' for k, v in x.items()))})"
    if isinstance(x, type):
        return _class(x, c)
    if isinstance(x, (staticmethod, classmethod)):
        return f"{type(x).__name__}({c(x.__func__)})"
    if isinstance(x, property):
        return f"property({c(x.fget)}, {c(x.fset)}, {c(x.fdel)})"
    if isinstance(x, functools.cached_property):
        return f"cached_property({c(x.func)})"
    if isinstance(x, functools.partial):
        return f"partial({c(x.func)}, {c(x.args)}, {c(x.keywords)})"
    if hasattr(x, "__wrapped__") and callable(x):  # functools.lru_cache, wraps
        return f"wrapped({c(x.__wrapped__)})"
    if isinstance(x, types.FunctionType):
        return _function(x, c)
    if isinstance(x, types.BuiltinFunctionType):
        return f"builtin {_name(x)}"
    if isinstance(x, types.CodeType):
        return f"code({x.co_code.hex()}, {c(x.co_consts)}, {c(x.co_names)})"
    if isinstance(x, types.SimpleNamespace):
        return f"namespace({c(vars(x))})"
    if state and hasattr(x, "__dict__") and not callable(x):
        return f"{_name(type(x))}({c(vars(x))})"
    if dataclasses.is_dataclass(x):
        fields = {f.name: getattr(x, f.name) for f in dataclasses.fields(x)}
        return f"{_name(type(x))}({c(fields)})"
    raise Unkeyable(f"{type(x).__qualname__} has no deterministic text")


def _name(x) -> str:
    return f"{getattr(x, '__module__', '?')}:{getattr(x, '__qualname__', type(x).__qualname__)}"


def _outside(module: str) -> str:
    """The digest of ``module``'s source file where it lies outside the package (a user's
    file: its code is part of the key), '' inside it (``source_digest`` holds it)."""
    m = sys.modules.get(module)
    path = getattr(m, "__file__", None)
    if path is None or pathlib.Path(path).resolve().is_relative_to(PACKAGE):
        return ""
    return file_digest(path)


def _class(cls: type, c) -> str:
    """A class: its name, its bases' names, the source of a module outside the package,
    and its own attributes (a class made at run time, as ``mechanism.system.described``
    makes them, is told by these alone)."""
    if cls.__module__ in ("builtins", "abc", "typing"):
        return f"class:{cls.__qualname__}"
    own = {k: v for k, v in vars(cls).items() if not (k.startswith("__") and k.endswith("__"))}
    bases = [(_name(b), _outside(b.__module__)) for b in cls.__bases__]
    return f"class {_name(cls)}({c(bases)}, {_outside(cls.__module__)!r}, {c(own)})"


def _function(f: types.FunctionType, c) -> str:
    cells = tuple(cell.cell_contents for cell in f.__closure__ or ())
    return (f"function {_name(f)}({c(f.__code__)}, {c(f.__defaults__)}, "
            f"{c(f.__kwdefaults__)}, {c(cells)}, {_outside(f.__module__)!r})")


def address(name: str, key) -> str:
    """The entry's file name: ``name`` and the SHA-256 of everything it depends on."""
    text = f"{name}\n{canonical(key)}\n{versions()}"
    return f"{name}-{hashlib.sha256(text.encode()).hexdigest()[:40]}.pickle"


# ---- the entries ----------------------------------------------------------------
_MISSING = object()


def _rebuilt(cls, args):
    """The sympy expression ``cls(*args)`` exactly as it was: not evaluated again (which
    could write -(a + b) as -a - b), nor taken from sympy's cache of evaluated ones."""
    from sympy.core.operations import AssocOp

    if issubclass(cls, AssocOp):
        return cls._from_args(args)
    try:
        return cls(*args, evaluate=False)
    except TypeError:
        return cls(*args)


class _Pickler(pickle.Pickler):
    """Pickles a sympy expression as its class and arguments, to be ``_rebuilt`` (sympy's
    own pickles are evaluated again when read)."""

    def reducer_override(self, obj):
        if "sympy" in sys.modules and type(obj).__module__.split(".")[0] == "sympy":
            from sympy import Basic
            from sympy.matrices import MatrixBase

            if isinstance(obj, Basic) and obj.args and not isinstance(obj, MatrixBase):
                return _rebuilt, (type(obj), obj.args)
        return NotImplemented


def _dumps(value) -> bytes:
    buffer = io.BytesIO()
    _Pickler(buffer, protocol=pickle.HIGHEST_PROTOCOL).dump(value)
    return buffer.getvalue()


def _read(path: pathlib.Path):
    """The stored value, or ``_MISSING`` where the entry is absent, unreadable, or not
    read back as the value stored (its ``fingerprint``)."""
    try:
        data = path.read_bytes()
        n = len(MAGIC)
        head, digest, print_, payload = data[:n], data[n:n + 32], data[n + 32:n + 96], data[n + 96:]
        if head != MAGIC or hashlib.sha256(print_ + payload).digest() != digest:
            return _MISSING
        value = pickle.loads(payload)
        return value if fingerprint(value).encode() == print_ else _MISSING
    except Exception:  # absent, truncated, corrupt, or of classes since renamed
        return _MISSING


def _write(path: pathlib.Path, value) -> None:
    """Store ``value`` at ``path`` atomically; nothing where it cannot be (module docstring)."""
    tmp = None
    try:
        payload = fingerprint(value).encode() + _dumps(value)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        with os.fdopen(fd, "wb") as f:
            f.write(MAGIC + hashlib.sha256(payload).digest() + payload)
        os.replace(tmp, path)
        tmp = None
    except Exception:  # unpicklable, read-only, full disk: the result stays uncached
        pass
    finally:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)


@contextlib.contextmanager
def _locked(path: pathlib.Path):
    """Hold the entry's advisory lock (module docstring); without one where the platform
    or the directory has none, or after ``WAIT`` seconds."""
    try:
        import fcntl

        f = open(path.with_name(path.name + ".lock"), "a+b")
    except (ImportError, OSError):
        yield
        return
    with f:
        deadline = time.monotonic() + WAIT
        while True:
            try:
                fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except OSError:
                if time.monotonic() > deadline:
                    break
                time.sleep(0.05)
        try:
            yield
        finally:
            with contextlib.suppress(OSError):
                fcntl.flock(f, fcntl.LOCK_UN)


def stored(name: str, key, compute):
    """``compute()``, or the result stored under ``name`` and ``key`` (module docstring)."""
    where = directory()
    if where is None:
        return compute()
    try:
        path = where / address(name, key)
    except Unkeyable:
        return compute()
    value = _read(path)
    if value is not _MISSING:
        return value
    with contextlib.suppress(OSError):
        where.mkdir(parents=True, exist_ok=True)
    with _locked(path):
        value = _read(path)  # another process may have stored it while this one waited
        if value is _MISSING:
            value = compute()
            _write(path, value)
    return value


__all__ = ["ENVIRONMENT", "Unkeyable", "address", "canonical", "directory", "source_digest",
           "stored"]
