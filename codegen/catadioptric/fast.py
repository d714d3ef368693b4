"""The generated functions with their batch forms in C: ``catadioptric.fast.lift`` is ``catadioptric.lift``
computed by ``cat_lift_batch``.

Every name of :mod:`catadioptric` is here, with the same signature, return values, ``ValueError`` messages
and bits (values, NaNs and masks). The six functions of points (``spherical_projection``,
``projection_jacobian``, ``lift`` and the three line images) are the compiled extension ``catadioptric._ext``,
which calls the library's ``cat_<name>_batch`` once per call on the points as float64 (no copy if they are a
C-contiguous float64 array already); the others are the numpy module's. The extension falls back to the numpy
function for anything but the common case (see ``codegen/emit_pyext.py``): that function's checks and
messages are the only ones.

The outputs of a call from 32768 points on come from a pool of the buffers of results already dropped (at
most 16 buffers and 256 MiB, the oldest released first), handed out again to a request of the same size:
fresh pages cost more than the batch function itself at 10^6 points, and a loop of calls that drops each
result reuses warm ones, as a C caller reuses its arrays. The arrays are ordinary owning numpy arrays;
``catadioptric._ext._pool(True)`` releases the pool.

Fallback: where the extension is not built (no C compiler at install: the install says so and goes on
without it) or was built from other sources than the ones beside it (an editable install whose C was
regenerated since: rebuild with ``make ext``), every function here is the numpy module's,
:data:`BACKEND` is ``"numpy"``, :data:`FALLBACK_REASON` says why, and importing this module warns once
(``RuntimeWarning``).

>>> from catadioptric import fast
>>> S, valid = fast.lift(0.8, 1.2, [[0.1, -0.3]])
>>> fast.BACKEND in ("c", "numpy")
True
"""

from __future__ import annotations

import hashlib
import warnings
from importlib import resources
from pathlib import Path
from types import ModuleType

from ._gen import catadioptric_np as _np

__all__ = list(_np.__all__)

#: the sources the extension is built from, in the order setup.py hashes them (its ``source_digest``)
SOURCES = ("catadioptric.h", "catadioptric.c", "catadioptric_py.c")

#: one sentence for the documentation on what happens without a compiler
FALLBACK = ("Without a C compiler at install, catadioptric.fast is the numpy module "
            "(catadioptric.fast.BACKEND == \"numpy\") and says so with a warning when imported.")


def source_digest(directory: Path | None = None) -> str:
    """SHA-256 over the name and bytes of each of :data:`SOURCES` in ``directory`` (default: the package's
    generated sources), as setup.py computes it and compiles it into the extension."""
    root = Path(str(resources.files(f"{__package__}._gen"))) if directory is None else directory
    h = hashlib.sha256()
    for name in SOURCES:
        h.update(name.encode() + b"\0" + (root / name).read_bytes() + b"\0")
    return h.hexdigest()


def load_extension(directory: Path | None = None) -> tuple[ModuleType | None, str | None]:
    """``(catadioptric._ext, None)`` if it is built and was built from the sources in ``directory``
    (default: the package's), else ``(None, why not)``."""
    try:
        from . import _ext
    except ImportError as exc:
        return None, f"the C extension catadioptric._ext is not built ({exc})"
    try:
        digest = source_digest(directory)
    except OSError as exc:
        return None, f"the sources of catadioptric._ext cannot be read to check its build ({exc})"
    if _ext.SOURCE_DIGEST != digest:
        return None, ("the C extension catadioptric._ext was built from other sources than the package "
                      "holds (stale): rebuild it (`make ext` in the repository, or reinstall)")
    return _ext, None


_ext, FALLBACK_REASON = load_extension()
#: ``"c"``: the functions of points are the extension's; ``"numpy"``: every function is the numpy module's
BACKEND = "numpy" if _ext is None else "c"
if _ext is None:
    warnings.warn(f"catadioptric.fast uses the numpy functions: {FALLBACK_REASON}", RuntimeWarning,
                  stacklevel=2)

for _name in __all__:
    globals()[_name] = getattr(_ext, _name, None) or getattr(_np, _name)
del _name
