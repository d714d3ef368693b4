"""The batch fast forms of the line-image functions (line_image_conic, line_image_axes, line_image_foci).

Each is a branch-free form without scaling, taken where its guard keeps every intermediate normal (the notes
in codegen/functions/line_images.py); every other point goes to the careful form. The C batch, the scalar
C function and numpy take the fast form at the same points and give the same bits; the fast form agrees with
the careful form (numpy's ``_<name>_careful``, the operations of the C careful kernel) to a few ulp where
the problem is well conditioned, and on validity away from the degenerate sets (the parabola D = 0, a focus
at infinity N = 0). The generator refuses a wrong fast form of each.
"""

from __future__ import annotations

import dataclasses
import subprocess

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from points import directions

from codegen import cbuild, emit_c, generate
from codegen.functions import specs
from codegen.gen import catadioptric_np as cnp
from codegen.generate import GEN_DIR
from codegen.verify import RefusedError, verify

SPECS = {s.name: s for s in specs()}
NAMES = ("line_image_conic", "line_image_axes", "line_image_foci")
#: parameters on the fast forms' parameter guard (l = 0, l = 1, tiny and large l + m) and off it
LM_ON = ((0.5, 1.0), (0.8, -0.3), (1.0, 0.5), (0.0, 2.0), (0.6, 2.0**99), (0.0, 2.0**-99))
LM_OFF = ((2.0**-101, 1.0), (0.5, 2.0**101), (0.0, 2.0**-101))


@pytest.fixture(scope="module")
def clib(tmp_path_factory):
    """The committed C, compiled with the documented flags, loaded with cffi."""
    return cbuild.load(cbuild.compile_library(tmp_path_factory.mktemp("line_fast")))


def _ulp(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a - b| in ulp of the larger (subnormal spacing near 0), per point (the worst component)."""
    if not len(a):
        return np.zeros(0)
    a, b = a.reshape(len(a), -1), b.reshape(len(b), -1)
    with np.errstate(invalid="ignore"):  # 0/0 where both are 0: no error
        err = np.abs(a - b) / np.spacing(np.maximum(np.abs(a), np.abs(b)))
    return np.max(np.where(a == b, 0.0, err), axis=1)


def _all(name: str, l: float, m: float, pts: np.ndarray) -> tuple[list[np.ndarray], np.ndarray]:
    """numpy's outputs (rows of each output's width) and validity."""
    *vals, valid = getattr(cnp, name)(l, m, pts, return_masks=True)
    return [v.reshape(len(pts), -1) for v in vals], valid


def _fast_flags(name: str, l: float, m: float, pts: np.ndarray) -> np.ndarray:
    """Where numpy's fast form stands (its guard and validity conditions hold)."""
    spec = SPECS[name]
    outs = [np.empty((len(pts), o.width)) for o in spec.outputs]
    return np.asarray(getattr(cnp, f"_{name}_fast")(l, m, pts, *outs), dtype=bool)


def _careful(name: str, l: float, m: float, pts: np.ndarray) -> tuple[list[np.ndarray], np.ndarray]:
    *vals, valid = getattr(cnp, f"_{name}_careful")(l, m, pts)
    return [v.reshape(len(pts), -1) for v in vals], valid


def _same_everywhere(clib, name: str, l: float, m: float, pts: np.ndarray) -> None:
    """The C batch, the scalar C function and numpy: the same bits and flags at every point."""
    ffi, lib = clib
    spec = SPECS[name]
    status, batch = cbuild.call_batch(ffi, lib, spec, (l, m), pts)
    assert status == lib.CAT_OK
    vals, valid = _all(name, l, m, pts)
    assert np.array_equal(batch["valid"], valid), (name, l, m)
    for o, v in zip(spec.outputs, vals, strict=True):
        assert np.array_equal(batch[o.name].view(np.uint64), v.view(np.uint64)), (name, l, m, o.name)
    for i, pt in enumerate(pts):
        st_, one = cbuild.call_scalar(ffi, lib, spec, (l, m), pt)
        assert (st_ == lib.CAT_OK) == bool(valid[i]), (name, l, m, pt)
        for o, v in zip(spec.outputs, vals, strict=True):
            assert np.array_equal(np.array(one[o.name]).view(np.uint64), v[i].view(np.uint64)), (name, pt)


