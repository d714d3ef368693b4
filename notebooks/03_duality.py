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
# # Lecture 3: Duality of catadioptric planes
#
# *Companion to Geyer & Daniilidis (IJCV 2001), Section 4.*
#
# On the sphere, a great circle and its normal (a pole pair) are dual. The paper finds this duality
# *inside* the catadioptric image: the foci of a line image look like the projection of the normal,
# but by a **different** sphere model.
#
# > **Lemma 3.** The foci pair of the line image of $\hat n$ in $\pi_{l,m}$ is $s_{l',m'}(\hat n)$, where
# > $l + m = l' + m'$ and $l^2 + l'^2 = 1$.
#
# > **Lemma 4.** If line images $\ell_k$ all pass through the point pair $P$, their foci lie on one conic
# > $c$, and the foci of $c$ are the two points of $P$ (Fig. 8).
#
# > **Theorem 2 (Duality).** $f_{l,m}$: line images of $\pi_{l,m}$ $\to$ points of $\pi_{l',m'}$ is
# > invertible and preserves incidence; the planes $\pi_{l,m}$ and $\pi_{l',m'}$ are *dual*.
#
# Corollaries: perspective ($l=0$) is dual to parabolic ($l'=1$); eccentricity $\epsilon$ is dual to
# $|\frac{1-\epsilon}{1+\epsilon}|$ and $|\frac{1+\epsilon}{1-\epsilon}|$; $\epsilon = \sqrt 2 \pm 1$ is
# self-dual.
#
# Plan (about 25 minutes): Lemma 3 with the derived dual parameters; Fig. 8 computed; Theorem 2 and the
# corollaries with figures; exercises.

# %%
import matplotlib.pyplot as plt
import numpy as np
import sympy as sp
from IPython.display import Markdown, Math, display

from proofs.errata.report import claims_table
from proofs.kernel import symbols as S
from proofs.kernel.registry import QUANTITIES, load_all
from proofs.paper import sec3_lemma2_sphere_equivalence as lemma2
from proofs.paper import sec3p2_line_images as li
from proofs.paper import sec4_lemma3_foci_duality as lemma3

load_all()


def show_claims(*ids):
    """Run registered claims and show their verdicts (each must hold: this is a lecture)."""
    display(Markdown(claims_table(ids, require_holds=True)))


def show(label, expr):
    display(Math(label + " = " + sp.latex(expr)))


# %% [markdown]
# ## 1. Lemma 3: the foci are the dual projection of the normal
#
# The project *solves* $l+m = l'+m'$, $l^2+l'^2 = 1$ for $(l', m')$ with $l' \ge 0$:

# %%
l_d, m_d = lemma3.dual(S.l, S.m)
show(r"(l', m')", sp.Matrix([[l_d, m_d]]))
s_dual = lemma2.spherical_projection_pair(l_d, m_d)[0].subs({S.x: S.nx, S.y: S.ny, S.z: S.nz})
show(r"s_{l',m'}(\hat n)_1", s_dual.T)

# %% [markdown]
# With $|\hat n| = 1$ the last coordinate is $-n_z + \sqrt{1-l^2}$ (up to the common factor): the paper's
# "remarkably similar" foci $((l+m)n_x, (l+m)n_y, -n_z \pm \sqrt{1-l^2})$. The engine compares the foci
# found from the focus condition (Lecture 2) with this pair, as an unordered pair up to scale:

# %%
show_claims("lemma3.foci_are_dual_projection", "theorem2.involution")

# %% [markdown]
# ## 2. Lemma 4 and Figure 8, computed
#
# Take a hyperbolic mirror, $l = 4/5$, $m = 1$, so $(l', m') = (3/5, 6/5)$. Fix a point of
# $\mathbb P^2$, the pole pair $\pm\hat n$; its image is the pair $P = s_{l,m}(\hat n)$. The lines
# through it are the planes with normals $\hat m_k \perp \hat n$; their line images $C_{\hat m_k}$ all
# pass through both points of $P$. Lemma 4: their foci lie on $C_{\hat n}$ *of the dual plane*
# $\pi_{l',m'}$, whose foci are $P$.

# %%
l0, m0 = sp.Rational(4, 5), sp.Integer(1)
ld0, md0 = (sp.nsimplify(e) for e in lemma3.dual(l0, m0))
display(
    Math(
        rf"l = {sp.latex(l0)},\ m = {sp.latex(m0)}\ \Longrightarrow\ "
        rf"l' = {sp.latex(ld0)},\ m' = {sp.latex(md0)}"
    )
)

