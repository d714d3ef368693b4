# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Lecture 2: Line images, the horizon and the foci of $C_{\hat n}$
#
# *Companion to Geyer & Daniilidis (IJCV 2001), Section 3.2 and Appendix 1.*
#
# In the sphere model $s_{l,m}$ (Lecture 1) a line in space and the viewpoint span a plane with unit
# normal $\hat n = (n_x, n_y, n_z)$. The plane meets the sphere in a **great circle**; projecting the
# great circle from $B = (0,0,l)$ sweeps out a **cone** with vertex $B$, and the cone cuts the image
# plane $z=-m$ in the **line image**, a conic $C_{\hat n}$ (Fig. 7).
#
# Facts of Section 3.2, all derived and checked below:
#
# 1. $C_{\hat n}$ is a conic; the paper's route (rotate, build the cone, cut it) and a direct route
#    (image points whose sphere point is orthogonal to $\hat n$) give the same conic.
# 2. The **fronto-parallel horizon** (the image of the equator) is the circle of radius $(l+m)/l$ about
#    the image centre; every line image meets it in two **antipodal** points.
# 3. The foci of $C_{\hat n}$ are collinear with the image centre; $C_{\hat n}$ is an ellipse iff
#    $l^2 > n_x^2+n_y^2$ (the great circle stays below $B$), a parabola iff equal, a hyperbola iff smaller.
#
# Plan (about 20 minutes): the conic and its two derivations; Fig. 7 in 3D; the image plane with
# several line images, their foci, the horizon and the antipodal points; exercises.

# %%
import matplotlib.pyplot as plt
import numpy as np
import sympy as sp
from IPython.display import Markdown, Math, display

from proofs.errata.checker import check
from proofs.errata.report import claims_table
from proofs.kernel import symbols as S
from proofs.kernel.registry import QUANTITIES, load_all
from proofs.paper import sec3_lemma2_sphere_equivalence as lemma2
from proofs.paper import sec3p2_line_images as li

load_all()


def show_claims(*ids):
    """Run registered claims and show their verdicts (each must hold: this is a lecture)."""
    display(Markdown(claims_table(ids, require_holds=True)))


def show(label, expr):
    display(Math(label + " = " + sp.latex(expr)))


# %% [markdown]
# ## 1. The conic $C_{\hat n}$
#
# The paper's route: the rotation $R = [\widehat{(p\times n)\times n},\ \widehat{p\times n},\ \hat n]$ takes
# the great circle to the unit circle of $z'=0$; the cone $Q'$ through that circle with vertex $R^TB$
# is *solved for* from the constraints the paper lists; $Q = RQ'R^T$ is cut by $z=-m$.
# The project's cone in the rotated frame:

# %%
show(r"\mathbf{Q}'", QUANTITIES["line_image.Q_prime"].value)

# %% [markdown]
# The direct route: the image point $(u, v)$ lies on the line image iff the sphere point on the line
# from $B$ through $(u, v, -m)$ is orthogonal to $\hat n$. Eliminating the parameter along that line
# gives a quadratic form in $(u, v, 1)$, the line-image conic:

# %%
C = li.conic()
show(r"\mathbf{C}_{\hat n}", C)
show_claims(
    "line_image.two_routes",
    "line_image.points_project",
    "line_image.horizon_antipodal",
    "line_image.type_by_l",
)

# %% [markdown]
# (Compare with the paper's printed $\mathbf C_{\hat n}$: the entries differ by the factor
# $n_z^2 - 1$ and by the relation $n_x^2+n_y^2+n_z^2 = 1$; a conic is only defined up to scale, and the
# engine compares with `proportional` modulo the side relation. Lecture 5 runs the printed matrix.)
#
# ### Foci, centre and axes (Eq. (3), Appendix 1)
#
# A focus $F$ of a conic is a point such that the two isotropic lines through it,
# $F \times (1, \pm i, 0)$, are tangent to the conic: $\ell^T \operatorname{adj}(C)\,\ell = 0$. The project
# solves this in the frame rotated about the axis so that $n_y = 0$ and rotates back:

# %%
f1, f2 = li.foci()
show(r"f_{1}", f1.T)
show(r"\text{horizon radius}", QUANTITIES["horizon.radius"].value)
show(r"a^2\ (\text{along the centre line})", li.axis_along_squared())
show(r"b^2\ (\text{across})", li.axis_across_squared())
show_claims("line_image.foci_collinear_with_centre", "line_image.a_is_major", "line_image.eccentricity")

