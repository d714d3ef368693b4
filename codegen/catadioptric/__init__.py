"""catadioptric: the closed forms of Geyer & Daniilidis, "Catadioptric Projective Geometry" (IJCV 2001),
generated from machine-checked derivations.

The functions are the generated numpy module (``codegen/gen/catadioptric_np.py`` in the repository),
each proved equal to a certified derivation before it was emitted; its docstring names the claims. This
package needs numpy only. The C99 library with the same functions ships beside it:
:func:`c_sources` returns the header and the source. :mod:`catadioptric.fast` has the same functions with
the batch ones computed by that C (compiled at install; the numpy functions, with a warning, where no
compiler was present).

>>> import catadioptric
>>> l, m = catadioptric.sphere_parameters(1.2, 0.5)   # a hyperbolic mirror
>>> q, q_antipodal, valid = catadioptric.spherical_projection(l, m, [[0.3, -0.2, 0.9]])
>>> bool(valid[0])
True

The verification toolchain (the proofs, the errata report, ``catadioptric-proofs check``) is the extra
``pip install 'catadioptric-proofs[verify]'``; it lives in :mod:`catadioptric.proofs`.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from ._gen import catadioptric_np as _np
from ._gen.catadioptric_np import *  # noqa: F403 - the generated functions are the API

__all__ = list(_np.__all__)
__version__ = "0.2.0"


def c_sources() -> tuple[Path, Path]:
    """The generated C99 library shipped with the package: ``(catadioptric.h, catadioptric.c)``.

    Build it into your program (``gcc -std=c99 -O3 -fno-math-errno -I<dir of the header> ... -lm``);
    the header documents every function, its claims and its status codes.
    """
    root = Path(str(resources.files(f"{__name__}._gen")))
    return root / "catadioptric.h", root / "catadioptric.c"
