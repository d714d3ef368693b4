"""Optical witness: rays reflected off the real mirrors agree with the *derived* sphere model.

The sphere model here is the symbolic s_{l,m} of proofs.paper.sec3_lemma2_sphere_equivalence with (l, m) from
Theorem 1's derivation, evaluated at 50 digits; the ray trace knows nothing of either.
"""

from __future__ import annotations

import random

import mpmath
import numpy as np
import pytest
import sympy as sp

from codegen import cbuild
from codegen.functions import spec
from codegen.gen import catadioptric_np as cnp
from proofs.kernel import symbols as S
from proofs.paper.sec3_lemma2_sphere_equivalence import spherical_projection_pair
from proofs.paper.sec3_theorem1_projective_equivalence import sphere_parameters
from proofs.witnesses import optics

CASE_SEED = {"elliptic": 1, "parabolic": 2, "hyperbolic": 3, "perspective": 4}


def _model(case: str):
    l_, m_ = sphere_parameters(case)
    P1, _ = spherical_projection_pair(l_, m_)
    args = [S.x, S.y, S.z, S.eps, S.p, S.f]
    return sp.lambdify(args, [P1[0] / P1[2], P1[1] / P1[2]], modules="mpmath")


@pytest.mark.parametrize("case", ["elliptic", "parabolic", "hyperbolic", "perspective"])
def test_trace_matches_derived_sphere_model(case):
    rng = random.Random(CASE_SEED[case])
    model = _model(case)
    worst = mpmath.mpf(0)
    with mpmath.workdps(50):
        for _ in range(6):
            eps = {"elliptic": rng.uniform(0.1, 0.9), "hyperbolic": rng.uniform(1.1, 4), "parabolic": 1}.get(
                case, 1
            )
            p = mpmath.mpf(rng.uniform(0.2, 2))
            f = mpmath.mpf(rng.uniform(0.2, 2))
            mirror = optics.PlanarMirror(f) if case == "perspective" else optics.ConicMirror(eps, 2 * p)
            for X in optics.random_scene_points(rng, 5, mirror):
                traced = optics.trace(mirror, X).image
                u, v = model(X[0], X[1], X[2], mpmath.mpf(eps), p, f)
                scale = 1 + abs(traced[0]) + abs(traced[1])
                worst = max(worst, (abs(u - traced[0]) + abs(v - traced[1])) / scale)
    print(f"{case}: worst relative disagreement trace vs derived model = {mpmath.nstr(worst, 3)}")
    assert worst < mpmath.mpf(10) ** -40


@pytest.fixture(scope="module")
def clib(tmp_path_factory):
    return cbuild.load(cbuild.compile_library(tmp_path_factory.mktemp("optics_c")))


@pytest.mark.parametrize("case", ["elliptic", "parabolic", "hyperbolic", "perspective"])
def test_generated_code_matches_the_ray_trace(case, clib):
    """The generated functions (numpy and C): (l, m) from sphere_parameters / perspective_parameters, then
    spherical_projection, against rays reflected off the mirror at 50 digits (no formula of the paper)."""
    ffi, lib = clib
    rng = random.Random(CASE_SEED[case] + 10)
    worst = 0.0
    for _ in range(4):
        eps = {"elliptic": rng.uniform(0.1, 0.9), "hyperbolic": rng.uniform(1.1, 4), "parabolic": 1.0}.get(
            case, 1.0
        )
        p, f = rng.uniform(0.2, 2), rng.uniform(0.2, 2)
        if case == "perspective":
            mirror, (l_, m_) = optics.PlanarMirror(f), cnp.perspective_parameters(f)
        else:
            mirror, (l_, m_) = optics.ConicMirror(eps, 2 * p), cnp.sphere_parameters(eps, p)
        with mpmath.workdps(50):
            pts = list(optics.random_scene_points(rng, 8, mirror))
            traced = [optics.trace(mirror, X).image for X in pts]
        X = np.array([[float(c) for c in P] for P in pts])
        q, _, valid = cnp.spherical_projection(l_, m_, X)
        _, c_out = cbuild.call_batch(ffi, lib, spec("spherical_projection"), (l_, m_), X)
        assert valid.all() and c_out["valid"].all()
        for got in (q, c_out["q"]):
            for (u, v), t in zip(got, traced, strict=True):
                scale = 1 + abs(float(t[0])) + abs(float(t[1]))
                worst = max(worst, (abs(u - float(t[0])) + abs(v - float(t[1]))) / scale)
    print(f"{case}: worst relative disagreement generated code vs ray trace = {worst:.2e}")
    assert worst < 1e-13