# %% [markdown]
# With $n_x^2+n_y^2+n_z^2=1$ the foci simplify to the paper's Appendix form
# $f_i = \big((l+m)n_x,\ (l+m)n_y,\ (-1)^i\sqrt{1-l^2} - n_z\big)$ (homogeneous). The checker confirms it;
# it also shows that Eq. (3) *as converted* (the radical swallowed $n_z$) is not the foci:

# %%
for tex in (r"((l+m)n_x, (l+m)n_y, (-1)^i\sqrt{1-l^2}-n_z)", r"((l+m)n_x, (l+m)n_y, (-1)^i\sqrt{1-l^2-n_z})"):
    v = check("line_image.foci", tex)
    display(Markdown(f"`{tex}`: **{v.verdict}**" + ("" if v.holds else f" — {v.certificate.detail}")))

# %% [markdown]
# ## 2. Figure 7, computed: the cone through $B$ and the great circle
#
# A hyperbolic mirror with $l = 4/5$ and $m = 1$. The great circle of $\hat n$ is sampled on the sphere;
# each point is projected by the derived $s_{l,m}$ (lambdified); the cone's generators are the lines
# from $B$ through the circle to the image points, and those image points are checked to lie on the
# derived conic $C_{\hat n}$.

# %%
l0, m0 = 0.8, 1.0
s_plus = lemma2.spherical_projection_pair(S.l, S.m)[0]
image_of = sp.lambdify((S.l, S.m, S.x, S.y, S.z), [s_plus[0] / s_plus[2], s_plus[1] / s_plus[2]], "numpy")
C_num = sp.lambdify((S.l, S.m, S.nx, S.ny, S.nz), C, "numpy")
foci_num = [sp.lambdify((S.l, S.m, S.nx, S.ny, S.nz), [F[0] / F[2], F[1] / F[2]], "numpy") for F in (f1, f2)]
horizon = float(QUANTITIES["horizon.radius"].value.subs({S.l: l0, S.m: m0}))


def unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def great_circle(n, k=361):
    """Points of the unit sphere orthogonal to n (a parametrisation, for drawing)."""
    e1 = unit(np.cross(n, [0.0, 0.0, 1.0]))
    e2 = np.cross(n, e1)
    t = np.linspace(0, 2 * np.pi, k)
    return np.outer(np.cos(t), e1) + np.outer(np.sin(t), e2)


n7 = unit([0.3, 0.2, 0.93])
circ = great_circle(n7)
u, v = image_of(l0, m0, circ[:, 0], circ[:, 1], circ[:, 2])
Cn = np.array(C_num(l0, m0, *n7), dtype=float)
on_conic = np.einsum("ni,ij,nj->n", np.c_[u, v, np.ones_like(u)], Cn, np.c_[u, v, np.ones_like(u)])
print(f"max |(u, v, 1) C_n (u, v, 1)^T| over the projected great circle: {np.abs(on_conic).max():.2e}")

fig = plt.figure(figsize=(8, 7))
ax = fig.add_subplot(projection="3d")
ph, th = np.meshgrid(np.linspace(0, np.pi, 19), np.linspace(0, 2 * np.pi, 37))
ax.plot_wireframe(np.sin(ph) * np.cos(th), np.sin(ph) * np.sin(th), np.cos(ph), color="0.8", lw=0.4)
ax.plot(circ[:, 0], circ[:, 1], circ[:, 2], color="C0", lw=2, label="great circle of the plane")
ax.plot(u, v, -m0 * np.ones_like(u), color="C3", lw=2, label=r"line image $C_{\hat n}$ in $z=-m$")
for i in range(0, len(circ), 24):
    ax.plot([0, u[i]], [0, v[i]], [l0, -m0], color="C2", lw=0.7)
