"""The paper's symbols, with the assumptions the paper makes and their LaTeX spelling.

One place defines every symbol so that a derivation, a printed formula parsed from LaTeX and a
user's ``check`` input all speak of the same sympy object.
"""

from __future__ import annotations

import sympy as sp

# Scene / image coordinates (real, any sign).
x, y, z, w = sp.symbols("x y z w", real=True)
# Unit normal of a plane through the viewpoint (Section 3.2): nx^2 + ny^2 + nz^2 = 1.
nx, ny, nz = sp.symbols("n_x n_y n_z", real=True)
# A second unit vector (the normals m_k of Lemma 4).
mx, my, mz = sp.symbols("m_x m_y m_z", real=True)
# Mirror: eccentricity, semi-latus rectum, image-line offset, mirror parameter p (lambda = 2p),
# focal length of the perspective camera.
eps = sp.Symbol("epsilon", positive=True)
lam = sp.Symbol("lambda", positive=True)
mu = sp.Symbol("mu", real=True)
p = sp.Symbol("p", positive=True)
f = sp.Symbol("f", positive=True)
# Sphere model s_{l,m}: height of the second projection centre, distance of the image plane.
l = sp.Symbol("l", nonnegative=True)
m = sp.Symbol("m", real=True)
# Dual parameters (Lemma 3).
ld = sp.Symbol("l'", nonnegative=True)
epsd = sp.Symbol("epsilon'", positive=True)
md = sp.Symbol("m'", real=True)
# Parabolic calibration (Section 5): image centre, circle centres and radii.
cx, cy = sp.symbols("c_x c_y", real=True)
theta = sp.Symbol("theta", real=True)
# cos and sin of the angle theta_k of Lemma 4's pencil of normals (cth^2 + sth^2 = 1).
cth, sth = sp.symbols("cos_theta sin_theta", real=True)

# Semi-axes and diagonal entries of a conic in normal form (Appendix 1); a is also the focal length
# (focus to vertex) of the parabola in Section 2.
a_axis = sp.Symbol("a", positive=True)
b_axis = sp.Symbol("b", positive=True)
alpha, beta = sp.symbols("alpha beta", nonzero=True)

# The unknown entries c, f, h, i of the cone Q' of Sec. 3.2 (renamed: f and i are other symbols here).
kc, kf, kh, ki = sp.symbols("k_c k_f k_h k_i", real=True)

# Skew of the camera (Section 5: K[0, 1] = tau f); its aspect ratio is alpha (positive there).
tau = sp.Symbol("tau", real=True)
# Three image circles of Eq. (4) (Section 5): centres (d_x^i, d_y^i), radii r_i, written d_{x1}, r_1.
dxs = sp.symbols("d_x1:4", real=True)
dys = sp.symbols("d_y1:4", real=True)
rs = sp.symbols("r_1:4", positive=True)

#: LaTeX spelling of each symbol, as the paper prints it.
LATEX: dict[sp.Symbol, str] = {
    x: "x",
    y: "y",
    z: "z",
    w: "w",
    nx: "n_x",
    ny: "n_y",
    nz: "n_z",
    mx: "m_x",
    my: "m_y",
    mz: "m_z",
    eps: r"\epsilon",
    lam: r"\lambda",
    mu: r"\mu",
    p: "p",
    f: "f",
    l: "l",
    m: "m",
    ld: "l'",
    md: "m'",
    epsd: r"\epsilon'",
    cx: "c_x",
    cy: "c_y",
    theta: r"\theta",
    cth: r"\cos\theta_k",
    kc: "k_c",
    kf: "k_f",
    kh: "k_h",
    ki: "k_i",
    a_axis: "a",
    b_axis: "b",
    alpha: r"\alpha",
    beta: r"\beta",
    sth: r"\sin\theta_k",
    tau: r"\tau",
    **{d: f"d_{{x{k + 1}}}" for k, d in enumerate(dxs)},
    **{d: f"d_{{y{k + 1}}}" for k, d in enumerate(dys)},
    **{r: f"r_{{{k + 1}}}" for k, r in enumerate(rs)},
}

ALL: tuple[sp.Symbol, ...] = tuple(LATEX)
BY_NAME: dict[str, sp.Symbol] = {s.name: s for s in ALL}
