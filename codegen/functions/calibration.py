"""Calibration of a parabolic camera from the circles of its line images (Section 5, Eq. (4)).

Source from :mod:`proofs` (never retyped): ``eq4_moment_solution()`` of Section 5, the solved normal
equations of Eq. (4) in centred moments of the circles. The emitted form, proved equal to its source on
exact moments of random circles:

* ``parabolic_calibration``: a fit over the whole set of circles (a :class:`~codegen.spec.Reduction`): the
  means of the centres, the centred sums, then the closed form (a 2x2 system and ``f = sqrt(u - |c'|^2)/2``).
"""

from __future__ import annotations

import random

import sympy as sp
from sympy.codegen.cfunctions import hypot

from proofs.kernel.domains import Factor, domain
from proofs.paper.sec5_calibration import EQ4_SUMS, N_CIRCLES, eq4_moment_solution, moments_of
from proofs.paper.sec5_calibration import EX as EQ4_EX
from proofs.paper.sec5_calibration import EY as EQ4_EY
from proofs.paper.sec5_calibration import MEAN as EQ4_MEAN

from ..spec import Branch, FunctionSpec, Local, Output, PointInput, Proof, Reduction, cited, code_symbol


def _moments_factor() -> Factor:
    """Exact moments of 4 random rational circles (consistent by construction: S_xx S_yy >= S_xy^2 ...)."""
    syms = (*[sym for sym, _ in EQ4_SUMS], *EQ4_MEAN, N_CIRCLES)

    def sample(rng: random.Random) -> dict[sp.Symbol, sp.Rational]:
        q = lambda: sp.Rational(rng.randint(-50, 50), rng.randint(1, 9))  # noqa: E731
        return moments_of([q() for _ in range(4)], [q() for _ in range(4)],
                          [sp.Rational(rng.randint(1, 60), rng.randint(1, 9)) ** 2 for _ in range(4)])

    return Factor(syms, sample, "centred moments of n circles")


#: the tolerances of parabolic_calibration (powers of two; see TOLERANCE_NOTE)
CONDITION_MARGIN = sp.Integer(2) ** 22
ACCURACY = sp.Integer(2) ** -20

TOLERANCE_NOTE = (
    "with gamma = (n + 6) 2^-53 (the first-order rounding of every sum over n circles, of the centred "
    "deviations and of det, relative to the magnitudes summed), the computed det = S_xx S_yy - S_xy^2 is off "
    "by at most 4 gamma lambda_max^2, lambda_max the larger eigenvalue of the centred 2x2 system: data with "
    "det <= 2^22 gamma lambda_max^2 (lambda_min/lambda_max <= 2^22 gamma) are collinear to within 2^-20 of "
    "what the computation can tell apart, and are rejected (degenerate). For the others an a-posteriori "
    "first-order bound is formed from the sums (with A = sum |e_i| (r_i^2 + |e_i|^2), P = sum (r_i^2 + "
    "|e_i|^2) and the rounding delta = gamma (sqrt(S_xx + S_yy) + |mean|) of the mean): dc = (gamma (|A|/2 + "
    "4 lambda_max |c'|) + delta (|B|/2 + 2 lambda_max))/lambda_min + delta on the centre and dh2 = gamma P/n "
    "+ 2 |c'| dc + dc^2 + 2^-50 (|u| + |c'|^2) on h2 = 4 f^2. The fit is reported only where dc < 2^-20 (|c'|"
    " + sqrt(P/n)) and h2 > 2^20 dh2: the centre to 2^-20 of the scale of the circles, f to 2^-21 of itself, "
    "and never a real f where the rounding could have moved h2 across 0 (2^20: the bounds are first order, "
    "valid while every relative perturbation stays far below 1; the fits of real line images meet them with "
    "room to spare: tests/test_generated_calibration.py sees reported fits within 1e-9 of the exact "
    "least-squares solution for the line images of cameras, 7e-8 for nearly degenerate data)"
)


