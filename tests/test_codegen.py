"""The code generator: no drift, refusal of unproved formulas, the C builds and agrees with numpy."""

from __future__ import annotations

import math
import platform
import re
import shutil
import subprocess
from pathlib import Path

import mpmath
import numpy as np
import pytest
import sympy as sp
from hypothesis import example, given, settings
from hypothesis import strategies as st
from points import circle, cube, decades, directions, signs

import codegen.__main__ as cli
import codegen.generate as generate
from codegen import cbuild, emit_c, emit_numpy
from codegen.docs import document
from codegen.functions import specs
from codegen.functions.parameters import EPS_PARAM, P_PARAM, eps
from codegen.gen import catadioptric_np as cnp
from codegen.generate import COMMAND, FILES, GEN_DIR, drift, render, write
from codegen.spec import Branch, FunctionSpec, Output, Proof, cited
from codegen.verify import Evidence, RefusedError, verify
from proofs.kernel import symbols as S
from proofs.kernel.engine import decide
from proofs.kernel.registry import CLAIMS, Claim
from proofs.paper.sec3_theorem1_projective_equivalence import DOMAIN, sphere_parameters

SPECS = {s.name: s for s in specs()}


@pytest.fixture(scope="module")
def rendered() -> dict[str, str]:
    """The generated files, regenerated now (every claim run, every branch proved)."""
    return render()


@pytest.fixture(scope="session")
def clib(tmp_path_factory):
    """The committed C, compiled once per session with the strict flags, loaded with cffi (ABI mode)."""
    lib = cbuild.compile_library(tmp_path_factory.getbasetemp() / "catadioptric_c")
    return cbuild.load(lib)


# -- drift, markers, completeness ----------------------------------------------------------------------------


def test_no_drift(rendered, tmp_path):
    write(tmp_path, rendered)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(FILES)
    committed = sorted(p.name for p in GEN_DIR.iterdir() if p.is_file())
    assert committed == sorted(FILES), f"codegen/gen/ holds {committed}; run `{COMMAND}`"
    for name in FILES:
        fresh, committed_bytes = (tmp_path / name).read_bytes(), (GEN_DIR / name).read_bytes()
        assert fresh == committed_bytes, f"{name} drifted: run `{COMMAND}`"


def test_committed_files_are_complete():
    header = (GEN_DIR / "catadioptric.h").read_text()
    source = (GEN_DIR / "catadioptric.c").read_text()
    module = (GEN_DIR / "catadioptric_np.py").read_text()
    batched = [s for s in SPECS.values() if s.point is not None and s.reduction is None]
    expected = sorted([f"cat_{s.name}" for s in SPECS.values()] + [f"cat_{s.name}_batch" for s in batched])
    assert sorted(re.findall(r"^int (cat_\w+)\(.*\);$", header, re.M)) == expected
    assert sorted(re.findall(r"^(?:CAT_TARGET_CLONES )?int (cat_\w+)\(.*\)$", source, re.M)) == expected
    assert sorted(re.findall(r"^def ([a-z]\w*)\(", module, re.M)) == sorted(SPECS)
    assert header.rstrip().endswith("#endif /* CATADIOPTRIC_H */")
    assert source.count("{") == source.count("}")
    compile(module, "catadioptric_np.py", "exec")


def test_first_line_marks_generated():
    for name in FILES:
        first = (GEN_DIR / name).read_text().splitlines()[0]
        assert "GENERATED" in first and COMMAND in first and "DO NOT EDIT" in first, (name, first)


def test_doc_comments_name_their_claims():
    header = (GEN_DIR / "catadioptric.h").read_text()
    for s in SPECS.values():
        doc = header[: header.index(f"int cat_{s.name}(")].rsplit("/*", 1)[1]
        pydoc = getattr(cnp, s.name).__doc__
        for cid in s.claims:
            assert cid in doc and cid in pydoc, (s.name, cid)
        assert "proofs.kernel.engine.decide" in doc and "proofs.kernel.engine.decide" in pydoc


def test_doc_comments_cite_sources_that_exist():
    """Every ``proofs.<module>[.<name>]`` the generated documentation cites is a module of proofs/ (and an
    attribute of it): the citations are taken from the imported functions, so they cannot go stale."""
    paths = set()
    for name in ("catadioptric.h", "catadioptric_np.py"):
        paths |= set(re.findall(r"\bproofs(?:\.\w+)+", (GEN_DIR / name).read_text()))
    assert {"proofs.kernel.engine.decide", "proofs.paper.sec3p2_line_images.conic"} <= paths
    for path in sorted(paths):
        _resolve(path)


def _resolve(path: str) -> object:
    """The object a dotted path of proofs/ names: its longest importable prefix (a module below proofs),
    then attributes; AttributeError or AssertionError if there is none."""
    import importlib

    parts = path.split(".")
    for k in range(len(parts), 1, -1):
        try:
            obj = importlib.import_module(".".join(parts[:k]))
        except ModuleNotFoundError:
            continue
        for attr in parts[k:]:
            obj = getattr(obj, attr)
        return obj
    raise AssertionError(f"{path} names no module of proofs/")


def test_cited_names_the_defining_module():
    from proofs.paper.sec3p2_line_images import conic
    from proofs.paper.sec5_calibration import eq4_moment_solution

    assert cited(decide) == "proofs.kernel.engine.decide"
    assert cited(eq4_moment_solution) == "proofs.paper.sec5_calibration.eq4_moment_solution"
    assert cited(conic) == "proofs.paper.sec3p2_line_images.conic"  # a registered quantity (a wrapper)
    with pytest.raises(ValueError, match="no module-level name"):
        cited(lambda: 0)


def _squeezed(lines: list[str]) -> str:
    """Printed documentation without its layout: comment markers, escapes, whitespace and case removed."""
    text = "".join(ln.strip().removeprefix("/*").removeprefix("*/").removeprefix("*") for ln in lines)
    return re.sub(r"\s+", "", text.replace('"""', "").replace("\\\\", "\\")).lower()


@pytest.mark.parametrize("name", list(SPECS))
def test_one_documentation_model(name):
    """The C comment and the numpy docstring print the same FunctionDoc: everything it holds appears in
    both (checked on stand-in evidence: no verification needed)."""
    spec = SPECS[name]
    ev = Evidence(claims=[(cid, f"where {cid} is stated") for cid in spec.claims],
                  proofs=[f"proof {i} of {name}" for i in range(3)])
    doc = document(spec, ev)
    printed = {"C": _squeezed(emit_c.doc_comment(doc)), "numpy": _squeezed(emit_numpy.docstring(doc, "    "))}
    said = [doc.summary, doc.description, doc.decided_by, *doc.proofs, *doc.numerics, *doc.checks,
            *(c.id for c in doc.claims), *(a.doc for a in doc.params), *(o.doc for o in doc.outputs)]
    if doc.fit is None:
        said += [c.where for c in doc.claims]
    if doc.point is not None:
        said.append(doc.point.doc if doc.fit is None else doc.point.name)
    for lang, text in printed.items():
        for item in said:
            assert _squeezed([item]) in text, (lang, item)


