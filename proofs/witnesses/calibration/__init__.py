"""Numeric calibration of central catadioptric cameras from line images (Section 5), numpy only.

Camera model (the sphere model ``s_{l,m}`` of Theorem 1 with ``l + m = 1`` absorbed in the focal scale,
the same model as :mod:`proofs.paper.sec5_calibration`). A scene point ``X`` has the *normalised* image
``x_n = (X_x, X_y) / (l |X| - X_z)`` and the pixel image ``q = K (x_n, 1)`` with

    K = [[g, tau g, c_x], [0, alpha g, c_y], [0, 0, 1]],

``c`` the image centre, ``g`` the focal scale (the radius of the fronto-parallel horizon is ``g / l``),
``alpha`` the aspect ratio and ``tau`` the skew. Parabolic: ``l = 1`` and ``g = 2 f`` with ``f`` the
paper's (combined) focal length; perspective: ``l = 0``; hyperbolic and elliptic mirrors: ``0 < l < 1``,
``l = 2 eps / (1 + eps^2)``. The line in space whose plane through the viewpoint has the unit normal
``n`` is imaged on the conic (normalised coordinates, ``L = (n_x, n_y, -n_z)``)

    C_n = (l^2 - 1) L L^T + l^2 n_z (e_3 L^T + L e_3^T) + l^2 n_z^2 I     (claim ``line_image.conic``),

for ``l = 1`` divided by ``n_z``: ``[[n_z, 0, n_x], [0, n_z, n_y], [n_x, n_y, -n_z]]``, the circle with
centre ``-(n_x, n_y)/n_z`` and radius ``1/|n_z|`` (valid for ``n_z = 0`` too: a line through the
centre). In pixels the conic is ``K^-T C_n K^-1``.

Algorithms.

* :func:`calibrate_parabolic` (the paper's, Sec. 5): circle fits (geometric, and the F-test against a
  straight line: :func:`fit_circle_or_line`), the closed form of Eq. (4) -- *exactly* a linear
  least-squares problem in ``(c_x, c_y, u)``, ``u = |c|^2 + 4 f^2`` (claims ``calibration.eq4.*``; used
  with every row weighted by its standard deviation and the straight line images as lines through the
  centre, :func:`weighted_closed_form`) -- then Levenberg-Marquardt on all parameters (intrinsics and
  normals) minimising the distances of the image points to the visible parts of their line images
  (:func:`lift_distances`; for ``l = 1`` the Sampson distances to the circles to second order).
  Optional aspect ratio and skew: all line images share the quadratic part ``Q ~ L^-T L^-1``
  (claim ``calibration.affine.same_quadratic_part``); a joint linear conic fit with one shared ``Q``
  gives ``L`` by a Cholesky factorisation (unique with a positive diagonal, claim
  ``calibration.affine.restorer_upper_triangular``), then the circles are fitted to ``L^-1 q``.
* :func:`calibrate_central` (hyperbolic and elliptic mirrors; not in the paper): general conic fits;
  the image centre as the least-squares intersection of the major axes (the foci, hence the axes, of a
  line image pass through the centre: claims ``line_image.foci_collinear_with_centre``,
  ``line_image.a_is_major``); then from each conic the horizon radius ``R^2 = B2 (1 - delta^2/A2)`` and
  ``l^2 = (B2^2 - R^2 A2) / (B2 (B2 - R^2))`` (claims ``calibration.hyperbolic.*``), combined by medians;
  ``g = l R``; normals from the lifted points; joint refinement (the same distances, with the horizon
  radius ``g / l`` in place of ``g``). Only ``l`` is identifiable, so the
  eccentricity is returned as the pair ``eps`` and ``1/eps`` (Theorem 1, Corollary 3).

  It works when ``0 < l < 1`` is not close to 0 (near-perspective line images are near-straight and the
  calibration degenerates), when at least two line images are visibly eccentric with non-parallel major
  axes (lines whose normals are not all in one meridian plane), and when the arcs are long enough for a
  conic fit (a few tens of degrees of the great circle, >= 5 points). For ``l`` close to 1 the line
  images are almost circles and the axes are unreliable: the initialisation then falls back to the
  parabolic one (``l = 1``) and the refinement frees ``l``. With aspect ratio and skew the refinement
  starts from ``alpha = 1, tau = 0``: small distortions only.

No confident wrong answer. Bad input raises ``ValueError`` with a message that says what is wrong (too
few lines or points, non-finite coordinates, coinciding points, line images of more than one camera).
Data that do not determine the camera raise :class:`DegenerateDataError` (a ``ValueError``) naming the
degeneracy -- :class:`ConcurrentLinesError` (normals on one great circle within their noise: a
chi^2 test), :class:`CollinearCentresError`, :class:`TooFewLinesError` -- decided at the solution by
the noise-aware tests of :mod:`.lm` (the worst-determined combination of the intrinsics must have a
first-order standard deviation of at most :data:`MAX_REL_STD` of the focal scale). The reported
standard deviations are the first-order ones with the noise estimated from the residuals; a Monte
Carlo (``tests/test_calibration_honesty.py``) checks that they are honest. Scene points the mirror
cannot see raise :class:`NotVisibleError`.

Modules, one per concern: :mod:`.inputs` (input checks), :mod:`.fits` (circle and conic fits),
:mod:`.camera` (the camera model), :mod:`.lm` (Levenberg-Marquardt, the joint model, the covariance),
:mod:`.parabolic`, :mod:`.central` (hyperbolic and elliptic) and :mod:`.synthetic` (the synthetic Fig. 10
scene and its demonstration, ``python -m proofs.witnesses.calibration``). This package re-exports the
public names of all of them.
"""

from .camera import camera_matrix, lift, lift_distances, line_image_conics, project, sampson_distances
from .central import CentralCalibration, calibrate_central
from .fits import (
    Circle,
    CircleOrLine,
    fit_circle,
    fit_circle_kasa,
    fit_circle_or_line,
    fit_circle_pratt,
    fit_conic,
    refine_circle,
)
from .inputs import (
    CollinearCentresError,
    ConcurrentLinesError,
    DegenerateDataError,
    NotVisibleError,
    TooFewLinesError,
)
from .lm import MAX_REL_STD, identifiability
from .parabolic import ParabolicCalibration, calibrate_parabolic, eq4_closed_form, weighted_closed_form
from .synthetic import (
    DEMO_TRUTH,
    GridScene,
    demo,
    demo_central,
    demo_images,
    demo_table,
    optics_witness,
    plane_from_pencils,
    rectify_image,
    rectify_points,
    render_grid,
    render_image,
)

__all__ = [
    "DEMO_TRUTH",
    "MAX_REL_STD",
    "CentralCalibration",
    "Circle",
    "CircleOrLine",
    "CollinearCentresError",
    "ConcurrentLinesError",
    "DegenerateDataError",
    "NotVisibleError",
    "TooFewLinesError",
    "fit_circle_or_line",
    "identifiability",
    "lift_distances",
    "weighted_closed_form",
    "GridScene",
    "ParabolicCalibration",
    "calibrate_central",
    "calibrate_parabolic",
    "camera_matrix",
    "demo",
    "demo_central",
    "demo_images",
    "demo_table",
    "eq4_closed_form",
    "fit_circle",
    "fit_circle_kasa",
    "fit_circle_pratt",
    "fit_conic",
    "lift",
    "optics_witness",
    "plane_from_pencils",
    "line_image_conics",
    "project",
    "rectify_image",
    "rectify_points",
    "refine_circle",
    "render_grid",
    "render_image",
    "sampson_distances",
]