def parabolic_calibration() -> FunctionSpec:
    """The spec of parabolic_calibration."""
    cxm, cym, u_src = eq4_moment_solution()
    S_xx, S_xy, S_yy, T_x, T_y, B_sum = (sym for sym, _ in EQ4_SUMS)
    A_x, A_y, P_sum = sp.symbols("A_x A_y P_sum", real=True)
    ex, ey, rr = EQ4_EX, EQ4_EY, code_symbol("r")
    mag = rr**2 + ex**2 + ey**2
    bound_sums = ((A_x, sp.Abs(ex) * mag), (A_y, sp.Abs(ey) * mag), (P_sum, mag))
    det, ccx, ccy, u, h2 = sp.symbols("det cc_x cc_y u h2", real=True)
    lam_max, lam_min, gam, c_abs, delta, dc, dh2 = sp.symbols("lam_max lam_min gamma c_abs delta dc dh2",
                                                              real=True)
    dom = domain("centred moments", _moments_factor())
    what = f"the solved normal equations of Eq. (4) ({cited(eq4_moment_solution)})"
    centre_src = (EQ4_MEAN[0] + cxm, EQ4_MEAN[1] + cym)
    f_src = sp.sqrt(u_src - cxm**2 - cym**2) / 2
    conditioned = det - CONDITION_MARGIN * gam * lam_max**2
    centre_accurate = ACCURACY * (c_abs + sp.sqrt(P_sum / N_CIRCLES)) - dc
    f_accurate = h2 - dh2 / ACCURACY
    return FunctionSpec(
        name="parabolic_calibration",
        summary="image centre and focal length of a parabolic camera from the circles of >= 3 line images "
                "(Section 5, Eq. (4))",
        doc=(
            "The closed form of Eq. (4): minimises sum_i (|d_i - c|^2 + 4 f^2 - r_i^2)^2 over the image "
            "centre c and the focal length f (the horizon radius is 2 f), for circles i with centres d_i and "
            "radii r_i > 0 (pixels; in practice fitted to the images of >= 3 lines of two or more "
            "directions). With u = |c|^2 + 4 f^2 it is a linear least-squares problem; solved by its normal "
            "equations in coordinates centred on the mean circle centre (a 2x2 system and u = mean(r^2 - "
            "|d - mean|^2)), then f = sqrt(u - |c'|^2)/2. Degenerate data are reported, never a number: "
            "centres collinear or nearly so (relative to the rounding: see Tolerances), and no real f (h2 = "
            "u - |c'|^2 not positive beyond its rounding error); an accepted fit is within 2^-20 of the "
            "exact least-squares solution of the given circles (the centre relative to |c'| plus the scale "
            "of the circles, f relative to f). The sums are added in the order of the circles, in C and "
            "numpy alike (the same bits)."
        ),
        claims=("calibration.eq4.linear", "calibration.eq4.normal_equations", "calibration.eq4.moments",
                "calibration.eq4.translation", "calibration.eq4.recovers"),
        params=(),
        checks=(),
        point=PointInput("circles", tuple(code_symbol(n) for n in ("d_x", "d_y", "r")), ("d_x", "d_y", "r"),
                         "circles (centre d_x, d_y; radius r > 0)"),
        reduction=Reduction(
            centred=("d_x", "d_y"), means=EQ4_MEAN, deviations=(EQ4_EX, EQ4_EY),
            sums=(*EQ4_SUMS, *bound_sums), count=N_CIRCLES, min_count=3,
            failure="the circle centres are collinear or nearly so (the lines are parallel or concurrent in "
                    "space, or nearly: the centred system is singular to within its rounding) or there is no "
                    "real focal length (u - |c'|^2 is not positive beyond its rounding error: not the line "
                    "images of one parabolic camera, or too much noise), or the fit is not determined to "
                    "2^-20 (see Tolerances)",
            point_checks=(
                (rr > 0, "every radius r must be > 0"),
                ((rr >= sp.Integer(2) ** -150) & (rr <= sp.Integer(2) ** 150)
                 & (sp.Abs(code_symbol("d_x")) <= sp.Integer(2) ** 150)
                 & (sp.Abs(code_symbol("d_y")) <= sp.Integer(2) ** 150),
                 "every r must lie in [2^-150, 2^150] and |d_x|, |d_y| <= 2^150 (the products of the normal "
                 "equations reach the fifth power of the data: rescale, the fit is homogeneous of degree 1)"),
            ),
            note=TOLERANCE_NOTE,
        ),
        locals=(
            Local(det, S_xx * S_yy - S_xy**2, "determinant of the centred 2x2 normal equations"),
            Local(ccx, (S_xy * T_y - S_yy * T_x) / (2 * det), "c_x - mean_x"),
            Local(ccy, (S_xy * T_x - S_xx * T_y) / (2 * det), "c_y - mean_y"),
            Local(u, B_sum / N_CIRCLES, "|c'|^2 + 4 f^2"),
            Local(h2, u - ccx**2 - ccy**2, "4 f^2"),
            Local(lam_max, (S_xx + S_yy + hypot(S_xx - S_yy, 2 * S_xy)) / 2, "the larger eigenvalue"),
            Local(lam_min, det / lam_max, "the smaller eigenvalue (det/lambda_max: no cancellation)"),
            Local(gam, (N_CIRCLES + 6) * sp.Integer(2) ** -53, "the rounding of a sum over n circles"),
            Local(c_abs, hypot(ccx, ccy), "|c'|"),
            Local(delta, gam * (sp.sqrt(S_xx + S_yy) + hypot(EQ4_MEAN[0], EQ4_MEAN[1])),
                  "the rounding of the mean"),
            Local(dc, (gam * (hypot(A_x, A_y) / 2 + 4 * lam_max * c_abs)
                       + delta * (sp.Abs(B_sum) / 2 + 2 * lam_max)) / lam_min + delta,
                  "first-order bound on the error of the centre"),
            Local(dh2, gam * P_sum / N_CIRCLES + 2 * c_abs * dc + dc**2
                  + sp.Integer(2) ** -50 * (sp.Abs(u) + c_abs**2), "first-order bound on the error of h2"),
        ),
        outputs=(
            Output("centre", "the image centre (c_x, c_y)", (
                Branch(sp.true, (EQ4_MEAN[0] + ccx, EQ4_MEAN[1] + ccy), (Proof(what, centre_src, dom),),
                       nonzero=(det,), positive=(conditioned, centre_accurate)),
            ), size=2),
            Output("f", "the focal length f (the paper's; the horizon radius is 2 f)", (
                Branch(sp.true, (sp.sqrt(h2) / 2,), (Proof(what, (f_src,), dom),), nonzero=(det,),
                       positive=(conditioned, centre_accurate, f_accurate)),
            )),
        ),
    )
