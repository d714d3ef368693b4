"""Compile the generated C into a shared library, load it with cffi (ABI mode), call it from numpy.

cffi and numpy are imported only where needed (cffi is a test dependency).
"""

from __future__ import annotations

import subprocess
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .emit_c import BEGIN, END
from .generate import GEN_DIR
from .spec import FunctionSpec

#: The compiler flags the generated C must build with (warnings are errors).
FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O3", "-fno-math-errno",
         "-ffp-contract=off", "-shared", "-fPIC")


def compile_library(
    out_dir: Path, gen_dir: Path = GEN_DIR, cc: str = "gcc", extra: Sequence[str] = (),
    flags: Sequence[str] = FLAGS,
) -> Path:
    """Build ``gen_dir/catadioptric.c`` into ``out_dir/libcatadioptric.so`` (reused if already there).

    ``extra``: flags after ``flags`` (e.g. ``-march=native`` in the benchmark); ``flags``: instead of
    :data:`FLAGS` (the tests build other modes: ``-O0``, gcc's default language mode).
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    lib = out_dir / "libcatadioptric.so"
    src = gen_dir / "catadioptric.c"
    if lib.exists() and lib.stat().st_mtime >= src.stat().st_mtime:
        return lib
    cmd = [cc, *flags, *extra, f"-I{gen_dir}", "-o", str(lib), str(src), "-lm"]
    done = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{done.stdout}{done.stderr}")
    return lib


def declarations(header: str) -> str:
    """The part of ``catadioptric.h`` between the BEGIN/END DECLARATIONS markers (what cffi's cdef reads)."""
    start, stop = header.index(BEGIN) + len(BEGIN), header.index(END)
    return header[start:stop]


def load(lib: Path, gen_dir: Path = GEN_DIR) -> tuple[Any, Any]:
    """``(ffi, lib)`` for the compiled library, declared from the generated header (cffi ABI mode)."""
    import cffi

    ffi = cffi.FFI()
    ffi.cdef(declarations((gen_dir / "catadioptric.h").read_text()))
    return ffi, ffi.dlopen(str(lib))


def call_batch(
    ffi: Any, lib: Any, spec: FunctionSpec, params: Sequence[float], points: Any
) -> tuple[int, dict[str, Any]]:
    """Call ``cat_<name>_batch`` on an array of points; return its status and all outputs and masks."""
    import numpy as np

    assert spec.point is not None
    pts = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, len(spec.point.symbols))
    n = pts.shape[0]
    outs = {o.name: np.empty((n, o.width)) for o in spec.outputs}
    masks = {mk: np.zeros(n, dtype=np.uint8) for mk in spec.masks}
    args = [float(v) for v in params] + [n, ffi.from_buffer("double[]", pts)]
    args += [ffi.from_buffer("double[]", outs[o.name]) for o in spec.outputs]
    args += [ffi.from_buffer("unsigned char[]", masks[mk]) for mk in spec.masks]
    status = getattr(lib, f"cat_{spec.name}_batch")(*args)
    shape = np.shape(points)[:-1]
    result = {k: v.reshape(*shape, v.shape[-1]) for k, v in outs.items()}
    result |= {k: v.reshape(shape).astype(bool) for k, v in masks.items()}
    return status, result


def call_scalar(
    ffi: Any, lib: Any, spec: FunctionSpec, params: Sequence[float], point: Any = None
) -> tuple[int, dict[str, Any]]:
    """Call ``cat_<name>`` (one point, or none); return its status and outputs (and secondary flags)."""
    args: list[Any] = [float(v) for v in params]
    if spec.point is not None:
        args.append(ffi.new(f"double[{len(spec.point.symbols)}]", [float(v) for v in point]))
    outs = {o.name: ffi.new(f"double[{o.width}]") for o in spec.outputs}
    flags = {mk: ffi.new("unsigned char *") for mk in (spec.masks[1:] if spec.point is not None else ())}
    status = getattr(lib, f"cat_{spec.name}")(*args, *outs.values(), *flags.values())
    result: dict[str, Any] = {k: list(v) for k, v in outs.items()} | {k: bool(v[0]) for k, v in flags.items()}
    return status, result


def call_reduction(ffi: Any, lib: Any, spec: FunctionSpec, points: Any) -> tuple[int, dict[str, Any]]:
    """Call ``cat_<name>`` of a fit over a point set (``spec.reduction``); return its status and outputs."""
    import numpy as np

    assert spec.point is not None and spec.reduction is not None
    pts = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, len(spec.point.symbols))
    outs = {o.name: ffi.new(f"double[{o.width}]") for o in spec.outputs}
    status = getattr(lib, f"cat_{spec.name}")(pts.shape[0], ffi.from_buffer("double[]", pts), *outs.values())
    return status, {k: list(v) for k, v in outs.items()}
