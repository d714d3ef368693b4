"""A persistent cache of derived quantities (and of the LaTeX parser's tables), for ``check`` only.

Deriving a quantity can take seconds (Lemma 2's Step 3 solves a linear system in l, m from the
cross-ratio minors); a ``check`` in a new process should not pay for it each time. The cache stores
each derived value as ``sympy.srepr`` text, keyed by a digest of every source file of ``proofs/`` and
the sympy version, so a changed derivation or sympy can never be served a stale value. The full
verification never reads it (``make verify`` derives everything afresh); ``check --no-cache`` neither.

During ``make verify`` (and only then) the worker processes leave each other the quantities they
derive, in a directory of that run alone (:data:`SHARED`, :func:`share`), removed when the run ends.

It also keeps objects that are slow to build and not mathematics, such as the tables of sympy's LaTeX
grammar (:func:`load_object`), pickled under a key that names everything they are built from.

Where: ``$CATADIOPTRIC_CACHE`` if set, else ``$XDG_CACHE_HOME/catadioptric-proofs`` (``~/.cache/...``).
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import io
import os
import pickle
import types
from collections.abc import Callable
from pathlib import Path
from typing import Any

import sympy as sp

#: off unless a command turns it on (the CLI's check does)
ENABLED = False

_PROOFS = Path(__file__).resolve().parents[1]


@functools.cache
def source_digest() -> str:
    """SHA-256 over every .py and .toml file of proofs/ (path and content) and the sympy version."""
    h = hashlib.sha256(sp.__version__.encode())
    for f in sorted(_PROOFS.rglob("*")):
        if f.suffix in (".py", ".toml") and "__pycache__" not in f.parts:
            h.update(str(f.relative_to(_PROOFS)).encode())
            h.update(f.read_bytes())
    return h.hexdigest()[:32]


def directory() -> Path:
    root = os.environ.get("CATADIOPTRIC_CACHE")
    if root:
        return Path(root) / source_digest()
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "catadioptric-proofs" / source_digest()


def _encode(v: Any) -> str:
    if isinstance(v, tuple):
        return "(" + ", ".join(_encode(e) for e in v) + ",)"
    return sp.srepr(v)


def _decode(text: str) -> Any:
    namespace: dict[str, Any] = {k: getattr(sp, k) for k in dir(sp) if not k.startswith("_")}
    return eval(text, {"__builtins__": {}}, namespace)  # noqa: S307 - our own srepr output


def load(name: str, where: Path | None = None) -> Any | None:
    """The cached value of quantity ``name`` (in ``where``, default :func:`directory`), or None."""
    path = (where or directory()) / f"{name}.srepr"
    try:
        text = path.read_text()
    except OSError:
        return None
    try:
        return _decode(text)
    except Exception:  # a damaged cache entry is derived again, never trusted
        return None


def store(name: str, value: Any, where: Path | None = None) -> None:
    """Write the value of ``name`` (best effort: a read-only cache directory is not an error)."""
    _write(where or directory(), name, _encode(value))


def _write(d: Path, name: str, text: str) -> None:
    try:
        d.mkdir(parents=True, exist_ok=True)
        tmp = d / f".{name}.{os.getpid()}.tmp"
        tmp.write_text(text)
        tmp.replace(d / f"{name}.srepr")  # atomic: a reader sees all of it or nothing
    except OSError:
        pass


# -- the values one verification run shares between its worker processes ----------------------------

#: the directory where the worker processes of one verification run (proofs.errata.pool) leave the
#: quantities they derive for each other; made empty for the run and removed when it ends, so nothing
#: is kept from one run to the next. None: not in such a run.
SHARED: Path | None = None


def share(name: str, value: Any) -> None:
    """Leave the value of ``name`` for the other workers of this run, if its text reads back as exactly
    the same expression (``srepr`` of the read value equal to the text): a worker that reads it then
    decides on the very expression it would have derived. A value that does not is not shared."""
    if SHARED is None:
        return
    try:
        text = _encode(value)
        if _encode(_decode(text)) != text:
            return
    except Exception:  # noqa: BLE001 - a value sympy cannot write or read back is derived by each worker
        return
    _write(SHARED, name, text)


class _Pickler(pickle.Pickler):
    """Modules (e.g. the ``re`` a lexer keeps) are written by name and imported again on load."""

    def persistent_id(self, obj: Any) -> Any:
        return ("module", obj.__name__) if isinstance(obj, types.ModuleType) else None


class _Unpickler(pickle.Unpickler):
    def persistent_load(self, pid: Any) -> Any:
        kind, name = pid
        if kind != "module":
            raise pickle.UnpicklingError(f"unknown persistent id {pid!r}")
        return importlib.import_module(name)


def load_object(key: str, build: Callable[[], Any]) -> Any:
    """The object stored under ``key``, else ``build()`` (stored when the cache is on).

    ``key`` must name everything the object is built from (versions, a digest of its inputs); the
    directory adds the sources and sympy's version. Off (``ENABLED`` false): ``build()``, nothing read or
    written. A damaged entry is built again, never trusted.
    """
    if not ENABLED:
        return build()
    path = directory() / f"{key}.pickle"
    try:
        with path.open("rb") as f:
            return _Unpickler(f).load()
    except Exception:  # missing, damaged or from an incompatible library: build it
        pass
    obj = build()
    try:
        buf = io.BytesIO()
        _Pickler(buf, protocol=pickle.HIGHEST_PROTOCOL).dump(obj)
        d = directory()
        d.mkdir(parents=True, exist_ok=True)
        tmp = d / f".{key}.{os.getpid()}.tmp"
        tmp.write_bytes(buf.getvalue())
        tmp.replace(path)
    except (OSError, pickle.PicklingError, TypeError, AttributeError):
        pass  # best effort, as store()
    return obj