def _kappa(name: str, l: float, pts: np.ndarray) -> np.ndarray:
    """An estimate of the condition number of each point's outputs: how far it is from the function's
    degenerate set in relative terms, |n|^2/|D| (axes: D = 0, a parabola), |n|^2/|N| (foci: N = 0, a
    focus at infinity), (l^2 n_z^2 + (1 - l^2) n_i^2)/|l^2 n_z^2 - (1 - l^2) n_i^2| (the diagonal of C_n);
    both forms are backward stable, so they differ by a few ulp times this."""
    n = pts / np.max(np.abs(pts), axis=1, keepdims=True)
    xx, yy, zz = (n * n).T
    lp2 = (1 - l) * (1 + l)
    with np.errstate(divide="ignore", invalid="ignore"):
        if name == "line_image_axes":
            return 1 + (xx + yy + zz) / np.abs(l * l * zz - lp2 * (xx + yy))
        if name == "line_image_foci":
            return 1 + (xx + yy + zz) / np.abs(lp2 * (xx + yy) - l * l * zz)
        diag = [(l * l * zz + lp2 * t) / np.abs(l * l * zz - lp2 * t) for t in (xx, yy)]
        return 1 + np.nan_to_num(np.maximum(*diag), nan=0.0)


def _ill_conditioned(name: str, l: float, pts: np.ndarray) -> np.ndarray:
    """Points within 2^-20 (relative) of the function's degenerate set: there rounding may decide
    validity (the sign of D or N, or whether it vanishes)."""
    return _kappa(name, l, pts) > 2.0**20


def _guard_edges(rng: np.random.Generator, name: str, l: float) -> np.ndarray:
    """Normals on both sides of each bound of the guard of ``name``, and generic ones."""
    d = directions(rng, 12)
    pts = [d, d * 2.0**150]
    for e in (-200.5, -199.5, 199.5, 200.5):  # |n|^2 around 2^-400 and 2^400 (axes, foci)
        pts.append(d * 2.0**e)
    for e in (399.5, 400.5):  # |n|^2 around 2^800 (the conic)
        pts.append(d / np.max(np.abs(d), axis=1, keepdims=True) * 2.0**e)
    for e in (-400.5, -399.5, -200.5, -199.5):  # one or two small components: 2^-400 (conic, axes), rho^2
        for j in (0, 1, 2):
            p = d.copy()
            p[:, j] = np.sign(d[:, j]) * 2.0**e
            pts.append(p)
        p = d.copy()
        p[:, :2] = np.sign(d[:, :2]) * 2.0**e
        pts.append(p)
    for scale, e in ((2.0**-100, -600.0), (2.0**100, -450.0), (1.0, -1060.0)):  # far below the guard: the
        for j in (0, 1, 2):  # careful form; a guard that let them in would flush products to 0
            p = d * scale
            p[:, j] = np.sign(d[:, j]) * 2.0**e
            pts.append(p)
    for j in (0, 1, 2):  # an exact zero component
        p = d.copy()
        p[:, j] = 0.0
        pts.append(p)
    if 0 < l < 1:  # |D| (axes) and |N| (foci) around 2^-400: near the cones, at |n|^2 ~ 2^-300
        lp = np.sqrt((1 - l) * (1 + l))
        c, s = d[:, 0] / np.hypot(d[:, 0], d[:, 1]), d[:, 1] / np.hypot(d[:, 0], d[:, 1])
        for rho, z in ((l, lp), (lp, l)):
            for eps in (2.0**-99, 2.0**-101, 2.0**-60):
                pts.append(np.column_stack([rho * c, rho * s, z * (1 + eps) * np.sign(d[:, 2])]) * 2.0**-150)
    return np.concatenate(pts)


@pytest.mark.parametrize("name", NAMES)
def test_line_fast_form_guard_edges(clib, name):
    """Normals at the edges of the guard of each fast form, on both sides, parameters on and off the
    parameter guard: both forms occur, C batch = C scalar = numpy bit for bit, every value finite where
    valid, and the fast values within 8 + 4 kappa ulp of the careful form's (kappa: :func:`_kappa`)."""
    rng = np.random.default_rng(14)
    fast_seen = careful_seen = compared = 0
    for l, m in LM_ON + LM_OFF:
        pts = _guard_edges(rng, name, l)
        _same_everywhere(clib, name, l, m, pts)
        fast = _fast_flags(name, l, m, pts)
        if (l, m) in LM_OFF:
            fast[:] = False  # the public function takes the careful form for every point
        fast_seen += int(fast.sum())
        careful_seen += int((~fast).sum())
        vals, valid = _all(name, l, m, pts)
        ref, ref_valid = _careful(name, l, m, pts)
        assert np.all(valid[fast]), (name, l, m)  # the guard implies validity
        well = fast & ref_valid & ~_ill_conditioned(name, l, pts)
        for v, r in zip(vals, ref, strict=True):
            assert np.all(np.isfinite(v[valid]))
            err = _ulp(v[well], r[well]) / (8 + 4 * _kappa(name, l, pts[well]))
            assert np.all(err <= 1), (name, l, m, pts[well][np.argmax(err)], err.max())
        assert np.array_equal(valid[well], ref_valid[well])
        compared += int(well.sum())
    assert fast_seen > 300 and careful_seen > 300 and compared > 300, (fast_seen, careful_seen, compared)


