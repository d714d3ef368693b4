"""The engine decides correctly, and its certificates re-check independently."""

from __future__ import annotations

import random

import pytest
import sympy as sp

from proofs.kernel import symbols as S
from proofs.kernel.domains import PLANE_POINT, SPHERE_LM, UNIT_N, domain
from proofs.kernel.engine import decide, recheck

x, y = S.x, S.y
s = sp.sqrt(x**2 + y**2)


def test_identity_with_radical_holds_and_rechecks():
    v = decide("equal", (s - x) * (s + x), y**2, PLANE_POINT)
    assert v.verdict == "holds"
    assert v.certificate.kind == "ideal-reduction"
    assert recheck(v.certificate, PLANE_POINT)


def test_wrong_identity_fails_with_exact_counterexample():
    v = decide("equal", (s - x) * (s + x), y**2 + 1, PLANE_POINT)
    assert v.verdict == "fails"
    pt = v.certificate.data["point"]
    assert all(isinstance(val, sp.Rational) for val in pt.values())
    # the two sides really differ there, by exact rational arithmetic
    assert ((s - x) * (s + x) - y**2 - 1).xreplace(pt) != 0
    assert recheck(v.certificate, PLANE_POINT)


def test_tampered_certificate_is_rejected():
    v = decide("equal", (s - x) * (s + x), y**2, PLANE_POINT)
    cert = v.certificate
    cert.data["cofactors"] = [[c + 1 for c in qs] for qs in cert.data["cofactors"]]
    assert not recheck(cert, PLANE_POINT)


def test_proportional_and_pair():
    assert decide("proportional", [x, y, s], [2 * x, 2 * y, 2 * s], PLANE_POINT).holds
    assert decide("proportional", [x, y, s], [x, y, -s], PLANE_POINT).verdict == "fails"
    v = decide("same_pair", ([x, s], [x, -s]), ([3 * x, -3 * s], [x, s]), PLANE_POINT)
    assert v.holds and v.labelling == "labels swapped"
    assert decide("same_pair", ([x, s], [x, -s]), ([x, 2 * s], [x, s]), PLANE_POINT).verdict == "fails"


def test_absolute_value_is_not_assumed_positive():
    assert decide("equal", sp.Abs(x), x, PLANE_POINT).verdict == "fails"
    assert decide("equal", sp.Abs(x) ** 2, x**2, PLANE_POINT).holds


def test_side_relation_unit_normal():
    d = domain("unit normal", UNIT_N)
    assert decide("equal", sp.sqrt(1 - S.nz**2), sp.sqrt(S.nx**2 + S.ny**2), d).holds
    assert decide("equal", sp.sqrt(1 - S.nz**2), sp.sqrt(S.nx**2 + 2 * S.ny**2), d).verdict == "fails"


def test_unproven_when_out_of_budget():
    # a true but heavy identity with a budget far too small: never 'holds', never 'fails'
    e = sp.expand((x + y + s) ** 12)
    v = decide("equal", e, (x + y + s) ** 12, PLANE_POINT, budget=0.001, tries=0)
    assert v.verdict == "unproven"


def test_samplers_satisfy_relations():
    rng = random.Random(1)
    d = domain("n and lm", UNIT_N, SPHERE_LM)
    for _ in range(20):
        pt = d.sample(rng)
        d.check_point(pt)
        assert sp.sqrt(1 - pt[S.l] ** 2).is_Rational
        assert sp.sqrt(pt[S.nx] ** 2 + pt[S.ny] ** 2).is_Rational


@pytest.mark.parametrize("relation", ["equal", "proportional"])
def test_shape_mismatch_is_an_error(relation):
    with pytest.raises(ValueError):
        decide(relation, [x, y], [x, y, 1], PLANE_POINT)


def test_normal_forms_and_hypothesis_signs_kept_per_domain():
    """Algebraiser._nf and ._sign are kept per process by (expression, the domain's relations or
    hypotheses, generators): the same polynomial on a domain without the relation n_x^2 + n_y^2 + n_z^2 = 1
    is its own normal form, and a factor is positive only on a domain that states it; no answer may be
    served for another domain."""
    import dataclasses

    from proofs.kernel import engine as E

    sphere = domain("unit normal", UNIT_N)
    free = dataclasses.replace(sphere, relations=(), positive=())
    stated = dataclasses.replace(sphere, positive=(1 - S.nz,))
    e = S.nx**2 + S.ny**2 + S.nz**2
    for first, second in ((sphere, free), (free, sphere)):
        E._NORMAL_FORMS.clear()
        E._HYPOTHESIS_SIGNS.clear()
        out = {d.name + str(d.relations): E.Algebraiser(d)._nf(e) for d in (first, second)}
        assert out == {sphere.name + str(sphere.relations): 1, free.name + "()": e}
    for first, second in ((stated, free), (free, stated)):
        E._HYPOTHESIS_SIGNS.clear()
        signs = [E.Algebraiser(d)._sign(2 - 2 * S.nz) for d in (first, second)]
        assert signs == ([1, 0] if first is stated else [0, 1])
