"""The independent checker accepts the engine's certificates and rejects forged ones, naming the check."""

from __future__ import annotations

import ast
import copy
from pathlib import Path

import pytest
import sympy as sp

from proofs.errata.checker import check
from proofs.errata.report import independent_recheck
from proofs.kernel import independent as I
from proofs.kernel import symbols as S
from proofs.kernel.domains import LAMBDA, PLANE_POINT, UNIT_N, domain
from proofs.kernel.engine import decide
from proofs.kernel.registry import CLAIMS

HYPERBOLIC_L = "theorem1.hyperbolic.l"
RIGHT, WRONG = r"\frac{2\epsilon}{1+\epsilon^2}", r"\frac{2\epsilon}{1-\epsilon^2}"


@pytest.fixture(scope="module")
def verdicts() -> dict[str, object]:
    out = {
        cid: CLAIMS[cid].run()
        for cid in (
            "line_image.two_routes",  # proportional, a domain relation
            "theorem1.corollary1.orthogonal_horizons",  # a Groebner basis
            "lemma4.foci_on_dual_line_image",  # aux symbols and a Groebner basis
            "lemma2.step3.two_solutions",  # a pair, labels swapped, aux symbols
            "point_images.hyperbolic.infinity",  # three aux symbols
        )
    }
    out["right"] = check(HYPERBOLIC_L, RIGHT)
    out["wrong"] = check(HYPERBOLIC_L, WRONG)
    return out


def test_real_certificates_recheck(verdicts):
    assert verdicts["right"].verdict == "holds" and verdicts["wrong"].verdict == "fails"
    for name, v in verdicts.items():
        r = I.recheck_verdict(v)
        assert r.ok, (name, r.reason)


def test_explicit_sides_api(verdicts):
    v = verdicts["line_image.two_routes"]
    relation, derived, candidate, dom = v.inputs
    assert I.recheck(relation, derived, candidate, dom, v).ok
    # the same certificate for other sides: the recomputed residuals differ
    r = I.recheck(relation, derived, 2 * derived + sp.ones(*derived.shape), dom, v)
    assert not r.ok and r.reason.startswith("residuals")


def _forged_holds(wrong, relations, cofactors, rewritten=None, numerators=None):
    """A holds verdict for the false identity 2eps/(1-eps^2) = 2eps/(1+eps^2), honest residuals."""
    relation, a, b, _ = wrong.inputs
    res = I.residuals(relation, a, b)
    num = sp.expand(sp.fraction(sp.together(res[0]))[0])
    v = copy.deepcopy(wrong)
    v.verdict = "holds"
    v.certificate.kind = "ideal-reduction"
    v.certificate.data = {
        "residuals": res,
        "rewritten": rewritten if rewritten is not None else res,
        "numerators": numerators if numerators is not None else [num],
        "relations": relations,
        "basis": relations,
        "cofactors": cofactors,
        "aux": [],
        "domain_relations": [],
        "groebner": False,
    }
    return v, num


def test_false_side_relation_rejected(verdicts):
    relation, a, b, _ = verdicts["wrong"].inputs
    num = sp.expand(sp.fraction(sp.together(I.residuals(relation, a, b)[0]))[0])
    assert num == -4 * S.eps**3
    v, _ = _forged_holds(verdicts["wrong"], [-4 * S.eps**3], [[sp.Integer(1)]])
    # the forged certificate is internally consistent: numerator = 1 * (-4 eps^3)
    assert sp.expand(num - 1 * (-4 * S.eps**3)) == 0
    r = I.recheck_verdict(v)
    assert not r.ok and r.reason.startswith("side relations") and "-4*epsilon**3" in r.reason


def test_rewriting_replaced_by_zero_rejected(verdicts):
    v, _ = _forged_holds(verdicts["wrong"], [], [[]], rewritten=[sp.S.Zero], numerators=[sp.S.Zero])
    r = I.recheck_verdict(v)
    assert not r.ok and r.reason.startswith("rewriting")


def test_residuals_replaced_by_zero_rejected(verdicts):
    v = copy.deepcopy(verdicts["line_image.two_routes"])
    d = v.certificate.data
    d.update(residuals=[sp.S.Zero], rewritten=[sp.S.Zero], numerators=[sp.S.Zero])
    d["cofactors"] = [[sp.S.Zero] * len(d["basis"])]
    r = I.recheck_verdict(v)
    assert not r.ok and r.reason.startswith("residuals")