args = (S.l, S.m, S.nx, S.ny, S.nz)
C_num = sp.lambdify(args, li.conic(), "numpy")
foci_num = [sp.lambdify(args, [F[0] / F[2], F[1] / F[2]], "numpy") for F in li.foci()]
pair = lemma2.spherical_projection_pair(S.l, S.m)
point_num = [sp.lambdify((S.l, S.m, S.x, S.y, S.z), [Q[0] / Q[2], Q[1] / Q[2]], "numpy") for Q in pair]
L, M, LD, MD = (float(v) for v in (l0, m0, ld0, md0))


def unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def conic_zero_set(ax, Cm, color, lw=1.4, ls="solid", lim=6.0):
    g = np.linspace(-lim, lim, 601)
    U, V = np.meshgrid(g, g)
    q = (
        Cm[0, 0] * U**2
        + 2 * Cm[0, 1] * U * V
        + Cm[1, 1] * V**2
        + 2 * Cm[0, 2] * U
        + 2 * Cm[1, 2] * V
        + Cm[2, 2]
    )
    ax.contour(U, V, q, levels=[0], colors=[color], linewidths=lw, linestyles=ls)


n = unit([0.8, 0.25, 0.45])
e1 = unit(np.cross(n, [0.0, 0.0, 1.0]))
e2 = np.cross(n, e1)
P_pts = [np.array(f(L, M, *n), dtype=float) for f in point_num]  # the image pair of the point
thetas = np.linspace(0, np.pi, 181)[:-1]  # normals of the pencil (m_k and -m_k: the same plane)
pencil = [np.cos(t) * e1 + np.sin(t) * e2 for t in thetas]
foci_pencil = np.array([[f(L, M, *mk) for f in foci_num] for mk in pencil], dtype=float)

fig, ax = plt.subplots(figsize=(8.5, 8))
conic_zero_set(ax, np.array(C_num(LD, MD, *n), dtype=float), "k", lw=2, lim=8.0)  # the locus, dual plane
k_top = int(np.argmax([abs(mk[2]) for mk in pencil]))  # the plane of the pencil closest to horizontal
shown = [pencil[(k_top + d) % len(pencil)] for d in (-25, 0, 25)]  # three planes through the point
assert all(L**2 > mk[0] ** 2 + mk[1] ** 2 for mk in shown)  # their images are ellipses
for k, mk in enumerate(shown):
    col = f"C{k}"
    conic_zero_set(ax, np.array(C_num(L, M, *mk), dtype=float), col, lim=8.0)
    for f in foci_num:
        ax.plot(*f(L, M, *mk), "o", color=col, ms=7)
ax.plot(
    foci_pencil[:, :, 0].ravel(),
    foci_pencil[:, :, 1].ravel(),
    ".",
    color="0.45",
    ms=2.5,
    label="foci of all line images through P (180 planes)",
)
for j, Q in enumerate(P_pts):
    ax.plot(*Q, "r*", ms=14, label="the point pair P = foci of the locus" if j == 0 else None)
ax.plot(0, 0, "k+", ms=10)
ax.annotate("C (image centre)", (0, 0), textcoords="offset points", xytext=(6, -12))
ax.plot([], [], "k-", lw=2, label=r"locus: $C_{\hat n}$ in the dual plane $\pi_{l',m'}$")
ax.set_aspect("equal")
ax.set_xlim(-3.5, 7.5)
ax.set_ylim(-5.5, 5.5)
ax.set_xlabel("u")
ax.set_ylabel("v")
ax.legend(loc="lower left", fontsize=8)
locus_kind = "an ellipse" if LD**2 > n[0] ** 2 + n[1] ** 2 else "a hyperbola"  # claim line_image.type_by_l
ax.set_title(f"Fig. 8: line images through P (l = {l0}, m = {m0}); their foci lie on {locus_kind}")
plt.show()