ax.scatter([0], [0], [l0], color="k", s=30)
ax.text(-1.6, 0, l0 + 0.3, "B = (0, 0, l)")
ax.quiver(0, 0, 0, *n7, color="k", lw=1.5, arrow_length_ratio=0.15)
ax.text(*(1.15 * n7 + [0.15, 0, 0]), r"$\hat n$")
gx, gy = np.meshgrid(np.linspace(-3.2, 3.2, 2), np.linspace(-3.2, 3.2, 2))
ax.plot_surface(gx, gy, -m0 * np.ones_like(gx), color="C1", alpha=0.12)
ax.set_xlim(-3.2, 3.2)
ax.set_ylim(-3.2, 3.2)
ax.set_zlim(-m0 - 0.05, 1.3)
# equal scales on the three axes (the box has the data's proportions): the sphere looks like a sphere
ax.set_box_aspect([np.ptp(span) for span in (ax.get_xlim(), ax.get_ylim(), ax.get_zlim())])
for axis in (ax.xaxis, ax.yaxis):
    axis.set_major_locator(plt.MultipleLocator(1.5))
ax.zaxis.set_major_locator(plt.MultipleLocator(1.0))
ax.set_xlabel("x")
ax.set_ylabel("y")
ax.set_zlabel("z")
ax.view_init(elev=18, azim=-60)
ax.set_title(rf"Fig. 7: the cone from B through the great circle ($l={l0}$, $m={m0}$)")
ax.legend(loc="upper left", fontsize=8)
plt.show()

# %% [markdown]
# ## 3. The image plane: line images, their foci, the horizon
#
# Several planes (normals $\hat n$); each line image is drawn as the zero set of the derived quadratic
# form $(u, v, 1)\,C_{\hat n}\,(u, v, 1)^T$, so hyperbolas come out as ellipses. The foci are the
# derived $f_{1,2}$; the horizon is the circle of the derived radius $(l+m)/l$; the antipodal points
# are the images of the two points where the great circle crosses the equator,
# $\pm(n_y, -n_x, 0)/\sqrt{n_x^2+n_y^2}$, again projected by the derived $s_{l,m}$.

# %%
normals = [
    unit(n)
    for n in ([0.3, 0.1, 0.95], [-0.45, 0.3, 0.84], [0.1, -0.55, 0.8], [0.7, 0.55, 0.45], [-0.55, -0.65, 0.5])
]
grid = np.linspace(-6, 6, 601)
U, V = np.meshgrid(grid, grid)
fig, ax = plt.subplots(figsize=(8, 8))
t = np.linspace(0, 2 * np.pi, 400)
ax.plot(
    horizon * np.cos(t), horizon * np.sin(t), "k--", lw=1.2, label=f"horizon, radius (l+m)/l = {horizon:g}"
)
ax.plot(0, 0, "k+", ms=10)
for k, n in enumerate(normals):
    col = f"C{k}"
    Cn = np.array(C_num(l0, m0, *n), dtype=float)
    q = (
        Cn[0, 0] * U**2
        + 2 * Cn[0, 1] * U * V
        + Cn[1, 1] * V**2
        + 2 * Cn[0, 2] * U
        + 2 * Cn[1, 2] * V
        + Cn[2, 2]
    )
    ax.contour(U, V, q, levels=[0], colors=[col], linewidths=1.6)
    kind = "ellipse" if l0**2 > n[0] ** 2 + n[1] ** 2 else "hyperbola"
    for j, Ff in enumerate(foci_num):
        fu, fv = Ff(l0, m0, *n)
        ax.plot(
            fu,
            fv,
            "x",
            color=col,
            ms=8,
            mew=2,
            label=f"n = ({n[0]:.2f}, {n[1]:.2f}, {n[2]:.2f}): {kind}" if j == 0 else None,
        )
    eq = unit([n[1], -n[0], 0.0])
    for sgn in (1, -1):
        pu, pv = image_of(l0, m0, *(sgn * eq))
        ax.plot(pu, pv, "o", color=col, mfc="white", ms=7)
    ax.plot(
        [image_of(l0, m0, *eq)[0], image_of(l0, m0, *(-eq))[0]],
        [image_of(l0, m0, *eq)[1], image_of(l0, m0, *(-eq))[1]],
        color=col,
        lw=0.5,
        ls=":",
    )
ax.set_aspect("equal")
ax.set_xlim(-6, 6)
ax.set_ylim(-6, 6)
ax.set_xlabel("u")
ax.set_ylabel("v")
ax.set_title(f"line images for l = {l0}, m = {m0}: foci (x), horizon, antipodal crossings (o)")
ax.legend(fontsize=8, loc="lower left")
plt.show()

