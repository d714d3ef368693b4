"""Line images and duality: derived objects, wrong formulas rejected, numeric witness."""

from __future__ import annotations

import random

import mpmath
import sympy as sp

from proofs.kernel import symbols as S
from proofs.kernel.engine import decide, recheck
from proofs.kernel.registry import QUANTITIES
from proofs.paper.sec3p2_line_images import D_N, conic, foci


def test_conic_entry_with_l_squared_replaced_by_l_fails():
    C = conic()
    wrong = C.copy()
    wrong[0, 0] = C[0, 0].subs(S.l**2, S.l)
    v = decide("proportional", C, wrong, D_N)
    assert v.verdict == "fails"
    assert recheck(v.certificate, D_N)


def test_printed_appendix_foci_form_holds():
    # Appendix 1, last line: f_i = ((l+m) n_x, (l+m) n_y, (-1)^i sqrt(1-l^2) - n_z)
    from proofs.errata.checker import check

    v = check("line_image.foci", r"((l+m)n_x, (l+m)n_y, (-1)^i\sqrt{1-l^2}-n_z)")
    assert v.verdict == "holds"
    # Eq. (3) as converted: the radical covers n_z -> not the foci
    v = check("line_image.foci", r"((l+m)n_x, (l+m)n_y, (-1)^i\sqrt{1-l^2-n_z})")
    assert v.verdict == "fails"


def _fit_conic(points: list[tuple[mpmath.mpf, mpmath.mpf]]) -> mpmath.matrix:
    rows = [[u * u, u * v, v * v, u, v, 1] for u, v in points]
    A = mpmath.matrix(rows)
    # null vector of the 5x6 system via the last right-singular vector
    _, _, V = mpmath.svd_r(A, full_matrices=True)
    c = V[V.rows - 1, :]
    return mpmath.matrix([[c[0], c[1] / 2, c[3] / 2], [c[1] / 2, c[2], c[4] / 2], [c[3] / 2, c[4] / 2, c[5]]])


def test_numeric_witness_random_lines():
    """Project points of random 3D lines at 50 digits, fit the conic, compare with C_n and its foci."""
    rng = random.Random(5)
    syms = [S.l, S.m, S.nx, S.ny, S.nz]
    Cf = sp.lambdify(syms, conic(), modules="mpmath")
    Ff = [sp.lambdify(syms, F, modules="mpmath") for F in foci()]
    with mpmath.workdps(50):
        for _ in range(5):
            l, m = mpmath.mpf(rng.uniform(0.2, 0.95)), mpmath.mpf(rng.uniform(-0.5, 2))
            a = mpmath.matrix([rng.uniform(-1, 1) for _ in range(3)])
            d = mpmath.matrix([rng.uniform(-1, 1) for _ in range(3)])
            n = mpmath.matrix(
                [a[1] * d[2] - a[2] * d[1], a[2] * d[0] - a[0] * d[2], a[0] * d[1] - a[1] * d[0]]
            )
            n = n / mpmath.norm(n)
            pts = []
            for t in (-3, -1, 0.5, 2, 7, 11):
                X = a + t * d
                r = mpmath.norm(X)
                den = l * r - X[2]
                pts.append(((l + m) * X[0] / den, (l + m) * X[1] / den))
            fitted = _fit_conic(pts[:5])
            derived = mpmath.matrix(Cf(l, m, n[0], n[1], n[2]).tolist())
            k = derived[2, 2] / fitted[2, 2]
            assert mpmath.norm(derived - k * fitted) < mpmath.mpf(10) ** -35 * mpmath.norm(derived)
            u, v = pts[5]  # a sixth point, not used in the fit, is on the derived conic
            q = mpmath.matrix([u, v, 1])
            assert abs((q.T * derived * q)[0]) < mpmath.mpf(10) ** -35 * mpmath.norm(derived) * (
                u * u + v * v + 1
            )
            # foci: sum of focal distances constant along the conic (ellipse) or difference (hyperbola)
            F = [Ff[i](l, m, n[0], n[1], n[2]) for i in range(2)]
            F = [(f[0] / f[2], f[1] / f[2]) for f in F]
            dists = [
                (
                    mpmath.sqrt((u - F[0][0]) ** 2 + (v - F[0][1]) ** 2),
                    mpmath.sqrt((u - F[1][0]) ** 2 + (v - F[1][1]) ** 2),
                )
                for u, v in pts
            ]
            sums = [abs(d0 + d1) for d0, d1 in dists]
            diffs = [abs(d0 - d1) for d0, d1 in dists]
            spread = min(max(sums) - min(sums), max(diffs) - min(diffs))
            assert spread < mpmath.mpf(10) ** -30


def test_lemma3_dual_parameters_quantity():
    q = QUANTITIES["lemma3.l_dual"]
    assert decide("equal", q.value, sp.sqrt(1 - S.l**2), q.domain).holds
    assert decide("equal", q.value, 1 - S.l, q.domain).verdict == "fails"