def test_cli_check_and_update(rendered, tmp_path, monkeypatch, capsys):
    gen = tmp_path / "gen"
    shutil.copytree(GEN_DIR, gen, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(cli, "GEN_DIR", gen)
    monkeypatch.setattr(cli, "render", lambda: rendered)
    monkeypatch.setattr(generate, "render", lambda: rendered)
    assert cli.main([]) == 0
    capsys.readouterr()
    (gen / "catadioptric.c").write_text((gen / "catadioptric.c").read_text().replace("hypot", "hypotf", 1))
    assert cli.main([]) == 1
    out = capsys.readouterr().out
    assert out.startswith("--- committed/catadioptric.c") and "+++ regenerated/catadioptric.c" in out
    assert cli.main(["--update"]) == 0
    assert drift(gen, rendered) == ""


# -- refusal ----------------------------------------------------------------------------------------------

WRONG_L = 2 * eps / (1 - eps**2)  # the paper's l with a sign error


def _spec_l(formula: sp.Expr, claims: tuple[str, ...] = ("theorem1.hyperbolic.equivalence",)) -> FunctionSpec:
    source = sphere_parameters("hyperbolic")[0]
    proof = Proof("theorem1.hyperbolic.l", (source,), DOMAIN["hyperbolic"])
    out = Output("l", "height of the projection centre", (Branch(sp.true, (formula,), (proof,)),))
    return FunctionSpec("wrong_l", "l", "a fake spec", claims, (EPS_PARAM, P_PARAM), (), (out,))


def test_wrong_formula_fails_in_the_engine():
    derived = sphere_parameters("hyperbolic")[0]
    v = decide("equal", derived, WRONG_L.subs(eps, S.eps), DOMAIN["hyperbolic"])
    assert v.verdict == "fails" and v.certificate.kind == "counterexample"


def test_generator_refuses_wrong_formula(tmp_path):
    with pytest.raises(RefusedError, match=r"wrong_l: l, branch 1 .* not proved .*: fails \(at the"):
        verify(_spec_l(WRONG_L))
    with pytest.raises(RefusedError):
        write(tmp_path, render([_spec_l(WRONG_L)]))
    assert not list(tmp_path.iterdir())
    verify(_spec_l(2 * eps / (1 + eps**2)))  # the right formula is accepted


def test_generator_refuses_failing_or_unknown_claim(monkeypatch):
    wrong = Claim("test.wrong_l", "test", "a wrong l", "equal", DOMAIN["hyperbolic"],
                  lambda: sphere_parameters("hyperbolic")[0], lambda: WRONG_L.subs(eps, S.eps))
    monkeypatch.setitem(CLAIMS, wrong.id, wrong)
    with pytest.raises(RefusedError, match="claim test.wrong_l is fails"):
        verify(_spec_l(2 * eps / (1 + eps**2), claims=(wrong.id,)))
    with pytest.raises(RefusedError, match="unknown claim"):
        verify(_spec_l(2 * eps / (1 + eps**2), claims=("no.such.claim",)))


def test_generator_refuses_a_proof_pinned_outside_its_branch():
    # l = 1 is right at the parabolic limit eps = 1 only: a proof there cannot cover a branch used for all eps
    pinned = Proof("theorem1.parabolic.l", (sphere_parameters("parabolic")[0],), DOMAIN["parabolic"],
                   at=((S.eps, 1),))
    spec = _spec_l(sp.S.One)
    only_at_1 = Output("l", "pinned", (Branch(sp.true, (sp.S.One,), (pinned,)),))
    with pytest.raises(RefusedError, match="pin symbols its condition does not fix"):
        verify(FunctionSpec(spec.name, spec.summary, spec.doc, spec.claims, spec.params, (), (only_at_1,)))
    general = Branch(sp.true, (2 * eps / (1 + eps**2),), spec.outputs[0].branches[0].proofs)
    guarded = Output("l", "pinned", (Branch(sp.Eq(eps, 1), (sp.S.One,), (pinned,)), general))
    verify(FunctionSpec(spec.name, spec.summary, spec.doc, spec.claims, spec.params, (), (guarded,)))


def _with_fast_outputs(transform, name: str = "spherical_projection"):
    """The real spec of ``name`` with its fast form's first output rewritten by ``transform``."""
    import dataclasses

    spec = SPECS[name]
    fast = spec.fast
    q_out = fast.outputs[0]
    fast2 = dataclasses.replace(fast, outputs=(dataclasses.replace(q_out, branches=transform(q_out.branches)),
                                               *fast.outputs[1:]))
    return dataclasses.replace(spec, fast=fast2)


def test_generator_refuses_a_wrong_fast_form():
    import dataclasses

    def swap(branches):  # the z > 0 and z <= 0 forms exchanged (each is right on the other side)
        b1, b2 = branches
        return (dataclasses.replace(b1, exprs=b2.exprs), dataclasses.replace(b2, exprs=b1.exprs))

    with pytest.raises(RefusedError, match=r"batch fast form: q, branch 1 \(where z > 0\) is not proved"):
        verify(_with_fast_outputs(swap))
    # the lift: the '+' root's sign (x T) where k < 0 and the '-' root's (-x T) where k > 0
    with pytest.raises(RefusedError, match=r"batch fast form: S, branch 1 \(where k > 0\) is not proved"):
        verify(_with_fast_outputs(swap, "lift"))
    # the Jacobian: the forms of E = 1/(l r - z) and r - l z for z > 0 and z <= 0 exchanged
    with pytest.raises(RefusedError, match=r"batch fast form: J_X, branch 1 \(where z > 0\) is not proved"):
        verify(_with_fast_outputs(swap, "projection_jacobian"))


def test_generator_refuses_an_unjustified_pin_in_the_fast_form():
    import dataclasses

    def pin_everywhere(branches):  # |z| -> z also in the branch used where z <= 0
        b1, b2 = branches
        return (b1, dataclasses.replace(b2, proofs=b1.proofs))

    with pytest.raises(RefusedError, match="pin symbols its condition does not fix"):
        verify(_with_fast_outputs(pin_everywhere))


def test_fast_form_needs_a_flag_per_point():
    """The emitters use the flags the fast form computes as the per-point mask array itself: a flag that
    reads no point coordinate (here: a guard on the parameters and no branch condition) is refused."""
    import dataclasses

    from codegen.lowering import lower
    from codegen.spec import code_symbol

    spec = SPECS["spherical_projection"]
    assert lower(spec, Evidence()).fast is not None  # the real one passes
    outputs = tuple(dataclasses.replace(o, branches=tuple(dataclasses.replace(b, nonzero=(), positive=())
                                                          for b in o.branches)) for o in spec.fast.outputs)
    fast = dataclasses.replace(spec.fast, guard=code_symbol("l") > 0, outputs=outputs)
    with pytest.raises(ValueError, match="must depend on the point"):
        lower(dataclasses.replace(spec, fast=fast), Evidence())


def _careful(l: float, m: float, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """q and its validity by the careful form alone (numpy's ``_spherical_projection_careful``: the
    operations of the C careful kernel), for comparison with the fast form the public functions take."""
    q, _, valid, _ = cnp._spherical_projection_careful(l, m, np.asarray(pts, dtype=float).reshape(-1, 3))
    return q, valid


def test_fast_form_guard_edges(clib):
    """Points at the edges of the fast form's guard, on both sides: the batch and the scalar function (fast
    form where the guard holds) agree bit for bit, and with the careful form to a few ulp; every value is
    finite."""
    ffi, lib = clib
    spec = SPECS["spherical_projection"]
    rng = np.random.default_rng(11)
    pts = []
    for e in (-200.5, -199.5, 199.5, 200.5):  # |X| = 2^e: r^2 around 2^-400 / 2^400
        pts += list(directions(rng, 20) * 2.0**e)
    for e in (-200.5, -199.5):  # rho^2 around 2^-400 with |X| ~ 1
        d = directions(rng, 20)
        pts += list(np.column_stack([d[:, 0] * 2.0**e, d[:, 1] * 2.0**e, np.sign(d[:, 2])]))
    pts = np.array(pts)
    checked = 0
    for l, m in ((0.5, 1.0), (1.0, 0.5), (2.0**-100, 1.0), (2.0**-101, 1.0), (0.0, 1.0), (0.5, 2.0**99),
                 (0.5, 2.0**101), (0.0, 2.0**-99), (0.0, 2.0**-101)):
        status, batch = cbuild.call_batch(ffi, lib, spec, (l, m), pts)
        assert status == 0
        q, qa, v, va = cnp.spherical_projection(l, m, pts, return_masks=True)
        q_careful, v_careful = _careful(l, m, pts)
        for i, pt in enumerate(pts):
            st, one = cbuild.call_scalar(ffi, lib, spec, (l, m), pt)
            assert bool(batch["valid"][i]) == (st == lib.CAT_OK) == v[i] == v_careful[i]
            if st == lib.CAT_OK:
                assert np.array_equal(batch["q"][i], one["q"]) and np.array_equal(q[i], one["q"])
                r = np.linalg.norm(pt)
                with np.errstate(divide="ignore"):  # kappa of q: near the cone l r = z it grows
                    kappa = 1 + (l * r + abs(pt[2])) / abs(l * r - pt[2])
                assert np.all(np.isfinite(q[i]))
                assert _ulp_diff(q[i], q_careful[i]) <= 8 + 4 * kappa, (l, m, pt)
                checked += 1
    assert checked > 500


def test_fast_batch_chunks_mix_fast_and_careful_points(clib):
    """Chunks (256 points in C, 8192 in numpy) where some points fail the guard: a single point, a chunk
    boundary, an all-careful chunk; the batch agrees with the scalar function point by point, bit for
    bit."""
    ffi, lib = clib
    spec = SPECS["spherical_projection"]
    rng = np.random.default_rng(13)
    careful = np.array([[0.0, 0.0, 1.0], [1e-300, 0.0, 1.0], [1e250, 1.0, 1.0], [0.0, 0.0, 0.0]])
    for n in (1, 255, 256, 257, 600):
        for where in (0, n - 1, n // 2):
            pts = rng.normal(size=(n, 3))
            pts[where] = careful[(n + where) % len(careful)]
            status, batch = cbuild.call_batch(ffi, lib, spec, (1.0, 0.5), pts)
            q, _, v = cnp.spherical_projection(1.0, 0.5, pts)
            for i in {0, where, n - 1}:
                st, one = cbuild.call_scalar(ffi, lib, spec, (1.0, 0.5), pts[i])
                assert bool(batch["valid"][i]) == (st == lib.CAT_OK) == bool(v[i]), (n, where, i)
                if st == lib.CAT_OK:
                    assert np.array_equal(batch["q"][i], one["q"]) and np.array_equal(q[i], one["q"])
                else:
                    assert np.isnan(batch["q"][i]).all() and np.isnan(q[i]).all()
    status, batch = cbuild.call_batch(ffi, lib, spec, (1.0, 0.5), careful)  # no point takes the fast form
    assert batch["valid"].tolist() == [False, True, True, False]


def test_scalar_and_batch_are_identical_within_an_ulp_of_the_cone(clib):
    """Within a few ulp of the cone l r = +-z the careful and the fast form can land on different sides of
    infinity (a flag 0 against a huge finite value): before, the scalar function (careful) and the batch
    (fast) disagreed there (3070 of these 10^5 points at l = 0.6). The scalar function takes the fast form
    where its guard holds, as the batch does: values and both flags identical at every point."""
    ffi, lib = clib
    spec = SPECS["spherical_projection"]
    rng = np.random.default_rng(7)
    l, m, n = 0.6, 0.4, 20000
    (c, s), lp = circle(rng, n), math.sqrt((1 - l) * (1 + l))
    z = signs(rng, n) * l * (1 + rng.integers(-4, 5, n) * 2.0**-52)
    X = np.stack([lp * c, lp * s, z], 1) * decades(rng, -3, 3, (n, 1))
    _, batch = cbuild.call_batch(ffi, lib, spec, (l, m), X)
    q, qa, v, va = cnp.spherical_projection(l, m, X, return_masks=True)
    assert np.array_equal(batch["valid"], v) and np.array_equal(batch["valid_antipodal"], va)
    assert not v.all() and v.any()  # both sides of infinity occur
    for i in range(n):
        st, one = cbuild.call_scalar(ffi, lib, spec, (l, m), X[i])
        assert (st == lib.CAT_OK) == v[i] and one["valid_antipodal"] == va[i], X[i]
        assert np.array_equal(one["q"], q[i], equal_nan=True), X[i]
        assert np.array_equal(one["q_antipodal"], qa[i], equal_nan=True), X[i]


@pytest.mark.parametrize("n", [0, 1, 31, 32, 33, 65, 255, 256, 257, 511, 512, 513, 1000, 2 * 256 * 3 + 17])
def test_chunked_batch_writes_every_point_once(clib, n):
    """The C batch works in chunks (of 32 points: emit_c.SOA_POINTS; the other forms 256): for every count
    around the chunk sizes, every output of every point equals numpy's (the same operations), with careful
    points at the first, chunk boundaries and the last position."""
    ffi, lib = clib
    spec = SPECS["spherical_projection"]
    pts = np.random.default_rng(n).normal(size=(n, 3))
    special = sorted({0, 31, 32, 64, 255, 256, n - 1} & set(range(n)))
    careful = [[0.0, 0.0, 0.0], [1e-300, 0.0, -1.0], [0.0, 0.0, 1.0]]  # no image; two valid off the guard
    for k in special:
        pts[k] = careful[k % 3]
    status, batch = cbuild.call_batch(ffi, lib, spec, (0.8, 0.9), pts)
    assert status == lib.CAT_OK
    q, qa, valid, valid_antipodal = cnp.spherical_projection(0.8, 0.9, pts, return_masks=True)
    assert np.array_equal(batch["q"], q, equal_nan=True)
    assert np.array_equal(batch["q_antipodal"], qa, equal_nan=True)
    assert np.array_equal(batch["valid"], valid) and np.array_equal(batch["valid_antipodal"], valid_antipodal)
    assert [k for k in range(n) if not batch["valid"][k]] == [k for k in special if k % 3 == 0]


_coord = st.floats(allow_nan=False, allow_infinity=False, width=64)


@settings(max_examples=150, deadline=None, derandomize=True)  # the same examples in every CI run
@example(l_=0.0, m_=1.0, pts=[(8589934592.0, 4.302096007700748e-300, 1.0)])  # found: 24 ulp, scaled y
@example(l_=1.0, m_=0.0, pts=[(1.0, 2.314552866211597e-298, 595055017128.0)])  # found: y/X_scale subnormal
@given(l_=st.sampled_from([0.0, 2.0**-101, 2.0**-99, 0.3, 0.8, 1 - 2.0**-40, 1.0]),
       m_=st.floats(-1e3, 1e3), pts=st.lists(st.tuples(_coord, _coord, _coord), min_size=1, max_size=40))
def test_fast_batch_agrees_with_the_careful_kernel(clib_fresh, l_, m_, pts):
    """Property: for any finite points (hypothesis draws across the whole double range), the batch, the
    scalar function and numpy (fast form where its guard holds) give the same bits and flags; they agree
    with the careful form on validity except within a few ulp of the cone l r = z (kappa > 2^50: which side
    of infinity the rounding lands on), and on the value to within 8 + 4 kappa ulp (kappa: the condition
    number of q); the chunked loops (more than two chunks) give the same bits as the loop for a first
    chunk."""
    ffi, lib = clib_fresh
    if l_ + m_ == 0:
        return
    spec = SPECS["spherical_projection"]
    P = np.array(pts, dtype=float)
    _, batch = cbuild.call_batch(ffi, lib, spec, (l_, m_), P)
    q, _, v = cnp.spherical_projection(l_, m_, P)
    q_careful, v_careful = _careful(l_, m_, P)
    assert np.array_equal(batch["valid"], v)
    for i, pt in enumerate(P):
        st_, one = cbuild.call_scalar(ffi, lib, spec, (l_, m_), pt)
        assert bool(v[i]) == (st_ == lib.CAT_OK)
        assert np.array_equal(np.array(one["q"]), batch["q"][i], equal_nan=True)
        if v[i] != v_careful[i]:
            assert _projection_kappa(l_, pt) > 2.0**50, (l_, m_, pt)
        elif v[i]:
            kappa = _projection_kappa(l_, pt)
            assert _ulp_diff(batch["q"][i], q_careful[i]) <= 8 + 4 * kappa
            assert _ulp_diff(q[i], batch["q"][i]) == 0  # numpy and C: the same operations
    # the same points tiled over more than two chunks (whole chunks and a short one): the same results
    reps = -(-600 // len(P))
    _, tiled = cbuild.call_batch(ffi, lib, spec, (l_, m_), np.tile(P, (reps, 1)))
    for k, val in batch.items():
        assert np.array_equal(tiled[k], np.tile(val, (reps,) + (1,) * (val.ndim - 1)), equal_nan=True), k


def _projection_kappa(l_: float, pt: np.ndarray) -> float:
    """Componentwise condition number of q = k (x, y)/(l r - z) in (x, y, z), at 60 digits: for q_x,
    |1 - l x^2/(r d)| + |l y^2/(r d)| + |z (l z/r - 1)/d| with d = l r - z (and q_y alike)."""
    with mpmath.workdps(60):
        x, y, z = (mpmath.mpf(float(c)) for c in pt)
        L = mpmath.mpf(l_)
        r = mpmath.sqrt(x * x + y * y + z * z)
        d = L * r - z
        if d == 0 or r == 0:
            return math.inf
        tz = abs(z * (L * z / r - 1) / d)
        kx = abs(1 - L * x * x / (r * d)) + abs(L * y * y / (r * d)) + tz
        ky = abs(1 - L * y * y / (r * d)) + abs(L * x * x / (r * d)) + tz
        return float(max(kx, ky))


@pytest.fixture(scope="module")
def clib_fresh(tmp_path_factory):
    return cbuild.load(cbuild.compile_library(tmp_path_factory.mktemp("fast_c")))


# -- the lift's fast form ---------------------------------------------------------------------------------

#: (l, m) on both sides of the lift's parameter guard (2^-100 <= |l + m| <= 2^100, l = 0 or l >= 2^-100)
LIFT_EDGE_PARAMS = ((0.5, 1.0), (1.0, 0.5), (0.0, 1.0), (0.9, -3.0), (1.0, -1.7), (2.0**-100, 1.0),
                    (2.0**-101, 1.0), (0.0, 2.0**-100), (0.0, -(2.0**-101)), (0.5, 2.0**100),
                    (0.5, -(2.0**101)))


def _lift_fast_guard(l: float, m: float, Q: np.ndarray) -> np.ndarray:
    """Where the lift's fast form is taken (its guard, recomputed here as the spec states it)."""
    k = l + m
    params = 2.0**-100 <= abs(k) <= 2.0**100 and (l == 0 or l >= 2.0**-100)
    with np.errstate(over="ignore", invalid="ignore"):
        return params & (Q[:, 0] * Q[:, 0] + Q[:, 1] * Q[:, 1] <= 2.0**400)


def _lift_check(lib, ffi, l: float, m: float, Q: np.ndarray) -> int:
    """The lift of ``Q`` by the batch, the scalar function and numpy: the same bits and flags; where the
    fast form's guard fails, the careful form's bits; elsewhere within 8 eps of it (S is a unit vector:
    both forms are normwise accurate to a few ulp). Returns how many points took the fast form and differ
    from the careful form in some bit (the fast form is really used)."""
    spec = SPECS["lift"]
    status, batch = cbuild.call_batch(ffi, lib, spec, (l, m), Q)
    assert status == lib.CAT_OK
    S_np, valid = cnp.lift(l, m, Q)
    S_careful, v_careful = cnp._lift_careful(l, m, Q)
    fast = _lift_fast_guard(l, m, Q)
    assert np.array_equal(batch["valid"], valid) and np.array_equal(valid, v_careful), (l, m)
    assert np.array_equal(batch["S"], S_np, equal_nan=True), (l, m)
    for i, q in enumerate(Q):
        st_, one = cbuild.call_scalar(ffi, lib, spec, (l, m), q)
        assert (st_ == lib.CAT_OK) == bool(valid[i]), (l, m, q)
        assert np.array_equal(np.array(one["S"]), S_np[i], equal_nan=True), (l, m, q)
    off = ~fast
    assert np.array_equal(S_np[off], S_careful[off], equal_nan=True), (l, m)
    ok = fast & valid
    assert np.all(np.abs(S_np[ok] - S_careful[ok]) <= 8 * 2.0**-52), (l, m)
    return int(np.sum(ok & np.any(S_np != S_careful, axis=1)))


def test_lift_fast_form_guard_edges(clib):
    """The lift's fast form at the edges of its guard, on both sides: |q|^2 around 2^400, parameters
    around the parameter guard, q = 0 and q below 2^-500 (no lower bound: every sum has a term >= k^2);
    batch, scalar and numpy agree bit for bit, with the careful form's bits where the guard fails and to
    8 eps where it holds."""
    ffi, lib = clib
    rng = np.random.default_rng(17)
    exponents = (-600.0, -200.5, 0.0, 20.0, 199.5, 199.99, 200.01, 200.5)
    pts = [directions(rng, 30)[:, :2] * 2.0**e for e in exponents]
    pts.append(np.array([[0.0, 0.0], [2.0**-1074, 0.0], [0.0, -1e-300], [2.0**200, 0.0],
                         [np.nextafter(2.0**200, 0), 0.0], [1e300, 1e300]]))
    Q = np.concatenate(pts)
    differ = sum(_lift_check(lib, ffi, l, m, Q) for l, m in LIFT_EDGE_PARAMS)
    assert differ > 20  # the fast form is taken (it rounds differently from the careful form somewhere)


def test_lift_fast_batch_chunks_mix_fast_and_careful_points(clib):
    """Chunks of the lift where some points fail the guard (|q|^2 > 2^400, non-finite): a single point, a
    chunk boundary, an all-careful chunk, counts around the chunk size (32 points); batch, scalar and numpy
    agree point by point, bit for bit."""
    ffi, lib = clib
    rng = np.random.default_rng(19)
    careful = np.array([[1e250, 1.0], [np.nan, 0.0], [1e201, -1e201], [0.0, np.inf], [-3e200, 0.5]])
    for n in (1, 31, 32, 33, 64, 65, 255, 256, 257, 513, 1000, 2 * 256 * 3 + 17):
        for where in sorted({0, n - 1, n // 2, 31 % n, 32 % n, 255 % n, 256 % n}):
            Q = rng.normal(size=(n, 2)) * 3
            Q[where] = careful[(n + where) % len(careful)]
            _lift_check(lib, ffi, 0.8, 0.9, Q)
    status, batch = cbuild.call_batch(ffi, lib, SPECS["lift"], (0.8, 0.9), careful)  # no point is fast
    assert batch["valid"].tolist() == [True, False, True, False, True]


# -- the Jacobian's fast form -----------------------------------------------------------------------------

#: (l, m) on both sides of the Jacobian's parameter guard (that of the lift, and m = 0 or |m| >= 2^-300)
JACOBIAN_EDGE_PARAMS = ((0.5, 1.0), (1.0, 0.5), (0.0, 1.0), (0.9, -0.4), (1.0, -2.5), (0.6, 0.4), (1.0, 0.0),
                        (0.5, 2.0**-300), (0.5, 2.0**-301), (2.0**-100, 1.0), (2.0**-101, 1.0), (0.6, -1.0))


def _jacobian_fast_guard(l: float, m: float, X: np.ndarray) -> np.ndarray:
    """Where the Jacobian's fast form is taken (its guard, recomputed here as the spec states it)."""
    k = l + m
    params = (2.0**-100 <= abs(k) <= 2.0**100 and (l == 0 or l >= 2.0**-100)
              and (m == 0 or abs(m) >= 2.0**-300))
    with np.errstate(over="ignore", invalid="ignore", under="ignore"):
        x, y, z = X[:, 0], X[:, 1], X[:, 2]
        rho2, zz = x * x + y * y, z * z
        r2 = rho2 + zz
        N = (l * l) * rho2 + (l - 1) * (l + 1) * zz
        comps = np.all((X == 0) | (np.abs(X) >= 2.0**-400), axis=1)
        return params & (r2 >= 2.0**-200) & (r2 <= 2.0**200) & (np.abs(N) >= 2.0**-100 * r2) & comps


def _jacobian_check(lib, ffi, l: float, m: float, X: np.ndarray) -> int:
    """The Jacobian at ``X`` by the batch, the scalar function and numpy: the same bits and flags; where the
    fast form's guard fails, the careful form's bits; where it holds, every point valid (as by the careful
    form) and the entries within (16 + 8 kappa) eps of the careful ones, relative to the largest (kappa: the
    image's condition number; each entry against the exact one: tests/test_generated_accuracy.py). Returns
    how many points took the fast form and differ from the careful form in some bit."""
    spec = SPECS["projection_jacobian"]
    status, batch = cbuild.call_batch(ffi, lib, spec, (l, m), X)
    assert status == lib.CAT_OK
    JX, Jlm, valid = cnp.projection_jacobian(l, m, X)
    J_np = np.concatenate([JX.reshape(len(X), 6), Jlm.reshape(len(X), 4)], axis=1)
    cX, clm, c_valid = cnp._projection_jacobian_careful(l, m, X)
    J_careful = np.concatenate([cX.reshape(len(X), 6), clm.reshape(len(X), 4)], axis=1)
    fast = _jacobian_fast_guard(l, m, X)
    assert np.array_equal(batch["valid"], valid), (l, m)
    assert np.array_equal(np.concatenate([batch["J_X"], batch["J_lm"]], axis=1), J_np, equal_nan=True)
    for i, pt in enumerate(X):
        st_, one = cbuild.call_scalar(ffi, lib, spec, (l, m), pt)
        assert (st_ == lib.CAT_OK) == bool(valid[i]), (l, m, pt)
        assert np.array_equal(np.array(one["J_X"] + one["J_lm"]), J_np[i], equal_nan=True), (l, m, pt)
    off = ~fast
    assert np.array_equal(J_np[off], J_careful[off], equal_nan=True), (l, m)
    assert np.array_equal(valid[fast], c_valid[fast]) and valid[fast].all(), (l, m)
    for i in np.flatnonzero(fast):  # normwise: an entry near its own zero has its own condition number
        kappa = _projection_kappa(l, X[i])
        scale = np.max(np.abs(J_careful[i]))
        assert np.max(np.abs(J_np[i] - J_careful[i])) <= (16 + 8 * kappa) * 2.0**-52 * scale, (l, m, X[i])
    return int(np.sum(fast & np.any(J_np != J_careful, axis=1)))


def test_jacobian_fast_form_guard_edges(clib):
    """The Jacobian's fast form at the edges of its guard, on both sides: |X|^2 around 2^-200 and 2^200,
    coordinates around 2^-400 (and 0), near the cone l r = z and the axis, the parameters around the
    parameter guard; batch, scalar and numpy agree bit for bit, with the careful form's bits where the guard
    fails and to its accuracy where it holds."""
    ffi, lib = clib
    rng = np.random.default_rng(23)
    pts = [directions(rng, 12) * 2.0**e for e in (-100.5, -99.5, 0.0, 30.0, 99.5, 100.5)]
    d = directions(rng, 12)
    for e in (-400.5, -399.5):  # one coordinate around 2^-400
        pts.append(np.column_stack([d[:, 0] * 2.0**e, d[:, 1], d[:, 2]]))
    (c, s_), lp = circle(rng, 12), math.sqrt(1 - 0.6**2)
    pts.append(np.stack([lp * c, lp * s_, np.full(12, 0.6)], 1) * (1 + 2.0**-40))  # near the cone at l = 0.6
    pts.append(np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [1e-30, 0.0, 1.0], [1e-30, 0.0, -1.0],
                         [3.0, 0.0, 0.0], [0.0, -2.0, 1e-30], [1.0, 2.0, 2.0]]))
    X = np.concatenate(pts)
    differ = sum(_jacobian_check(lib, ffi, l, m, X) for l, m in JACOBIAN_EDGE_PARAMS)
    assert differ > 20  # the fast form is taken (it rounds differently from the careful form somewhere)


def test_jacobian_fast_batch_chunks_mix_fast_and_careful_points(clib):
    """Chunks of the Jacobian where some points fail the guard (|X| out of range, a tiny coordinate, X = 0,
    non-finite): at the first, a boundary and the last position, counts around the chunk size; batch,
    scalar and numpy agree point by point, bit for bit."""
    ffi, lib = clib
    rng = np.random.default_rng(29)
    careful = np.array([[1e250, 1.0, 1.0], [0.0, 0.0, 0.0], [1e-300, 0.0, 1.0], [np.nan, 0.0, 1.0],
                        [0.0, 0.0, 1.0]])
    for n in (1, 255, 256, 257, 513, 2 * 256 * 3 + 17):
        X = rng.normal(size=(n, 3))
        for where in sorted({0, n - 1, n // 2, 255 % n, 256 % n}):
            X[where] = careful[(n + where) % len(careful)]
        _jacobian_check(lib, ffi, 0.8, 0.9, X)


@settings(max_examples=100, deadline=None, derandomize=True)  # the same examples in every CI run
@given(l_=st.sampled_from([0.0, 2.0**-101, 2.0**-99, 0.3, 0.8, 1 - 2.0**-40, 1.0]),
       m_=st.floats(-1e3, 1e3), pts=st.lists(st.tuples(_coord, _coord), min_size=1, max_size=40))
def test_lift_fast_batch_agrees_with_the_careful_kernel(clib_fresh, l_, m_, pts):
    """Property: for any finite image points (hypothesis draws across the whole double range), the lift's
    batch, scalar function and numpy give the same bits and flags, every point is valid (every finite q has
    a lift), the fast form is within 8 eps of the careful one; tiled over more than two chunks the same
    bits."""
    ffi, lib = clib_fresh
    if l_ + m_ == 0:
        return
    Q = np.array(pts, dtype=float)
    _lift_check(lib, ffi, l_, m_, Q)
    _, batch = cbuild.call_batch(ffi, lib, SPECS["lift"], (l_, m_), Q)
    assert batch["valid"].all()
    reps = -(-600 // len(Q))
    _, tiled = cbuild.call_batch(ffi, lib, SPECS["lift"], (l_, m_), np.tile(Q, (reps, 1)))
    for k, val in batch.items():
        assert np.array_equal(tiled[k], np.tile(val, (reps,) + (1,) * (val.ndim - 1)), equal_nan=True), k



def test_generator_refuses_unproved_branch():
    spec = _spec_l(2 * eps / (1 + eps**2))
    bare = Output("l", "no proof", (Branch(sp.true, (2 * eps / (1 + eps**2),), ()),))
    with pytest.raises(RefusedError, match="no proof obligation"):
        verify(FunctionSpec(spec.name, spec.summary, spec.doc, spec.claims, spec.params, (), (bare,)))


# -- the C library ----------------------------------------------------------------------------------------


def _ulp_diff(a: np.ndarray, b: np.ndarray) -> float:
    both = np.isfinite(a) & np.isfinite(b)
    assert np.array_equal(np.isnan(a), np.isnan(b))
    if not both.any():
        return 0.0
    return float(np.max(np.abs(a[both] - b[both]) / np.spacing(np.maximum(np.abs(a[both]), np.abs(b[both])))))


def _points(rng: np.random.Generator, n: int, d: int) -> np.ndarray:
    P = cube(rng, (n, d)) * decades(rng, -30, 30, (n, 1))  # the same doubles on every machine
    P[0] = 0.0
    P[1, 0] = np.nan
    P[2, -1] = np.inf
    P[3] = [0.0] * (d - 1) + [1.0]
    return P


@pytest.mark.parametrize("name", ["spherical_projection", "projection_jacobian", "lift"])
def test_c_and_numpy_agree(clib, name):
    ffi, lib = clib
    spec, rng, identical = SPECS[name], np.random.default_rng(5), 0
    for l, m in ((0.0, 1.5), (0.37, -2.0), (0.9, 0.25), (1.0, 0.4), (1.0, -1.7)):
        P = _points(rng, 400, len(spec.point.symbols))
        status, c_out = cbuild.call_batch(ffi, lib, spec, (l, m), P)
        names = [o.name for o in spec.outputs] + list(spec.masks)
        full = {"return_masks": True} if spec.returned_masks is not None else {}
        np_out = dict(zip(names, getattr(cnp, name)(l, m, P, **full), strict=True))
        assert status == 0
        for mk in spec.masks:
            assert np.array_equal(c_out[mk], np_out[mk]), (name, l, m, mk)
        for o in spec.outputs:
            flat = np_out[o.name].reshape(len(P), -1) if o.size else np_out[o.name]
            assert _ulp_diff(c_out[o.name], flat) <= 2, (name, l, m, o.name)
            identical += np.array_equal(c_out[o.name], flat, equal_nan=True)
            nan = np.isnan(np_out[o.name]).reshape(len(P), -1)
            assert np.all(nan == ~np_out[o.mask][..., None])  # NaN only with valid False
    print(f"\n{name}: C and numpy bit-identical in {identical} of 5 parameter sets x outputs")


def test_c_scalar_statuses(clib):
    ffi, lib = clib
    proj, lift = SPECS["spherical_projection"], SPECS["lift"]
    ok, out = cbuild.call_scalar(ffi, lib, proj, (1.0, 0.5), (1.0, 2.0, -2.0))
    assert ok == lib.CAT_OK == 0
    assert out["q"] == list(cnp.spherical_projection(1.0, 0.5, [1.0, 2.0, -2.0])[0])
    assert cbuild.call_scalar(ffi, lib, proj, (1.5, 0.5), (1, 2, 3))[0] == lib.CAT_INVALID_PARAMETERS == 1
    assert cbuild.call_scalar(ffi, lib, proj, (0.5, -0.5), (1, 2, 3))[0] == lib.CAT_INVALID_PARAMETERS
    assert cbuild.call_scalar(ffi, lib, proj, (math.nan, 0.5), (1, 2, 3))[0] == lib.CAT_INVALID_PARAMETERS
    assert cbuild.call_scalar(ffi, lib, proj, (0.5, math.inf), (1, 2, 3))[0] == lib.CAT_INVALID_PARAMETERS
    status, out = cbuild.call_scalar(ffi, lib, proj, (0.5, 1.0), (1, math.nan, 3))
    assert status == lib.CAT_NONFINITE_INPUT == 3 and all(map(math.isnan, out["q"] + out["q_antipodal"]))
    assert not out["valid_antipodal"]
    status, out = cbuild.call_scalar(ffi, lib, proj, (0.5, 1.0), (0, 0, 0))
    assert status == lib.CAT_NO_FINITE_IMAGE == 2 and all(map(math.isnan, out["q"]))
    status, out = cbuild.call_scalar(ffi, lib, proj, (1.0, 1.0), (0, 0, 5))  # north pole: no finite image
    assert status == lib.CAT_NO_FINITE_IMAGE and out["valid_antipodal"] and out["q_antipodal"] == [0.0, 0.0]
    status, out = cbuild.call_scalar(ffi, lib, proj, (0.0, 1.0), (4, 0, 0))  # perspective: on the horizon
    assert status == lib.CAT_NO_FINITE_IMAGE and not out["valid_antipodal"]
    assert cbuild.call_scalar(ffi, lib, lift, (0.5, 1.0), (math.inf, 0))[0] == lib.CAT_NONFINITE_INPUT
    conic, pinhole = SPECS["sphere_parameters"], SPECS["perspective_parameters"]
    assert cbuild.call_scalar(ffi, lib, conic, (0.0, 1.0))[0] == lib.CAT_INVALID_PARAMETERS
    assert cbuild.call_scalar(ffi, lib, conic, (1.0, -1.0))[0] == lib.CAT_INVALID_PARAMETERS
    assert cbuild.call_scalar(ffi, lib, pinhole, (math.nan,))[0] == lib.CAT_INVALID_PARAMETERS
    assert cbuild.call_scalar(ffi, lib, conic, (1.0, 0.75)) == (0, {"l": [1.0], "m": [0.5]})
    assert cbuild.call_scalar(ffi, lib, pinhole, (2.5,)) == (0, {"l": [0.0], "m": [2.5]})


def test_c_batch_invalid_parameters(clib):
    ffi, lib = clib
    spec = SPECS["spherical_projection"]
    status, out = cbuild.call_batch(ffi, lib, spec, (-0.1, 1.0), np.ones((3, 3)))
    assert status == lib.CAT_INVALID_PARAMETERS
    assert np.isnan(out["q"]).all() and np.isnan(out["q_antipodal"]).all()
    assert not out["valid"].any() and not out["valid_antipodal"].any()
    status, out = cbuild.call_batch(ffi, lib, spec, (0.5, 1.0), np.empty((0, 3)))
    assert status == lib.CAT_OK and out["q"].shape == (0, 2)


def test_c_header_declares_status_codes(clib):
    header = (GEN_DIR / "catadioptric.h").read_text()
    for name, code in (("CAT_OK", 0), ("CAT_INVALID_PARAMETERS", 1), ("CAT_NO_FINITE_IMAGE", 2),
                       ("CAT_NONFINITE_INPUT", 3)):
        assert getattr(clib[1], name) == code and f"{name} = {code}" in header


def test_build_flags_are_strict():
    flags = "-std=c99 -Wall -Wextra -Werror -pedantic -O3 -fno-math-errno -ffp-contract=off -shared -fPIC"
    assert " ".join(cbuild.FLAGS) == flags
    assert Path(cbuild.__file__).parent / "gen" == GEN_DIR


#: the batch functions whose fast form runs in two passes per chunk (emit_c._vertical: the point components
#: apart, then the fast form from them, storing the outputs in place)
VERTICAL = ("spherical_projection", "lift", "line_image_axes", "line_image_foci")
#: the batch function whose fast form runs in the software-pipelined chunk loop (factors of a chunk, outputs
#: of the last: store groups of 6 and 4)
PIPELINED = ("projection_jacobian",)
#: the batch functions whose fast form stores its outputs in place, one loop per chunk (emit_c._direct; see
#: tests/test_line_fast.py for why)
DIRECT = ("line_image_conic",)


def _batch_lines(name: str) -> tuple[list[str], int, int]:
    """The generated source, and the first and last line index of cat_<name>_batch."""
    src = (GEN_DIR / "catadioptric.c").read_text().splitlines()
    start = next(i for i, ln in enumerate(src) if ln.startswith(f"CAT_TARGET_CLONES int cat_{name}_batch("))
    return src, start, next(i for i in range(start + 1, len(src)) if src[i] == "}")


def _vectorised_lines(tmp_path: Path, *flags: str) -> set[int]:
    """The lines of catadioptric.c whose loops gcc reports vectorised with ``flags``."""
    cmd = ["gcc", "-std=c99", *flags, "-fopt-info-vec-optimized", f"-I{GEN_DIR}", "-c",
           str(GEN_DIR / "catadioptric.c"), "-o", str(tmp_path / "c.o")]
    done = subprocess.run(cmd, capture_output=True, text=True, check=True)
    return {int(m) for m in re.findall(r"catadioptric\.c:(\d+):\d+: optimized: loop vectorized", done.stderr)}


@pytest.mark.parametrize("name", VERTICAL + PIPELINED)
def test_fast_batch_loop_vectorises(tmp_path, name):
    """The speed of the batch functions with a fast form rests on gcc vectorising their fast loops with the
    documented flags (-O3 -fno-math-errno); without -fno-math-errno the sqrt stays a libm call and the
    loop of the fast form is scalar. The vertical form: both its passes (the point components apart, the
    fast form) vectorise; the pipelined form: the loop of the factors."""
    src, start, end = _batch_lines(name)
    fast_loop_end = next(i for i in range(start, end) if "if (!bad_last) {" in src[i])
    heads = [i for i in range(start, fast_loop_end) if src[i].strip() == "for (i = 0; i < len; ++i) {"]
    if name in VERTICAL:
        # the copy apart and the loop of the fast form
        assert len(heads) == 2, [src[i] for i in heads]
    else:
        assert len(heads) == 1 and "factors of this chunk" in src[heads[0] + 1]
    def body(i: int) -> str:  # the loop's lines, to its closing brace at the same indentation
        close = src[i][: len(src[i]) - len(src[i].lstrip())] + "}"
        return "\n".join(src[i:next(j for j in range(i + 1, end) if src[j] == close)])

    with_sqrt = [i for i in heads if "sqrt(" in body(i)]
    assert len(with_sqrt) == 1, [src[i] for i in with_sqrt]  # the fast form
    flags = [f for f in cbuild.FLAGS if f not in ("-shared", "-fPIC")]
    on = _vectorised_lines(tmp_path, *flags)
    off = _vectorised_lines(tmp_path, *[f for f in flags if f != "-fno-math-errno"])
    for i in heads:
        assert i + 1 in on, (i + 1, src[i])
    assert with_sqrt[0] + 1 not in off, src[with_sqrt[0]]


def test_batches_stay_in_bounds_under_sanitizers(tmp_path):
    """Every batch function of points, built with AddressSanitizer and UndefinedBehaviorSanitizer and
    called on buffers of exactly n points (heap, so a write past the end is caught) for counts around
    the chunk size, parameters on and off the fast form's guard: no invalid access, no undefined
    behaviour. The C driver is written from the specs' signatures."""
    batch = [s for s in SPECS.values() if s.point is not None and s.reduction is None]
    body = []
    for s in batch:
        d = len(s.point.symbols)
        outs = ", ".join(f"o{j}" for j in range(len(s.outputs)))
        masks = ", ".join(f"k{j}" for j in range(len(s.masks)))
        body += [f"  {{ /* {s.name} */",
                 f"    double *in = malloc(sizeof(double) * {d} * (n ? n : 1));",  # no slack
                 *[f"    double *o{j} = malloc(sizeof(double) * {o.width} * (n ? n : 1));"
                   for j, o in enumerate(s.outputs)],
                 *[f"    unsigned char *k{j} = malloc(n ? n : 1);" for j in range(len(s.masks))],
                 f"    for (i = 0; i < {d} * n; ++i) in[i] = sample(i);",
                 f"    st |= cat_{s.name}_batch(l, m, n, in, {outs}, {masks});",
                 f"    free(in); {' '.join(f'free(o{j});' for j in range(len(s.outputs)))} "
                 f"{' '.join(f'free(k{j});' for j in range(len(s.masks)))}",
                 "  }"]
    driver = "\n".join([
        "#include <stdio.h>", "#include <stdlib.h>", '#include "catadioptric.h"',
        "/* a deterministic spread of values: zeros, tiny, huge, signs */",
        "static double sample(size_t i) {",
        "  static const double v[] = {0.0, 1.0, -0.5, 1e-300, 3.0, -2e250, 0.25, -1.0, 7.0, 1e-5, -3.5};",
        "  return v[(i * 7919u) % (sizeof v / sizeof v[0])];", "}",
        "static int run(double l, double m, size_t n) {", "  size_t i; int st = 0;", *body,
        "  return st;", "}",
        "int main(void) {",
        "  static const size_t ns[] = {0, 1, 2, 255, 256, 257, 511, 512, 513, 769, 1553};",
        "  static const double lm[][2] = {{0.8, 0.9}, {1.0, -1.7}, {0.0, 1.5}, {0x1p-101, 1.0}};",
        "  size_t a, b;",
        "  for (a = 0; a < sizeof lm / sizeof lm[0]; ++a)",
        "    for (b = 0; b < sizeof ns / sizeof ns[0]; ++b)",
        "      if (run(lm[a][0], lm[a][1], ns[b]) != 0) { printf(\"status\\n\"); return 2; }",
        '  printf("ok\\n");', "  return 0;", "}", ""])
    (tmp_path / "driver.c").write_text(driver)
    exe = tmp_path / "driver"
    cmd = ["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2", "-g", "-fno-math-errno",
           "-fsanitize=address,undefined", "-fno-sanitize-recover=all", f"-I{GEN_DIR}", "-o", str(exe),
           str(tmp_path / "driver.c"), str(GEN_DIR / "catadioptric.c"), "-lm"]
    built = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if built.returncode != 0 and "sanitize" in built.stderr:
        pytest.skip(f"no sanitizer runtime: {built.stderr[:200]}")
    assert built.returncode == 0, built.stderr
    done = subprocess.run([str(exe)], capture_output=True, text=True, check=False, timeout=300)
    assert done.returncode == 0 and done.stdout == "ok\n", done.stdout + done.stderr[-3000:]


def test_host_vector_width_changes_no_result(clib, tmp_path):
    """README: the vector width changes no result, because floating-point contraction is off (the source's
    pragma; tests/test_generated_bits.py compares every build mode with numpy bit for bit).
    Every batch function of points, bit for bit, in three builds: the default one (the loader picks the
    host's clone of the fast batch loop), the baseline alone (-DCAT_NO_TARGET_CLONES: SSE2) and
    -march=native."""
    builds = {"baseline only": ("-DCAT_NO_TARGET_CLONES",), "native": ("-march=native",)}
    try:
        other = {k: cbuild.load(cbuild.compile_library(tmp_path / k.replace(" ", "_"), extra=f))
                 for k, f in builds.items()}
    except RuntimeError as exc:  # a compiler that does not know the host
        pytest.skip(f"no such build: {exc}")
    rng = np.random.default_rng(11)
    names = [n for n, s in SPECS.items() if s.point is not None and s.reduction is None]
    assert len(names) == 6
    for name in names:
        spec = SPECS[name]
        for l, m in ((0.0, 1.5), (0.37, -2.0), (0.8, 0.9), (1.0, -1.7)):
            P = _points(rng, 1100, len(spec.point.symbols))  # whole chunks and a short one
            _, default_out = cbuild.call_batch(*clib, spec, (l, m), P)
            for build, lib in other.items():
                _, out = cbuild.call_batch(*lib, spec, (l, m), P)
                for k, v in default_out.items():
                    assert np.array_equal(v, out[k], equal_nan=True), (build, name, l, m, k)


@pytest.mark.parametrize("name", VERTICAL + PIPELINED + DIRECT)
def test_fast_batch_has_one_clone_per_vector_width(tmp_path, name):
    """The default build of a batch function with a fast form carries AVX-512, AVX2 and baseline clones
    behind one ifunc symbol (GCC on x86-64 glibc); -DCAT_NO_TARGET_CLONES builds a single version."""
    if platform.machine() != "x86_64" or not shutil.which("nm"):
        pytest.skip("function multiversioning is emitted for x86-64 only")

    def symbols(*extra: str) -> str:
        lib = cbuild.compile_library(tmp_path / ("one" if extra else "clones"), extra=extra)
        return subprocess.run(["nm", str(lib)], capture_output=True, text=True, check=True).stdout

    clones = symbols()
    for suffix in ("avx512f", "avx2", "default"):
        assert f"cat_{name}_batch.{suffix}" in clones, suffix
    assert re.search(rf" i cat_{name}_batch$", clones, re.M)  # the ifunc the loader resolves
    single = symbols("-DCAT_NO_TARGET_CLONES")
    assert f"cat_{name}_batch." not in single
    assert re.search(rf" T cat_{name}_batch$", single, re.M)


# -- line images, foci, dual parameters, horizon ------------------------------------------------------------

LINE_FUNCTIONS = ("line_image_conic", "line_image_foci")


def test_library_functions():
    assert list(SPECS) == ["sphere_parameters", "perspective_parameters", "spherical_projection",
                           "projection_jacobian", "lift", "line_image_conic", "line_image_axes",
                           "line_image_foci",
                           "dual_parameters", "horizon_radius", "omnidir_parameters", "sphere_from_omnidir",
                           "parabolic_calibration"]
    # 6 functions of points (scalar and _batch), 6 of parameters, 1 fit over a point set: 19 C functions
    assert sum(s.point is not None and s.reduction is None for s in SPECS.values()) == 6
    header = (GEN_DIR / "catadioptric.h").read_text()
    assert len(re.findall(r"^int (cat_\w+)\(.*\);$", header, re.M)) == 19
    assert "int cat_projection_jacobian_batch(double l, double m, size_t n, const double *X, double *J_X, " \
           "double *J_lm, unsigned char *valid);" in header
    assert "int cat_line_image_conic_batch(double l, double m, size_t count, const double *n" in header


def _normals(rng: np.random.Generator, n: int) -> np.ndarray:
    return cube(rng, (n, 3)) * decades(rng, -30, 30, (n, 1))


@pytest.mark.parametrize("name", LINE_FUNCTIONS)
def test_line_functions_c_and_numpy_agree(clib, name):
    ffi, lib = clib
    spec, rng = SPECS[name], np.random.default_rng(7)
    o = spec.outputs[0]
    for l, m in ((0.0, 1.5), (0.37, -2.0), (0.9, 0.25), (1.0, 0.4), (1.0, -1.7)):
        N = _normals(rng, 300)
        status, c_out = cbuild.call_batch(ffi, lib, spec, (l, m), N)
        val, valid = getattr(cnp, name)(l, m, N, return_masks=True)
        assert status == 0 and val.shape == (300, *o.shape) and np.array_equal(c_out["valid"], valid)
        assert _ulp_diff(c_out[o.name], val.reshape(300, o.width)) <= 2, (name, l, m)
        assert np.all(np.isnan(val) == ~valid[:, None, None])
        one_status, one = cbuild.call_scalar(ffi, lib, spec, (l, m), N[0])
        assert (one_status == lib.CAT_OK) == valid[0]
        assert _ulp_diff(np.array(one[o.name]), val[0].ravel()) <= 2


def test_line_image_conic_contains_the_line_image():
    rng = np.random.default_rng(11)
    for l, m in ((0.5, 1.0), (1.0, 0.3), (0.8, -2.0)):
        n = rng.normal(size=3) * 7.0
        C, valid = cnp.line_image_conic(l, m, n, return_masks=True)
        assert valid and C.shape == (3, 3) and np.array_equal(C, C.T)
        e = np.cross(n, rng.normal(size=(50, 3)))  # sphere directions orthogonal to n
        q, _, ok = cnp.spherical_projection(l, m, e)
        Q = np.concatenate([q[ok], np.ones((ok.sum(), 1))], axis=1)
        scale = np.abs(C).max() * (Q**2).sum(axis=1)
        assert np.all(np.abs(np.einsum("ni,ij,nj->n", Q, C, Q)) <= 1e-12 * scale)
    assert cnp.line_image_conic(0.5, 1.0, [0.0, 0.0, 4.0]).tolist() == [[0.25, 0, 0], [0, 0.25, 0],
                                                                         [0, 0, -2.25]]


def _great_circle_images(l: float, m: float, n: np.ndarray, count: int = 6) -> list[list[mpmath.mpf]]:
    """Images (q_x, q_y, 1) under s_{l,m}, at 60 digits, of points of the great circle orthogonal to n (the
    line image by definition), away from the projection centre's direction (|P_z - l| >= 1/4)."""
    with mpmath.workdps(60):
        v = [mpmath.mpf(float(c)) for c in n]
        e1 = [v[1], -v[0], 0] if v[0] != 0 or v[1] != 0 else [1, 0, 0]  # in the plane, horizontal
        e2 = [v[1] * e1[2] - v[2] * e1[1], v[2] * e1[0] - v[0] * e1[2], v[0] * e1[1] - v[1] * e1[0]]
        e1 = [c / mpmath.norm(e1) for c in e1]
        e2 = [c / mpmath.norm(e2) for c in e2]
        out = []
        for j in range(4 * count):
            t = 2 * mpmath.pi * j / (4 * count)
            P = [mpmath.cos(t) * a + mpmath.sin(t) * b for a, b in zip(e1, e2, strict=True)]
            if abs(P[2] - l) >= 0.25 and len(out) < count:
                d = l - P[2]  # s_{l,m}(P) = (l + m)(P_x, P_y)/(l - P_z), |P| = 1
                out.append([(l + m) * P[0] / d, (l + m) * P[1] / d, mpmath.mpf(1)])
        return out


def test_no_zero_conic_flagged_valid(clib):
    """line_image_conic(1, 0.5, (1, 0, 0)) was the zero matrix, flagged valid: at l = 1 the plane through
    the axis images to the line n_x u + n_y v = 0 through the centre, and C_n = n_z K_n vanishes there. Now
    K_n = C_n/n_z is returned where |(l + m) n_z| is below 2^-1022 of max |n_i| (at n_z = 0 the image line
    with the line at infinity). Checked against the definition: the images of the great circle (at 60
    digits) lie on the returned conic, which is never the zero matrix, C and numpy, at l = 1 and elsewhere;
    the axes and foci of the line (it has neither) are reported invalid."""
    ffi, lib = clib
    spec = SPECS["line_image_conic"]
    C, valid = cnp.line_image_conic(1.0, 0.5, [1.0, 0.0, 0.0], return_masks=True)
    assert bool(valid) and C.tolist() == [[0, 0, 1.5], [0, 0, 0], [1.5, 0, 0]]
    status, out = cbuild.call_scalar(ffi, lib, spec, (1.0, 0.5), [1.0, 0.0, 0.0])
    assert status == lib.CAT_OK and out["C"] == C.ravel().tolist()
    rng = np.random.default_rng(4)
    tiny = [0.0, -0.0, 5e-324, -1e-320, 1e-310, -2.0**-1022, 1e-300, -1e-200, 1e-20, 0.3]
    N = [[*c, z] for z in tiny for c in cube(rng, (6, 2)) * decades(rng, -200, 200, (6, 1))]
    N += [[1.0, 0.0, 0.0], [0.0, -3.0, 0.0], [2.0**600, 1.0, 0.0], [1e-300, 1e-300, 0.0]]
    N = np.array(N)
    checked = 0
    for l, m in ((1.0, 0.5), (1.0, -3.0), (1.0, 2.0**-52 - 1), (1 - 2.0**-53, 0.5), (0.6, 1.0), (0.0, 2.0)):
        C, valid = cnp.line_image_conic(l, m, N, return_masks=True)
        _, batch = cbuild.call_batch(ffi, lib, spec, (l, m), N)
        assert valid.all() and batch["valid"].all()
        assert np.array_equal(batch["C"], C.reshape(-1, 9))
        for n, Cn in zip(N, C, strict=True):
            assert np.abs(Cn).max() > 0, (l, m, n)
            with mpmath.workdps(60):
                M = mpmath.matrix([[mpmath.mpf(float(c)) for c in row] for row in Cn])
                scale = max(abs(c) for c in M)
                for q in _great_circle_images(l, m, n):
                    Q = mpmath.matrix(q)
                    residual = (Q.T * M * Q)[0]
                    assert abs(residual) <= 1e-13 * scale * mpmath.norm(Q) ** 2, (l, m, n, q)
                    checked += 1
    assert checked > 1000
    # the image line has no centre, no semi-axes and no foci: invalid, not a number flagged valid
    for name in ("line_image_axes", "line_image_foci"):
        *vals, valid = getattr(cnp, name)(1.0, 0.5, [[1.0, 0.0, 0.0], [0.3, -2.0, 0.0]], return_masks=True)
        assert not valid.any() and all(np.isnan(v).all() for v in vals)
        st, _ = cbuild.call_scalar(ffi, lib, SPECS[name], (1.0, 0.5), [1.0, 0.0, 0.0])
        assert st == lib.CAT_NO_FINITE_IMAGE


def test_dual_parameters_and_horizon_have_no_degenerate_output(clib):
    """The audit of item 4 for the functions of the parameters: where they return a value it is a usable
    one. The dual model (l', m') of every valid (l, m), l = 1 and l + m at its smallest included, is itself
    a valid sphere model (l' in [0, 1], l' + m' != 0: dual_parameters accepts it) unless |l + m| is below
    the rounding of m' = (l + m) - l' (then m' is -l' in doubles, as documented); the horizon
    radius is positive and finite, or a ValueError / CAT_NO_FINITE_IMAGE (an overflow), never 0."""
    ffi, lib = clib
    rng = np.random.default_rng(9)
    ls = [0.0, 1.0, 1 - 2.0**-53, 2.0**-1074, 0.5, *rng.uniform(0, 1, 20)]
    for l in ls:
        for k in (2.0**-52, -(2.0**-52), 1e-300, 1.0, -3.0, 1e300):
            m = k - l
            if l + m == 0:
                continue
            ld, md = cnp.dual_parameters(l, m)
            assert 0 <= ld <= 1, (l, m)
            if ld + md == 0:
                assert abs(l + m) <= math.ulp(ld) / 2, (l, m)
            else:
                cnp.dual_parameters(ld, md)  # a valid model again
            if l == 0:
                continue
            status, out = cbuild.call_scalar(ffi, lib, SPECS["horizon_radius"], (l, m))
            if status == lib.CAT_OK:
                assert 0 < out["radius"][0] < math.inf and out["radius"][0] == cnp.horizon_radius(l, m)
            else:
                assert status == lib.CAT_NO_FINITE_IMAGE
                with pytest.raises(ValueError, match="not finite"):
                    cnp.horizon_radius(l, m)


def test_line_image_foci_are_the_dual_projection():
    rng = np.random.default_rng(12)
    for l, m in ((0.5, 1.0), (0.9, -2.0), (0.2, 0.3)):
        N = _normals(rng, 100)
        F, valid = cnp.line_image_foci(l, m, N, return_masks=True)
        ld, md = cnp.dual_parameters(l, m)
        q, qa, v1, v2 = cnp.spherical_projection(ld, md, N, return_masks=True)
        assert np.array_equal(valid, v1 & v2)
        # both sides are rounded evaluations: near the cone l' r = +-n_z (the image of a parabola's far
        # focus) the condition number l' r/|l' r -+ n_z| amplifies their rounding (seen: 900 ulp at 4e3)
        r = np.linalg.norm(N, axis=1)
        for got, want, sign in ((F[:, 0], q, -1), (F[:, 1], qa, 1)):
            kappa = 1 + ld * r / np.abs(ld * r + sign * N[:, 2])
            err = np.abs(got - want).max(axis=1) / np.abs(want).max(axis=1)
            assert np.all(err[valid] <= 1e-14 * kappa[valid])


def test_line_image_axes_against_conic_and_foci(clib):
    """Centre and semi-axes against two other generated functions: the vertices c +- a e (and, for an
    ellipse, c +- b e') lie on C_n, and the foci are 2 sqrt(a^2 -+ b^2) apart; C and numpy agree."""
    ffi, lib = clib
    spec = SPECS["line_image_axes"]
    rng = np.random.default_rng(21)
    kinds = set()
    for l, m in ((0.5, 1.0), (0.9, -2.0), (0.2, 0.3), (1.0, 0.5)):
        N = rng.normal(size=(200, 3))
        N /= np.linalg.norm(N, axis=1, keepdims=True)
        centre, axes, valid = cnp.line_image_axes(l, m, N, return_masks=True)
        C = cnp.line_image_conic(l, m, N)
        F, fvalid = cnp.line_image_foci(l, m, N, return_masks=True)
        status, c_out = cbuild.call_batch(ffi, lib, spec, (l, m), N)
        assert status == 0 and np.array_equal(c_out["valid"], valid)
        assert _ulp_diff(c_out["centre"], centre) <= 2 and _ulp_diff(c_out["semi_axes"], axes) <= 2
        for i in np.flatnonzero(valid & fvalid):
            n, (a, b) = N[i], axes[i]
            D = l * l - (n[0] ** 2 + n[1] ** 2)
            if abs(D) < 1e-3 or abs(n[2]) < 1e-3:
                continue  # near a parabola or a degenerate conic: ill-conditioned
            e = n[:2] / np.hypot(n[0], n[1])
            e_across = np.array([-e[1], e[0]])
            scale = np.abs(C[i]).max() * (1 + a * a + np.dot(centre[i], centre[i]))
            vertices = [centre[i] + a * e, centre[i] - a * e]
            if D > 0:
                vertices += [centre[i] + b * e_across, centre[i] - b * e_across]
            for p_ in vertices:
                h = np.array([*p_, 1.0])
                assert abs(h @ C[i] @ h) <= 1e-10 * scale, (l, m, n, D)
            gap2 = float(np.sum((F[i, 0] - F[i, 1]) ** 2))  # squared: at l = 1 (circles) a = b, gap 0
            want2 = 4 * (a * a - b * b) if D > 0 else 4 * (a * a + b * b)
            assert abs(gap2 - want2) <= 1e-10 * (a * a + b * b), (l, m, n, D)
            kinds.add("ellipse" if D > 0 else "hyperbola")
    assert kinds == {"ellipse", "hyperbola"}
    # n = e_z: the horizon circle, a = b = |l + m|/l; a parabola: no centre, no axes (invalid, NaN)
    centre, axes = cnp.line_image_axes(0.5, 1.0, [0.0, 0.0, 2.0])
    assert axes.tolist() == [3.0, 3.0] and centre.tolist() == [0.0, 0.0]
    centre, axes, valid = cnp.line_image_axes(0.6, 1.0, [0.6, 0.0, 0.8], return_masks=True)  # |n_xy| = l
    assert not valid and np.isnan(axes).all() and np.isnan(centre).all()


def test_line_functions_invalid_inputs(clib):
    ffi, lib = clib
    for name in LINE_FUNCTIONS:
        spec, fn = SPECS[name], getattr(cnp, name)
        for bad in ([0.0, 0.0, 0.0], [math.nan, 0.0, 1.0], [0.0, math.inf, 1.0]):
            with pytest.raises(ValueError, match=rf"{name}: every point of n must be finite and n != 0"):
                fn(0.5, 1.0, [[1.0, 2.0, 3.0], bad])
        assert cbuild.call_scalar(ffi, lib, spec, (0.5, 1.0), [0, 0, 0])[0] == lib.CAT_NO_FINITE_IMAGE
        status, out = cbuild.call_scalar(ffi, lib, spec, (0.5, 1.0), [math.nan, 0, 1])
        assert status == lib.CAT_NONFINITE_INPUT and all(map(math.isnan, out[spec.outputs[0].name]))
        status, out = cbuild.call_batch(ffi, lib, spec, (0.5, 1.0), np.array([[0, 0, 0], [1, 2, 3.0]]))
        assert status == 0 and out["valid"].tolist() == [False, True]
        for l, m in ((-0.1, 1.0), (1.0 + 2**-52, 1.0), (math.nan, 1.0), (0.5, -0.5), (0.5, math.inf)):
            bad_param = rf"{name}: (invalid parameters|parameter [lm] must be finite)"
            with pytest.raises(ValueError, match=bad_param):
                fn(l, m, [1.0, 2.0, 3.0])
            assert cbuild.call_scalar(ffi, lib, spec, (l, m), [1, 2, 3])[0] == lib.CAT_INVALID_PARAMETERS
    # n_z = 0 at l = 1: a parabola
    F, valid = cnp.line_image_foci(1.0, 1.0, [[1.0, 2.0, 0.0], [1.0, 2.0, 4.0]], return_masks=True)
    assert valid.tolist() == [False, True] and np.isnan(F[0]).all()
    assert F[1].tolist() == [[-0.5, -1], [-0.5, -1]]
    assert cbuild.call_scalar(ffi, lib, SPECS["line_image_foci"], (1.0, 1.0), [1, 2, 0])[0] == 2
    for name in ("dual_parameters", "horizon_radius"):
        for l, m in ((-0.1, 1.0), (1.5, 1.0), (math.nan, 1.0), (0.5, -0.5), (0.5, math.inf)):
            with pytest.raises(ValueError, match=rf"{name}: "):
                getattr(cnp, name)(l, m)
            assert cbuild.call_scalar(ffi, lib, SPECS[name], (l, m))[0] == lib.CAT_INVALID_PARAMETERS
    with pytest.raises(ValueError, match="no finite horizon"):
        cnp.horizon_radius(0.0, 1.0)
    assert cbuild.call_scalar(ffi, lib, SPECS["horizon_radius"], (0.0, 1.0))[0] == lib.CAT_INVALID_PARAMETERS
    assert cbuild.call_scalar(ffi, lib, SPECS["horizon_radius"], (0.5, 1.0)) == (0, {"radius": [3.0]})
    assert cbuild.call_scalar(ffi, lib, SPECS["dual_parameters"], (0.0, 2.0)) == (0, {"l_dual": [1.0],
                                                                                       "m_dual": [1.0]})
    assert cnp.horizon_radius(1.0, -3.0) == 2.0 and cnp.dual_parameters(1.0, 0.5) == (0.0, 1.5)


def test_generator_refuses_wrong_focus():
    spec = SPECS["line_image_foci"]
    good = spec.outputs[0].branches[-1]
    wrong = (good.exprs[0], good.exprs[1], -good.exprs[2], good.exprs[3])  # a sign error in the second focus
    out = Output("F", "wrong", (Branch(sp.true, wrong, good.proofs),), size=4, shape=(2, 2))
    bad = FunctionSpec(spec.name, spec.summary, spec.doc, spec.claims, spec.params, spec.checks, (out,),
                       spec.point, spec.locals, spec.point_nonzero)
    with pytest.raises(RefusedError, match=r"line_image_foci: F, branch 1 .* not proved .*: fails"):
        verify(bad)
