"""Projective constructions used by the derivations (homogeneous coordinates, column vectors).

Nothing here knows the paper's answers: these are the operations of Section 3 (join, meet,
intersection of a line with a conic, central projection to a hyperplane) written once.
"""

from __future__ import annotations

from typing import Any

import sympy as sp


def vec(*entries: sp.Expr) -> sp.Matrix:
    return sp.Matrix([sp.sympify(e) for e in entries])


def simplify_radicals(e: sp.Expr) -> sp.Expr:
    """Pull perfect-square factors out of square roots (exact: sympy only does it when signs are known)."""
    return e.replace(
        lambda a: isinstance(a, sp.Pow) and a.exp == sp.Rational(1, 2),
        lambda a: sp.sqrt(sp.factor(a.base)),
    )


def line_quadric_roots(Q: sp.Matrix, A: sp.Matrix, P: sp.Matrix) -> tuple[sp.Expr, sp.Expr]:
    """The two theta with (A + theta P)^T Q (A + theta P) = 0 (Section 3, Step 1), '+' root first."""
    a = (P.T * Q * P)[0]
    b = (A.T * Q * P)[0]
    c = (A.T * Q * A)[0]
    disc = simplify_radicals(sp.sqrt(sp.factor(sp.expand(b**2 - a * c))))
    return (-b + disc) / a, (-b - disc) / a


def paper_labels(pair: tuple[Any, Any]) -> tuple[Any, Any]:
    """The pair in the paper's index order, from :func:`line_quadric_roots`' order ('+' root first).

    The paper labels the roots theta_i = (-b + (-1)^i sqrt(b^2 - a c)) / a (Sec. 3, Step 1), so i = 1 is
    the '-' root and i = 2 the '+' root; R_i = F_1 + theta_i P, Q_i = R_i T, R'_i, Q'_i inherit the label.
    """
    first, second = pair
    return second, first


def point_on_hyperplane(B: sp.Matrix, R: sp.Matrix, H: sp.Matrix) -> sp.Matrix:
    """The point where the line B v R meets the hyperplane H: (H.B) R - (H.R) B."""
    return (H.T * B)[0] * R - (H.T * R)[0] * B


def perspectivity(B: sp.Matrix, H: sp.Matrix) -> sp.Matrix:
    """The matrix of :func:`point_on_hyperplane` as a map of R: (H.B) I - B H^T, the central projection
    from B onto the hyperplane H. Restricted to another hyperplane not containing B it is a homography
    onto H (Note 1; ``proofs.paper.sec3_note1_oblique_image_plane``).

    >>> B, ell = vec(0, 2, 1), vec(0, 1, 0)  # centre (0, 2), image line y = 0
    >>> (perspectivity(B, ell) * vec(1, 1, 1)).T  # the point (1, 1) seen from (0, 2) lands at (2, 0)
    Matrix([[2, 0, 1]])
    >>> (point_on_hyperplane(B, vec(1, 1, 1), ell)).T
    Matrix([[2, 0, 1]])
    """
    return (H.T * B)[0] * sp.eye(B.rows) - B * H.T


def quadratic_projection(
    Q: sp.Matrix, A: sp.Matrix, B: sp.Matrix, H: sp.Matrix, P: sp.Matrix
) -> tuple[tuple[sp.Matrix, sp.Matrix], tuple[sp.Matrix, sp.Matrix]]:
    """q(c, A, B, H)(P): intersect the line A v P with the quadric Q, project both points from B to H.

    Returns ``((R1, R2), (Q1, Q2))``: the points on the quadric and their images, in homogeneous
    coordinates of the ambient space (the images lie on H).
    """
    t1, t2 = line_quadric_roots(Q, A, P)
    R1, R2 = A + t1 * P, A + t2 * P
    return (R1, R2), (point_on_hyperplane(B, R1, H), point_on_hyperplane(B, R2, H))


def drop_axis(X: sp.Matrix, axis: int) -> sp.Matrix:
    """Coordinates of a point on an axis-aligned hyperplane [.., 1 (at axis), -c] : drop that coordinate."""
    return sp.Matrix([X[i] for i in range(X.rows) if i != axis])


def cancel_all(M: sp.Matrix) -> sp.Matrix:
    return M.applyfunc(lambda e: sp.factor(sp.cancel(e)))