@pytest.mark.parametrize("name", ["line_image.two_routes", "lemma4.foci_on_dual_line_image"])
def test_altered_cofactor_rejected(verdicts, name):
    v = copy.deepcopy(verdicts[name])
    qs = v.certificate.data["cofactors"]
    k = next(i for i, q in enumerate(qs) if q)
    qs[k][0] = qs[k][0] + 1
    r = I.recheck_verdict(v)
    assert not r.ok and r.reason.startswith("cofactors")


def test_non_polynomial_cofactor_rejected(verdicts):
    v = copy.deepcopy(verdicts["line_image.two_routes"])
    qs = v.certificate.data["cofactors"]
    qs[0][0] = qs[0][0] + 1 / S.nx - 1 / S.nx + sp.sqrt(2) - sp.sqrt(2) + 1 / (1 + S.nx)
    r = I.recheck_verdict(v)
    assert not r.ok and r.reason.startswith("cofactors") and "not a polynomial" in r.reason


def test_altered_groebner_basis_rejected(verdicts):
    v = copy.deepcopy(verdicts["theorem1.corollary1.orthogonal_horizons"])
    d = v.certificate.data
    assert d["groebner"]
    d["basis"] = [*d["basis"], S.nx]
    d["cofactors"] = [[*q, sp.S.Zero] for q in d["cofactors"]]
    r = I.recheck_verdict(v)
    assert not r.ok and r.reason.startswith("basis")


def test_aux_foreign_to_the_residuals_rejected(verdicts):
    v = copy.deepcopy(verdicts["point_images.hyperbolic.infinity"])
    d = v.certificate.data
    s0 = v.inputs[3].order[0]
    t = sp.Symbol("forged")
    rel = sp.expand(t**2 - (s0 + 7))
    n_aux = len(d["aux"])
    d["aux"] = [*d["aux"], (t, s0 + 7)]
    d["relations"] = d["relations"][:n_aux] + [rel] + d["relations"][n_aux:]
    d["basis"] = list(d["relations"])
    d["cofactors"] = [q[:n_aux] + [sp.S.Zero] + q[n_aux:] for q in d["cofactors"]]
    r = I.recheck_verdict(v)
    assert not r.ok and r.reason.startswith("roots"), r.reason


def test_pair_member_forgery_rejected(verdicts):
    v = copy.deepcopy(verdicts["lemma2.step3.two_solutions"])
    assert v.certificate.data["labelling"] == "labels swapped"
    v.certificate.data["labelling"] = "as labelled"
    r = I.recheck_verdict(v)
    assert not r.ok and r.reason.startswith("residuals") and "pair member 1" in r.reason


def test_counterexample_off_the_domain_rejected(verdicts):
    v = copy.deepcopy(verdicts["wrong"])
    v.certificate.data["point"][S.eps] = sp.Rational(1, 2)  # the sides still differ, but epsilon > 1
    r = I.recheck_verdict(v)
    assert not r.ok and r.reason.startswith("counterexample point") and "epsilon - 1" in r.reason


def test_counterexample_off_a_side_relation_rejected():
    d = domain("unit normal", UNIT_N)
    v = decide("equal", S.nx**2 + S.ny**2, sp.Integer(1), d)
    assert v.verdict == "fails" and I.recheck_verdict(v).ok
    v = copy.deepcopy(v)
    v.certificate.data["point"] = {S.nx: sp.Integer(1), S.ny: sp.Integer(1), S.nz: sp.Integer(1)}
    r = I.recheck_verdict(v)
    assert not r.ok and r.reason.startswith("counterexample point") and "relation" in r.reason


def test_counterexample_where_the_sides_agree_rejected():
    d = domain("lambda", LAMBDA)
    v = decide("equal", S.lam**2, S.lam, d)
    assert v.verdict == "fails" and I.recheck_verdict(v).ok
    v = copy.deepcopy(v)
    v.certificate.data["point"] = {S.lam: sp.Integer(1)}
    r = I.recheck_verdict(v)
    assert not r.ok and r.reason.startswith("counterexample values")