#: at l = 1, points every fast form leaves to the careful one: zero, huge and tiny components (n_z^2 and
#: N underflow), and n_z = 0 (the conic: K_n; axes and foci: a parabola, D = N = 0 exactly)
CAREFUL = np.array([[0.0, 0.0, 0.0], [1e250, 1.0, 1.0], [1e-300, 2.0, 1e-300], [3.0, 4.0, 0.0]])


@pytest.mark.parametrize("name", NAMES)
def test_line_fast_batch_chunks_mix_fast_and_careful_points(clib, name):
    """Chunks (in C 32 points for the axes and foci, 256 for the conic) where some points fail the guard:
    at the first, a middle and the last position, counts around the chunk sizes; the batch agrees with the
    scalar function point by point, bit for bit (NaN where invalid), and with numpy."""
    ffi, lib = clib
    spec = SPECS[name]
    lm = (1.0, 0.5)
    assert not _fast_flags(name, *lm, CAREFUL[1:]).any()  # none of them takes the fast form
    rng = np.random.default_rng(15)
    for n in (1, 2, 31, 32, 33, 65, 255, 256, 257, 600):
        for where in sorted({0, n // 2, n - 1}):
            pts = rng.normal(size=(n, 3))
            pts[where] = CAREFUL[(n + where) % len(CAREFUL)]
            status, batch = cbuild.call_batch(ffi, lib, spec, lm, pts)
            assert status == lib.CAT_OK
            for i in sorted({0, where, n - 1}):
                st_, one = cbuild.call_scalar(ffi, lib, spec, lm, pts[i])
                assert bool(batch["valid"][i]) == (st_ == lib.CAT_OK), (name, n, where, i)
                for o in spec.outputs:
                    assert np.array_equal(batch[o.name][i], one[o.name], equal_nan=True), (name, n, i)
                    assert st_ == lib.CAT_OK or np.isnan(batch[o.name][i]).all()
            if pts.any(axis=1).all():  # numpy refuses a zero normal
                vals, valid = _all(name, *lm, pts)
                assert np.array_equal(batch["valid"], valid)
                for o, v in zip(spec.outputs, vals, strict=True):
                    assert np.array_equal(batch[o.name], v, equal_nan=True)
    _, batch = cbuild.call_batch(ffi, lib, spec, lm, CAREFUL)
    _, careful_valid = _careful(name, *lm, CAREFUL[1:])
    assert not batch["valid"][0] and np.array_equal(batch["valid"][1:], careful_valid)
    # the parabola has neither axes nor foci; the conic there is K_n (the image line and the line at infinity)
    assert bool(batch["valid"][3]) == (name == "line_image_conic")


_coord = st.floats(allow_nan=False, allow_infinity=False, width=64)


@pytest.mark.parametrize("name", NAMES)
@settings(max_examples=60, deadline=None, derandomize=True)  # the same examples in every CI run
@given(l_=st.sampled_from([0.0, 2.0**-101, 2.0**-99, 0.3, 0.8, 1 - 2.0**-40, 1.0]),
       m_=st.floats(-1e3, 1e3), pts=st.lists(st.tuples(_coord, _coord, _coord), min_size=1, max_size=30))
def test_line_fast_batch_agrees_with_the_careful_kernel(clib, name, l_, m_, pts):
    """Property over the whole double range: C batch = C scalar = numpy, bit for bit; where the fast
    form stands the careful form agrees on validity (away from the degenerate sets) and to 8 + 4 kappa ulp;
    the same points tiled over more than two chunks give the same bits."""
    if l_ + m_ == 0:
        return
    P = np.array(pts, dtype=float)
    P = P[np.any(P != 0, axis=1)]
    if not len(P):
        return
    _same_everywhere(clib, name, l_, m_, P)
    vals, valid = _all(name, l_, m_, P)
    ref, ref_valid = _careful(name, l_, m_, P)
    fast = _fast_flags(name, l_, m_, P) & np.array(valid)
    well = fast & ~_ill_conditioned(name, l_, P)
    assert np.array_equal(valid[well], ref_valid[well])
    for v, r in zip(vals, ref, strict=True):
        both = well & ref_valid
        assert np.all(_ulp(v[both], r[both]) <= 8 + 4 * _kappa(name, l_, P[both])), (name, l_, m_, P[both])
    ffi, lib = clib
    reps = -(-600 // len(P))
    _, tiled = cbuild.call_batch(ffi, lib, SPECS[name], (l_, m_), np.tile(P, (reps, 1)))
    _, once = cbuild.call_batch(ffi, lib, SPECS[name], (l_, m_), P)
    for k, v in once.items():
        assert np.array_equal(tiled[k], np.tile(v, (reps,) + (1,) * (v.ndim - 1)), equal_nan=True), k


def _with_fast(name: str, transform) -> object:
    """The real spec of ``name`` with its fast form's output ``which`` rewritten by ``transform``."""
    spec = SPECS[name]
    which = 1 if name == "line_image_axes" else 0
    outs = list(spec.fast.outputs)
    outs[which] = dataclasses.replace(outs[which], branches=transform(outs[which].branches))
    return dataclasses.replace(spec, fast=dataclasses.replace(spec.fast, outputs=tuple(outs)))


def test_generator_refuses_wrong_line_fast_forms():
    """A wrong fast form of each is refused before anything is printed:

    * the conic without the division by |n|^2 (right for a unit normal only: the fast forms are proved for
      n of any length);
    * the semi-axes a and b exchanged;
    * the foci with their n_z > 0 and n_z <= 0 forms exchanged (each right on the other side)."""

    def numerators(branches):
        (b,) = branches
        g = [loc.symbol for loc in SPECS["line_image_conic"].fast.locals if loc.symbol.name == "g"][0]
        values = {loc.symbol: loc.expr for loc in SPECS["line_image_conic"].fast.locals}
        return (dataclasses.replace(b, exprs=tuple(values[e] / g for e in b.exprs)),)

    def exchange(branches):
        (b,) = branches
        return (dataclasses.replace(b, exprs=b.exprs[::-1]),)

    def swap(branches):
        b1, b2 = branches
        return (dataclasses.replace(b1, exprs=b2.exprs), dataclasses.replace(b2, exprs=b1.exprs))

    for name, transform, label in (("line_image_conic", numerators, r"C, branch 1 \(otherwise\)"),
                                   ("line_image_axes", exchange, r"semi_axes, branch 1 \(otherwise\)"),
                                   ("line_image_foci", swap, r"F, branch 1 \(where n_z > 0\)")):
        verify(SPECS[name])  # the real one is proved
        with pytest.raises(RefusedError, match=rf"{name}: batch fast form: {label} is not proved"):
            verify(_with_fast(name, transform))


def test_conic_batch_stores_in_place_because_gcc_cannot_interleave_nine(tmp_path, monkeypatch):
    """line_image_conic's batch stores its 9 entries in place in one loop per chunk (emit_c._direct): with
    the pipelined loop of the other fast forms, gcc does not vectorise its output loop (a store group of 9
    components per point), which then runs scalar and slower. Checked on the pipelined form rendered for
    the conic: if gcc learns to vectorise it, the choice is to be measured again."""
    lowered = generate.lowered([SPECS["line_image_conic"]])
    assert emit_c._direct(lowered[0])
    assert "C_c[9 * i + 8] = C_8;" in (GEN_DIR / "catadioptric.c").read_text()  # the committed one: in place
    monkeypatch.setattr(emit_c, "_direct", lambda lw: False)
    pipelined = emit_c.source(lowered, "/* the conic's batch in the pipelined loop */")
    path = tmp_path / "pipelined.c"
    path.write_text(pipelined)
    lines = pipelined.splitlines()
    # the loop that writes a chunk's outputs (for outputs wider than 4 components it is its own loop,
    # emit_c._vertical; the vectorisation report names the line of its `for`)
    loop = next(i for i, ln in enumerate(lines)
                if ln.strip().startswith("for (i = 0; i < ") and "outputs of the last chunk" in lines[i + 1])
    loop += 1
    # the documented flags without the warnings (the pipelined form leaves the point pointer n_p unused here)
    flags = [f for f in cbuild.FLAGS if f not in ("-shared", "-fPIC", "-Werror")]
    done = subprocess.run(["gcc", *flags, "-fopt-info-vec-all", f"-I{GEN_DIR}", "-c", str(path), "-o",
                           str(tmp_path / "pipelined.o")], capture_output=True, text=True, check=True)
    at = [ln for ln in done.stderr.splitlines() if f"pipelined.c:{loop}:" in ln]
    assert any("couldn't vectorize loop" in ln for ln in at) and not any("loop vectorized" in ln for ln in at)
