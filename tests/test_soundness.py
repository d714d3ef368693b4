"""Soundness of the verdicts: each class of defect that once let a wrong formula hold, or a right one fail.

Every test here shows the engine *rejecting* something wrong (and, beside it, accepting the right form), so
that a regression of the rule shows up as a failing test, not as a changed snapshot.
"""

from __future__ import annotations

import random

import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from proofs.errata.checker import CheckError, check, verdict_word
from proofs.kernel import symbols as S
from proofs.kernel.domains import PLANE_POINT, UNIT_N, domain
from proofs.kernel.engine import (
    FAILS,
    HOLDS,
    HOLDS_GENERICALLY,
    IMAGINARY_CONVENTION,
    IMAGINARY_NOTE,
    NOT_SHOWN_REAL_CONVENTION,
    REAL_POINT_TRIES,
    ComplexReading,
    Undefined,
    WitnessDisagreement,
    decide,
    exact_zero,
    recheck,
    spot_check,
)
from proofs.kernel.registry import QUANTITIES

eps, l, m, nz = S.eps, S.l, S.m, S.nz


def q(name):
    return QUANTITIES[name]


# -- 1. roots of a radicand of unknown sign ------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "tex"),
    [
        # |sqrt(m)|^2 / m is -1 for m < 0: minus the radius there
        ("horizon.radius", r"\frac{|l+m|}{l}\cdot\frac{|\sqrt{m}|^2}{m}"),
        # the radicand is negative everywhere: sqrt - |sqrt| is imaginary, not 0
        (
            "theorem1.hyperbolic.l",
            r"\frac{2\epsilon}{1+\epsilon^2}+\sqrt{2\epsilon-\epsilon^2-2}-|\sqrt{2\epsilon-\epsilon^2-2}|",
        ),
    ],
)
def test_root_of_unknown_sign_is_not_taken_non_negative(name, tex):
    v = check(name, tex)
    assert v.verdict == FAILS, v.certificate.detail
    assert recheck(v.certificate, q(name).domain)
    point = v.certificate.data["point"]
    assert q(name).domain.contains(point)


def test_equal_formulas_get_equal_verdicts():
    """|sqrt(R)| and sqrt(|R|) are the same real number. The foci of diag(alpha, beta, -1) on the x axis are
    real where R = 1/alpha - 1/beta >= 0: there both forms equal them (where R < 0 the quantity is not
    real, and no counterexample is taken there). The reversed radicand is imaginary there: it fails."""
    forms = [
        r"(\pm|\sqrt{\alpha^{-1}-\beta^{-1}}|,0,1)",
        r"(\pm\sqrt{|\alpha^{-1}-\beta^{-1}|},0,1)",
        r"(\pm\sqrt{\alpha^{-1}-\beta^{-1}},0,1)",
    ]
    assert [check("appendix1.diag_foci", f).verdict for f in forms] == [HOLDS] * 3
    wrong = check("appendix1.diag_foci", r"(\pm\sqrt{\beta^{-1}-\alpha^{-1}},0,1)")
    assert wrong.verdict == FAILS
    point = wrong.certificate.data["point"]
    assert 1 / point[S.alpha] - 1 / point[S.beta] > 0  # a point where the quantity is real


def test_root_of_a_radicand_proven_positive_is_rewritten():
    # on 0 < l < 1, 1 - l^2 > 0: |sqrt(1 - l^2)| = sqrt(1 - l^2)
    assert check("line_image.foci", r"((l+m)n_x, (l+m)n_y, (-1)^i|\sqrt{1-l^2}|-n_z)").verdict == HOLDS


@pytest.mark.parametrize(
    "tex",
    [
        # sqrt(1 - eps^2) is imaginary on the whole domain (eps > 1); sympy cancels it while parsing
        r"\frac{2\epsilon}{\sqrt{1-\epsilon^2}^2+2\epsilon^2}",
        r"\frac{2\epsilon\sqrt{1-\epsilon^2}}{\sqrt{1-\epsilon^2}(1+\epsilon^2)}",
        # sqrt(-eps) of eps > 0: sympy's I*sqrt(eps) must not hide the negative radicand
        r"\frac{2\epsilon}{1+\epsilon^2}+\sqrt{\sqrt{2}-\epsilon-\sqrt{2}}^2+\epsilon",
        # not cancelled: the proof itself takes the imaginary roots
        r"\frac{2\epsilon}{1+\epsilon^2}\cdot\frac{\sqrt{1-\epsilon^2}}{\sqrt{1-\epsilon}\sqrt{1+\epsilon}}",
    ],
)
def test_a_formula_with_an_imaginary_root_holds_only_with_the_convention(tex):
    """Not a real formula anywhere on the domain: it holds in complex arithmetic, and says so."""
    v = check("theorem1.hyperbolic.l", tex)
    assert v.verdict == HOLDS and v.complex_reading is ComplexReading.IMAGINARY_ROOT, v.certificate.detail
    assert IMAGINARY_CONVENTION in v.convention and IMAGINARY_NOTE in v.certificate.detail
    assert verdict_word(v) == "holds-with-convention"