Cd = np.array(C_num(LD, MD, *n), dtype=float)
hom = np.concatenate([foci_pencil.reshape(-1, 2), np.ones((foci_pencil.size // 2, 1))], axis=1)
res = np.abs(np.einsum("ni,ij,nj->n", hom, Cd, hom)) / np.abs(Cd).max()
locus_foci = [np.array(f(LD, MD, *n), dtype=float) for f in foci_num]
print(f"max |f^T C_n(l', m') f| over the 360 foci: {res.max():.1e}")
print("foci of the locus:", [f"({a:.10f}, {b:.10f})" for a, b in locus_foci])
print("the pair P:       ", [f"({a:.10f}, {b:.10f})" for a, b in P_pts])

# %% [markdown]
# The engine proves both steps for *all* orthonormal $\hat n, \hat m$ and all $l, m$:

# %%
show_claims("lemma4.foci_on_dual_line_image", "lemma4.locus_foci_are_P")

# %% [markdown]
# ## 3. Theorem 2: incidence is preserved
#
# Join and meet on a catadioptric plane are defined through the sphere:
# $P_1\vee P_2 = s(s^{-1}P_1 \vee s^{-1}P_2)$, $\ell_1\wedge\ell_2 = s(s^{-1}\ell_1\wedge s^{-1}\ell_2)$.
# The engine checks join, meet, and the incidence statement of the theorem; it also shows that the meet
# is **not** simply the intersection of the two conics: for a hyperbolic $l$ two line images can have
# four real common points, two of which are spurious (for circles, $l=1$, the other two are the
# circular points at infinity).

# %%
show_claims(
    "theorem2.join",
    "theorem2.meet",
    "theorem2.incidence",
    "theorem2.meet_by_intersection.hyperbolic",
    "theorem2.meet_by_intersection.parabolic",
)

# %% [markdown]
# ## 4. Corollaries
#
# **Corollary 1: perspective is dual to parabolic.** For $l = 1$ the line image is a circle and both
# foci collapse to its centre, which is the *perspective* image of the normal, $s_{0,1+m}(\hat n)$.

# %%
show_claims(
    "theorem2.corollary1.circle",
    "theorem2.corollary1.centre_is_perspective",
    "theorem2.corollary1.inverse_points",
)
persp = lemma2.spherical_projection_pair(0, 1 + S.m)[0]
F_par = li.foci()[0].subs(S.l, 1)  # the focus at l = 1, exactly (the radical vanishes)
centre_num = sp.lambdify((S.m, S.nx, S.ny, S.nz), [F_par[0] / F_par[2], F_par[1] / F_par[2]], "numpy")
persp_num = sp.lambdify((S.m, S.x, S.y, S.z), [persp[0] / persp[2], persp[1] / persp[2]], "numpy")

m1 = 0.0  # parabolic, horizon radius 1 + m = 1
fig, ax = plt.subplots(figsize=(7, 7))
t = np.linspace(0, 2 * np.pi, 300)
ax.plot((1 + m1) * np.cos(t), (1 + m1) * np.sin(t), "k--", lw=1, label="horizon")
for k, nk in enumerate(
    unit(v) for v in ([0.3, 0.2, 0.93], [-0.5, 0.3, 0.8], [0.2, -0.7, 0.68], [0.6, 0.5, 0.62])
):
    col = f"C{k}"
    conic_zero_set(ax, np.array(C_num(1.0, m1, *nk), dtype=float), col, lim=3.5)
    ax.plot(*centre_num(m1, *nk), "x", color=col, ms=10, mew=2)
    ax.plot(*persp_num(m1, *nk), "o", color=col, mfc="none", ms=14)
ax.plot([], [], "kx", label="foci of the circle (both)")
ax.plot([], [], "ko", mfc="none", label=r"perspective image $s_{0,1+m}(\hat n)$")
ax.set_aspect("equal")
ax.set_xlim(-3.5, 3.5)
ax.set_ylim(-3.5, 3.5)
ax.set_xlabel("u")
ax.set_ylabel("v")
ax.legend(fontsize=8, loc="lower left")
ax.set_title("parabolic line images: centre = perspective image of the normal")
plt.show()

# %% [markdown]
# **Corollaries 2 and 3: dual eccentricities, self-duality.** With $l(\epsilon) = 2\epsilon/(1+\epsilon^2)$
# (Lecture 1) the dual has $l' = \sqrt{1 - l^2}$. The project solves $l(\epsilon_d) = l'(\epsilon)$:

# %%
show(r"\{\epsilon_d\}", sp.Matrix([list(QUANTITIES["duality.eccentricities"].value)]))
show(r"\epsilon\ \text{with}\ l = l'", sp.Matrix([list(QUANTITIES["duality.self_dual"].value)]))
show_claims("theorem2.corollary2.minus", "theorem2.corollary2.plus", "theorem2.corollary3.self_dual")

l_of = sp.lambdify(S.eps, lemma2.lemma2_l(), "numpy")
ld_of = sp.lambdify(S.eps, lemma3.dual(lemma2.lemma2_l(), 0)[0], "numpy")
eg = np.logspace(-2, 2, 801)
fig, ax = plt.subplots(figsize=(9, 4.5))
ax.semilogx(eg, l_of(eg), "k", label=r"$l(\epsilon)$")
ax.semilogx(eg, ld_of(eg), "C3", label=r"$l'(\epsilon) = \sqrt{1-l^2}$ (the dual)")
for e_sd, dx in zip((float(v) for v in QUANTITIES["duality.self_dual"].value), (-125, 10), strict=True):
    ax.plot(e_sd, l_of(e_sd), "o", color="C2", ms=8)
    ax.annotate(
        f"self-dual, eps = {e_sd:.4f}",
        (e_sd, l_of(e_sd)),
        textcoords="offset points",
        xytext=(dx, 8),
        fontsize=8,
        color="C2",
    )
e0 = 2.0
for e_d in (abs(1 - e0) / (1 + e0), (1 + e0) / abs(1 - e0)):
    ax.plot([e0, e_d], [ld_of(e0), l_of(e_d)], "s:", color="C0", ms=5)
ax.annotate(
    r"$l'(2) = l(1/3) = l(3)$",
    (3, l_of(3)),
    textcoords="offset points",
    xytext=(10, -14),
    fontsize=8,
    color="C0",
)
ax.axhline(1 / np.sqrt(2), color="0.7", lw=0.8)
ax.set_xlabel(r"$\epsilon$ (log scale)")
ax.set_ylabel(r"height of the projection centre: $l$, $l'$")
ax.set_ylim(0, 1.08)
ax.legend(loc="upper left", fontsize=8)
ax.set_title("height of the projection centre and of its dual")
plt.show()

# %% [markdown]
# ## Exercises
#
# 1. **The dual of the two classical cameras.** Compute $(l', m')$ for the parabolic model $s_{1,m}$ and
#    for the perspective model $s_{0,f}$ with the derived `lemma3.dual`. Which camera is the dual of each?
# 2. **A self-dual camera.** For $l = 1/\sqrt 2$ and $m = 1/2$, check numerically that the foci of the line
#    image of $\hat n = (0.3, -0.4, 0.866\ldots)$ are the images of $\pm\hat n$ by the *same* $s_{l,m}$.
# 3. **Dual eccentricity of $\epsilon = 2$.** Compute the dual eccentricities of $\epsilon=2$ from the
#    derived quantity `duality.eccentricities` and verify $l(2)^2 + l(\epsilon_d)^2 = 1$ exactly.

# %% [markdown]
# ---
# ## Solutions
# *(Collapsed in Jupyter; expand after trying.)*

# %% jupyter={"source_hidden": true} tags=["solution"]
# Solution 1: parabolic (1, m) -> (0, 1 + m): a perspective camera of focal length 1 + m;
# perspective (0, f) -> (1, f - 1): the parabolic camera with the same l + m (Corollary 1, both ways).
show(r"\text{dual}(1, m)", sp.Matrix([lemma3.dual(1, S.m)]))
show(r"\text{dual}(0, f)", sp.Matrix([lemma3.dual(0, S.f)]))
show_claims("theorem2.corollary1.dual_of_perspective")

# %% jupyter={"source_hidden": true} tags=["solution"]
# Solution 2: for l = 1/sqrt(2) the dual plane is the plane itself (l' = l, m' = m).
ls, ms = 1 / np.sqrt(2), 0.5
nn = unit([0.3, -0.4, np.sqrt(1 - 0.25)])
foci_here = sorted(tuple(float(c) for c in f(ls, ms, *nn)) for f in foci_num)
images = sorted(tuple(float(c) for c in f(ls, ms, *nn)) for f in point_num)
print("foci:  ", [f"({a:.12f}, {b:.12f})" for a, b in foci_here])
print("images:", [f"({a:.12f}, {b:.12f})" for a, b in images])
assert np.allclose(foci_here, images)
print("dual(1/sqrt2, m) =", lemma3.dual(1 / sp.sqrt(2), S.m))

# %% jupyter={"source_hidden": true} tags=["solution"]
# Solution 3: the pair is (|1-eps|/(1+eps), (1+eps)/|1-eps|) = (1/3, 3) at eps = 2.
pair_d = [sp.nsimplify(e.subs(S.eps, 2)) for e in QUANTITIES["duality.eccentricities"].value]
print("dual eccentricities of 2:", pair_d)
for e_d in pair_d:
    print(
        f"l(2)^2 + l({e_d})^2 =",
        sp.simplify(lemma2.lemma2_l().subs(S.eps, 2) ** 2 + lemma2.lemma2_l().subs(S.eps, e_d) ** 2),
    )
