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


def parabolic_calibration() -> FunctionSpec:
    """The spec of parabolic_calibration."""
    cxm, cym, u_src = eq4_moment_solution()
    S_xx, S_xy, S_yy, T_x, T_y, B_sum = (sym for sym, _ in EQ4_SUMS)
    det, ccx, ccy, u, h2 = sp.symbols("det cc_x cc_y u h2", real=True)
    dom = domain("centred moments", _moments_factor())
    what = f"the solved normal equations of Eq. (4) ({cited(eq4_moment_solution)})"
    centre_src = (EQ4_MEAN[0] + cxm, EQ4_MEAN[1] + cym)
    f_src = sp.sqrt(u_src - cxm**2 - cym**2) / 2
    return FunctionSpec(
        name="parabolic_calibration",
        summary="image centre and focal length of a parabolic camera from the circles of >= 3 line images "
                "(Section 5, Eq. (4))",
        doc=(
            "The closed form of Eq. (4): minimises sum_i (|d_i - c|^2 + 4 f^2 - r_i^2)^2 over the image "
            "centre c and the focal length f (the horizon radius is 2 f), for circles i with centres d_i and "
            "radii r_i (pixels; in practice fitted to the images of >= 3 lines of two or more directions). "
            "With u = |c|^2 + 4 f^2 it is a linear least-squares problem; solved by its normal equations in "
            "coordinates centred on the mean circle centre (a 2x2 system and u = mean(r^2 - |d - mean|^2)), "
            "then f = sqrt(u - |c'|^2)/2. Degenerate data (collinear centres: det = 0; u <= |c'|^2: no real "
            "f) is reported; nearly collinear centres give an ill-conditioned but finite answer."
        ),
        claims=("calibration.eq4.linear", "calibration.eq4.normal_equations", "calibration.eq4.moments",
                "calibration.eq4.translation", "calibration.eq4.recovers"),
        params=(),
        checks=(),
        point=PointInput("circles", tuple(code_symbol(n) for n in ("d_x", "d_y", "r")), ("d_x", "d_y", "r"),
                         "circles (centre d_x, d_y; radius r)"),
        reduction=Reduction(
            centred=("d_x", "d_y"), means=EQ4_MEAN, deviations=(EQ4_EX, EQ4_EY), sums=EQ4_SUMS,
            count=N_CIRCLES, min_count=3,
            failure="the circle centres are collinear (det = 0: the lines are parallel or concurrent in "
                    "space) or there is no real focal length (u <= |c'|^2: not the line images of one "
                    "parabolic camera, or too much noise)",
        ),
        locals=(
            Local(det, S_xx * S_yy - S_xy**2, "determinant of the centred 2x2 normal equations"),
            Local(ccx, (S_xy * T_y - S_yy * T_x) / (2 * det), "c_x - mean_x"),
            Local(ccy, (S_xy * T_x - S_xx * T_y) / (2 * det), "c_y - mean_y"),
            Local(u, B_sum / N_CIRCLES, "|c'|^2 + 4 f^2"),
            Local(h2, u - ccx**2 - ccy**2, "4 f^2"),
        ),
        outputs=(
            Output("centre", "the image centre (c_x, c_y)", (
                Branch(sp.true, (EQ4_MEAN[0] + ccx, EQ4_MEAN[1] + ccy), (Proof(what, centre_src, dom),),
                       nonzero=(det,)),
            ), size=2),
            Output("f", "the focal length f (the paper's; the horizon radius is 2 f)", (
                Branch(sp.true, (sp.sqrt(h2) / 2,), (Proof(what, (f_src,), dom),), nonzero=(det,),
                       positive=(h2,)),
            )),
        ),
    )