def test_the_kernel_names_the_imaginary_roots_its_proof_takes():
    """Without the parser's record of the written roots: the proof's own imaginary root marks the verdict."""
    hyp = q("theorem1.hyperbolic.l")
    cand = hyp.value * sp.sqrt(1 - eps**2) / (sp.sqrt(1 - eps) * sp.sqrt(1 + eps))
    v = decide("equal", hyp.value, cand, hyp.domain)
    assert v.verdict == HOLDS and v.imaginary and IMAGINARY_CONVENTION in v.convention
    real = decide("equal", hyp.value, hyp.value * sp.sqrt(1 + eps**2) / sp.sqrt(1 + eps**2), hyp.domain)
    assert real.verdict == HOLDS and not real.imaginary and real.convention is None


@pytest.mark.parametrize(
    "tex",
    [
        r"\frac{2\epsilon}{1+\epsilon^2}",
        # real where eps >= 5, imaginary for 1 < eps < 5: defined on part of the domain, a real formula there
        r"\frac{2\epsilon\sqrt{\epsilon-5}}{\sqrt{\epsilon-5}(1+\epsilon^2)}",
        # 1 + eps^2 > 0: a real root
        r"\frac{2\epsilon}{\sqrt{1+\epsilon^2}^2}",
    ],
)
def test_a_real_formula_holds_without_the_convention(tex):
    v = check("theorem1.hyperbolic.l", tex)
    assert v.verdict == HOLDS and not v.imaginary and not v.convention
    assert verdict_word(v) == "holds"


def test_a_formula_not_shown_real_anywhere_holds_only_with_the_convention():
    """l - 2 < 0 on 0 <= l <= 1, which the sign rules do not prove (no hypothesis says it): sqrt(l - 2) is
    imaginary at every admissible point tried, so the formula is not shown to be real anywhere."""
    v = check("line_image.foci", r"((l+m)n_x, (l+m)n_y, (-1)^i\sqrt{1-l^2}-n_z+\sqrt{l-2}^2-l+2)")
    assert v.verdict == HOLDS and v.imaginary and verdict_word(v) == "holds-with-convention"
    assert v.convention == NOT_SHOWN_REAL_CONVENTION.format(tries=REAL_POINT_TRIES)
    assert v.complex_reading is ComplexReading.NOT_SHOWN_REAL
    assert IMAGINARY_NOTE not in v.certificate.detail  # nothing imaginary was proven


def test_a_wrong_formula_with_an_imaginary_root_still_fails():
    v = check("theorem1.hyperbolic.l", r"\frac{2\epsilon}{\sqrt{1-\epsilon^2}^2+3\epsilon^2}")
    assert v.verdict == FAILS and not v.imaginary


def test_an_imaginary_root_in_one_member_of_a_pair_is_named():
    """sqrt(l - 1)^2 - l + 1 is 0, with l - 1 < 0 on the whole domain (the hypothesis 1 - l > 0)."""
    v = check("line_image.foci", r"((l+m)n_x, (l+m)n_y, (-1)^i\sqrt{1-l^2}-n_z+\sqrt{l-1}^2-l+1)")
    assert v.verdict == HOLDS and v.imaginary and verdict_word(v) == "holds-with-convention"
    plain = check("line_image.foci", r"((l+m)n_x, (l+m)n_y, (-1)^i\sqrt{1-l^2}-n_z)")
    assert plain.verdict == HOLDS and not plain.imaginary


# -- 2. exact numbers ------------------------------------------------------------------------------------


def test_floats_never_decide():
    assert exact_zero(sp.Float("1e-30")) is None
    assert exact_zero(sp.Rational(1, 10**20)) is False
    assert exact_zero(sp.sqrt(2) * sp.sqrt(3) - sp.sqrt(6)) is True


# -- 3. definedness --------------------------------------------------------------------------------------


def test_formula_undefined_everywhere_is_bad_input():
    d = q("theorem1.hyperbolic.l").domain  # epsilon > 1: epsilon - 1 - |epsilon - 1| = 0
    bad = 1 / (eps - 1 - sp.Abs(eps - 1))
    with pytest.raises(Undefined):
        decide("equal", q("theorem1.hyperbolic.l").value, bad, d)