# %% [markdown]
# Read the figure: every line image passes through two points of the horizon that are antipodal
# (the dotted chords go through the image centre); the two foci of each line image lie on a line
# through the image centre; the normals with $n_x^2+n_y^2 > l^2 = 0.64$ give hyperbolas (one focus of
# each is far outside the frame). In the perspective limit $l\to 0$ the horizon radius $(l+m)/l$ goes to
# infinity: the horizon becomes the line at infinity, and a line image becomes a (double) straight line.
# For $\hat n = (0, 0, 1)$, excluded by the paper, the "line image" is the horizon itself:

# %%
show_claims("line_image.horizon.perspective", "line_image.limit.perspective", "line_image.degenerate.pole")

# %% [markdown]
# ## Exercises
#
# 1. **Parabolic line images are circles.** Substitute $l = 1$ in the derived $C_{\hat n}$ and show that
#    it is a circle; find its centre and radius and check that it meets the horizon (radius $1+m$)
#    antipodally, i.e. $r^2 = |d|^2 + (1+m)^2$.
# 2. **Which planes give hyperbolas?** For $l = 4/5$, for which $n_z$ is the line image a hyperbola? Use
#    the derived determinant of the quadratic part (`line_image.type`).
# 3. **Foci really are foci.** For the ellipse of $\hat n = (0.3, 0.1, 0.95)/\|\cdot\|$ (normalised),
#    $l = 4/5$, $m=1$, sample points of the line image and check that the sum of the distances to the two
#    derived foci is constant and equal to $2a$ with $a$ the derived semi-axis along the centre line.

# %% [markdown]
# ---
# ## Solutions
# *(Collapsed in Jupyter; expand after trying.)*

# %% jupyter={"source_hidden": true} tags=["solution"]
# Solution 1: at l = 1, C00 = C11 and C01 = 0 on the unit sphere (claim theorem2.corollary1.circle).
C1 = li.conic().subs(S.l, 1).applyfunc(lambda e: sp.factor(e.subs(S.nx**2, 1 - S.ny**2 - S.nz**2)))
show(r"\mathbf{C}_{\hat n}\big|_{l=1}", C1)
d = sp.Matrix([-C1[0, 2] / C1[0, 0], -C1[1, 2] / C1[1, 1]]).applyfunc(sp.factor)  # centre
r2 = sp.factor(d.dot(d) - C1[2, 2] / C1[0, 0])
show(r"\text{centre } d", d.T)
show(r"r^2", r2)
residual = sp.factor((r2 - d.dot(d) - (1 + S.m) ** 2).subs(S.nx**2, 1 - S.ny**2 - S.nz**2))
print("r^2 - |d|^2 - (1+m)^2 =", residual)
show_claims("theorem2.corollary1.circle")

# %% jupyter={"source_hidden": true} tags=["solution"]
# Solution 2: det = l^2 n_z^2 (l^2 - n_x^2 - n_y^2) = l^2 n_z^2 (l^2 - 1 + n_z^2):
# a hyperbola iff n_z^2 < 1 - l^2.
det = QUANTITIES["line_image.type"].value
show(r"\det", det)
on_sphere = sp.factor(det.subs(S.nx**2, 1 - S.ny**2 - S.nz**2))
show(r"\det\ (|\hat n| = 1)", on_sphere)
print("hyperbola iff 0 < |n_z| <", sp.sqrt(1 - sp.Rational(4, 5) ** 2))

# %% jupyter={"source_hidden": true} tags=["solution"]
# Solution 3: |P - f1| + |P - f2| = 2a along the projected great circle.
n3 = unit([0.3, 0.1, 0.95])
gc = great_circle(n3)
pu, pv = image_of(l0, m0, gc[:, 0], gc[:, 1], gc[:, 2])
F1, F2 = (np.array(Ff(l0, m0, *n3), dtype=float) for Ff in foci_num)
dist = np.hypot(pu - F1[0], pv - F1[1]) + np.hypot(pu - F2[0], pv - F2[1])
a_num = float(
    QUANTITIES["line_image.a"].value.subs(dict(zip((S.l, S.m, S.nx, S.ny, S.nz), (l0, m0, *n3), strict=True)))
)
print(f"sum of focal distances: min {dist.min():.12f}, max {dist.max():.12f};  2a = {2 * a_num:.12f}")
assert np.allclose(dist, 2 * a_num)