def test_pair_counterexample_matching_with_labels_swapped():
    d = domain("lambda", LAMBDA)
    v = decide("same_pair", (S.lam, sp.Integer(2)), (sp.Integer(2), S.lam**2), d)
    assert v.verdict == "fails" and I.recheck_verdict(v).ok
    v = copy.deepcopy(v)
    v.certificate.data["point"] = {S.lam: sp.Integer(1)}  # (1, 2) against (2, 1): the same unordered pair
    r = I.recheck_verdict(v)
    assert not r.ok and r.reason.startswith("counterexample values") and "swapped" in r.reason
    v = copy.deepcopy(v)  # a fresh object: re-check results are cached per certificate object
    v.certificate.data["labelled"] = True  # an ordered pair: failing as labelled is enough
    assert I.recheck_verdict(v).ok


def test_verdict_without_inputs_and_unproven():
    v = copy.deepcopy(check(HYPERBOLIC_L, RIGHT))
    v.inputs = None
    assert I.recheck_verdict(v).reason.startswith("inputs")
    v = copy.deepcopy(check(HYPERBOLIC_L, RIGHT))
    v.verdict = "unproven"
    assert not I.recheck_verdict(v).ok


def test_report_counts_certificates(verdicts):
    forged = copy.deepcopy(verdicts["wrong"])
    forged.certificate.data["point"] = {S.eps: sp.Integer(2), S.p: sp.Integer(-1)}  # p > 0 violated
    results = [
        {"id": "a", "_verdict": verdicts["right"]},
        {"id": "b", "_verdict": forged},
        {"id": "c", "verdict": "definition"},  # no certificate: skipped
        {"id": "d", "_verdict": verdicts["right"]},  # shared verdict: counted, re-checked once
    ]
    done, total, failing = independent_recheck(results)
    assert (done, total) == (2, 3)
    assert len(failing) == 1 and failing[0].startswith("b: counterexample point")


def test_imports_no_engine_decision_code():
    tree = ast.parse(Path(I.__file__).read_text())
    banned = {
        "proofs.kernel.engine", "proofs.errata.checker", "proofs.errata.catalog", "proofs.kernel.registry"
    }
    modules = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            modules |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = ("proofs." if node.level else "") + (node.module or "")
            modules.add(base)
            modules |= {f"{base}.{a.name}".replace("..", ".") for a in node.names}
    assert not modules & banned, modules & banned
    assert not any(m.split(".")[-1] in {"engine", "checker", "catalog", "registry"} for m in modules)


def test_holds_generically_and_its_degenerate_point():
    v = decide("proportional", [S.x, S.y], [S.x * S.y, S.y**2], PLANE_POINT)
    assert v.verdict == "holds-generically" and "degenerate_point" in v.certificate.data
    assert I.recheck_verdict(v).ok
    v = copy.deepcopy(v)
    v.certificate.data["degenerate_point"] = {S.x: sp.Integer(3), S.y: sp.Integer(4)}
    r = I.recheck_verdict(v)
    assert not r.ok and r.reason.startswith("degenerate point")


def test_time_bounds_nest():
    import time

    def busy(seconds: float) -> None:
        t0 = time.monotonic()
        while time.monotonic() - t0 < seconds:
            pass

    with pytest.raises(I._Timeout), I._time_bound(0.2), I._time_bound(5):
        busy(2)  # the outer bound fires inside the inner one
    t0 = time.monotonic()
    with pytest.raises(I._Timeout), I._time_bound(0.4):
        with pytest.raises(I._Timeout), I._time_bound(0.1):
            busy(2)
        busy(2)  # the outer bound is in force again after the inner one
    assert time.monotonic() - t0 < 1.0


def test_factor_keys_kept_per_domain():
    """The roots' factors are kept per process by (expression, relations, order): the radicand 1 - n_z^2
    on a domain without the relation n_x^2 + n_y^2 + n_z^2 = 1 has only its own factors, where on the unit
    normals its normal form n_x^2 + n_y^2 adds one; neither answer may be served for the other."""
    import dataclasses

    e = 1 - S.nz**2
    I._FACTOR_KEYS.clear()
    sphere = domain("unit normal", UNIT_N)
    free = dataclasses.replace(sphere, relations=())
    on_sphere = I._Roots([sp.sqrt(e)], sphere).factors
    off_sphere = I._Roots([sp.sqrt(e)], free).factors
    assert off_sphere < on_sphere and S.nx**2 + S.ny**2 in on_sphere
    I._FACTOR_KEYS.clear()
    assert I._Roots([sp.sqrt(e)], free).factors == off_sphere
    assert I._Roots([sp.sqrt(e)], sphere).factors == on_sphere
