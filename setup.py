"""The compiled part of the package: the extension catadioptric._ext (everything else is in pyproject.toml).

It is the generated C library (codegen/gen/catadioptric.c) behind the interface of the numpy module
(codegen/gen/catadioptric_py.c, printed by codegen/emit_pyext.py), built with the library's documented
flags and numpy's headers. It is optional: where it does not compile (no C compiler, e.g. ``CC=false``)
the build says so and installs the package without it, and ``catadioptric.fast`` uses the numpy
functions (``catadioptric.fast.BACKEND == "numpy"``, with a warning on import).

The module carries the SHA-256 of the three files it is built from (:func:`source_digest`, the same as
``catadioptric.fast.source_digest``): ``catadioptric.fast`` uses it only if the files beside it still have
that digest, so an editable install whose C was regenerated since its build is not used silently.
"""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

GEN = Path("codegen/gen")
#: the files the module is built from, in the order they are hashed
SOURCES = ("catadioptric.h", "catadioptric.c", "catadioptric_py.c")
#: the library's documented flags (catadioptric.h): vectorised loops, IEEE semantics, no contraction
FLAGS = ["-std=c99", "-O3", "-fno-math-errno", "-ffp-contract=off"]


def source_digest(directory: Path) -> str:
    """SHA-256 over the name and bytes of each file of :data:`SOURCES` in ``directory``."""
    h = hashlib.sha256()
    for name in SOURCES:
        h.update(name.encode() + b"\0" + (directory / name).read_bytes() + b"\0")
    return h.hexdigest()


class OptionalBuildExt(build_ext):
    """build_ext that says, in one line, that a failed compile leaves the numpy functions."""

    def build_extension(self, ext: Extension) -> None:
        import numpy

        ext.include_dirs.append(numpy.get_include())
        try:
            super().build_extension(ext)
        except Exception as exc:
            print(f"catadioptric: the C extension {ext.name} was not built ({exc}); catadioptric.fast "
                  "will use the numpy functions", file=sys.stderr)
            raise


setup(
    ext_modules=[
        Extension(
            "catadioptric._ext",
            sources=[str(GEN / "catadioptric_py.c"), str(GEN / "catadioptric.c")],
            include_dirs=[str(GEN)],
            depends=[str(GEN / "catadioptric.h")],
            define_macros=[("CAT_PY_SOURCE_DIGEST", f'"{source_digest(GEN)}"')],
            extra_compile_args=FLAGS,
            libraries=["m"],
            optional=True,
        )
    ],
    cmdclass={"build_ext": OptionalBuildExt},
)