# -- 4. non-zero scale factors ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "factor"),
    [("line_image.conic", nz), ("line_image.conic", l + m), ("line_image.center", sp.Abs(nz) + nz)],
)
def test_scale_factor_that_vanishes_is_not_holds(name, factor):
    Q = q(name)
    cand = Q.value.applyfunc(lambda e: e * factor)
    v = decide(Q.relation, Q.value, cand, Q.domain)
    assert v.verdict == HOLDS_GENERICALLY, v.certificate.detail
    point = v.certificate.data["degenerate_point"]
    assert Q.domain.contains(point)
    assert all(sp.radsimp(e.xreplace(point)) == 0 for e in cand)  # the candidate is the zero vector there
    assert any(sp.radsimp(e.xreplace(point)) != 0 for e in Q.value)


@pytest.mark.parametrize("factor", [sp.Integer(-3), 1 + l, sp.Rational(1, 7) * (2 - l)])
def test_scale_factor_proven_non_zero_holds(factor):
    Q = q("line_image.conic")
    assert decide(Q.relation, Q.value, Q.value.applyfunc(lambda e: e * factor), Q.domain).verdict == HOLDS


def test_degenerate_point_on_a_lower_dimensional_set_is_found():
    """n_z = 0 has measure zero: it is reached by pinning n_z and sampling the rest of the unit sphere."""
    d = domain("unit normal", UNIT_N)
    v = decide("proportional", [S.nx, S.ny, nz], [nz * S.nx, nz * S.ny, nz**2], d)
    assert v.verdict == HOLDS_GENERICALLY
    assert v.certificate.data["degenerate_point"][nz] == 0


# -- 5. labelled pairs -----------------------------------------------------------------------------------


def test_labelled_pair_swapped_fails_unlabelled_holds():
    x, y = S.x, S.y
    s = sp.sqrt(x**2 + y**2)
    pair, swapped = ([x, s], [x, -s]), ([x, -s], [x, s])
    assert decide("same_pair", pair, swapped, PLANE_POINT).verdict == HOLDS
    v = decide("same_pair", pair, swapped, PLANE_POINT, labelled=True)
    assert v.verdict == FAILS and v.labelling == "labels swapped"
    assert recheck(v.certificate, PLANE_POINT)
    assert decide("same_pair", pair, pair, PLANE_POINT, labelled=True).verdict == HOLDS


def test_lemma2_pairs_carry_the_papers_label():
    """R'_i = (x, y, (-1)^i sqrt(x^2 + y^2)) as the paper defines it; the swapped reading is refused."""
    assert q("lemma2.R_prime").labelled
    assert check("lemma2.R_prime", r"(x, y, (-1)^i\sqrt{x^2+y^2})").verdict == HOLDS
    v = check("lemma2.R_prime", r"(x, y, -(-1)^i\sqrt{x^2+y^2})")
    assert v.verdict == FAILS and v.labelling == "labels swapped"


# -- 6. the second witness -------------------------------------------------------------------------------


def test_witness_that_disagrees_is_an_error():
    with pytest.raises(WitnessDisagreement):
        spot_check(PLANE_POINT, [S.x**2 + 1], random.Random(1))
    assert "max |residual|" in spot_check(
        PLANE_POINT, [(S.x + S.y) ** 2 - S.x**2 - 2 * S.x * S.y - S.y**2], random.Random(1)
    )


@pytest.mark.parametrize(
    "tex",
    [
        r"\frac{1}{\epsilon-1-|\epsilon-1|}",
        # the factor cancels when sympy evaluates it, but the formula as written is 0/0 wherever epsilon > 1
        r"\frac{2\epsilon}{1+\epsilon^2}\cdot\frac{\epsilon-1-|\epsilon-1|}{\epsilon-1-|\epsilon-1|}",
    ],
)
def test_check_maps_undefined_to_bad_input(tex):
    with pytest.raises(CheckError, match="undefined"):
        check("theorem1.hyperbolic.l", tex)


# -- roots as written, as a hostile user writes them ----------------------------------------------------


@settings(max_examples=25, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(
    p=st.integers(-40, 4),
    q=st.integers(1, 4),
    cancel=st.sampled_from(
        [r"\sqrt{{{r}}}^2", r"\sqrt{{{r}}}\sqrt{{{r}}}", r"\frac{{\sqrt{{{r}}}^4}}{{{r}}}"]
    ),
)
def test_a_cancelled_root_of_a_radicand_negative_on_the_domain_is_never_plain_holds(p, q, cancel):
    """c - eps < 0 for every eps > 1 when c = p/q <= 1: the formula l + (root of c - eps)^2 - (c - eps),
    which sympy cancels to l while parsing, is not real anywhere on the hyperbola's domain."""
    c = sp.Rational(p, q)
    if c > 1:
        return
    r = f"\\frac{{{p}}}{{{q}}}-\\epsilon"
    tex = r"\frac{2\epsilon}{1+\epsilon^2}+" + cancel.format(r=r) + f"-({r})"
    v = check("theorem1.hyperbolic.l", tex)
    assert v.verdict == HOLDS, (tex, v.certificate.detail)
    assert v.imaginary and verdict_word(v) == "holds-with-convention", tex
