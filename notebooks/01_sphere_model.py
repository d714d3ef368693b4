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
# # Lecture 1: Central catadioptric projection and the sphere model
#
# *Companion to C. Geyer and K. Daniilidis, "Catadioptric Projective Geometry", IJCV 43(3), 2001,
# Sections 2 and 3.*
#
# A **central catadioptric camera** is a camera looking at a curved mirror such that every ray of light
# that reaches the camera passed through one point, the *effective viewpoint* $F_1$. Baker and Nayar
# showed that the useful mirrors are the conics of revolution with $F_1$ at a focus: ellipsoid,
# paraboloid, hyperboloid, and the plane (a perspective camera).
#
# The paper's main result: **all of them are one map**, the *spherical projection* $s_{l,m}$:
#
# 1. project the scene point centrally to the unit sphere about $F_1$;
# 2. project the sphere point from the point $B=(0,0,l)$ on the axis to the plane $z=-m$.
#
# The mirror only decides where $B$ sits ($l$ depends on the eccentricity alone) and the scale ($m$).
#
# **How to read this notebook.** Nothing here is typed in from the paper. Every formula displayed is
# *derived* by the project (`proofs/`) from the constructions (intersect a ray with the mirror, project
# from the second focus, solve for the sphere parameters), and every statement is a registered claim
# whose verdict comes from the proof engine with an exact certificate (`holds`: the residuals reduce to
# zero modulo the side relations; `fails`: an exact rational counterexample). The figures are drawn
# from the same derived expressions, and the optical figures (Figs. 1 and 4, and the last one) from an
# independent optical ray tracer.
#
# Plan (about 30 minutes): the parabolic mirror (Fig. 1), Lemma 1 (the parabola is stereographic
# projection, Fig. 2), the focal property of the conics (Fig. 4), Lemma 2 and Theorem 1 (the four cases,
# Fig. 5), point images and the hyperbolic double covering (Fig. 6), an optical check, exercises.

# %%
import math
from fractions import Fraction

import matplotlib.pyplot as plt
import mpmath
import numpy as np
import sympy as sp
from IPython.display import Markdown, Math, display

from proofs.errata.checker import check
from proofs.errata.report import claims_table
from proofs.kernel import symbols as S
from proofs.kernel.registry import QUANTITIES, load_all
from proofs.paper import sec2_lemma1_parabolic_stereographic as lemma1
from proofs.paper import sec3_lemma2_sphere_equivalence as lemma2
from proofs.paper import sec3_theorem1_projective_equivalence as thm1
from proofs.paper import sec3p1_point_images as point_images
from proofs.witnesses import optics

load_all()


def show_claims(*ids):
    """Run registered claims and show their verdicts (each must hold: this is a lecture)."""
    display(Markdown(claims_table(ids, require_holds=True)))


def show(label, expr):
    display(Math(label + " = " + sp.latex(expr)))


# %% [markdown]
# ## 1. Lemma 1: parabolic projection is stereographic projection (Section 2)
#
# ### Figure 1 (right), computed: the parabolic mirror and the orthographic camera
#
# > *Figure 1.* "[...] The right diagram is a further abstraction of the left and shows that a ray of
# > light incident with the focus of the parabola is reflected to a ray of light parallel to the
# > parabola's axis."
#
# This is the optics behind Definition 1 below. The rays are traced by `proofs.witnesses.optics`, which knows
# only the mirror surface and the law of reflection: `optics.ConicMirror(1, lam)` is the paraboloid
# $|X| = z + \lambda$ (focus $F$ at the origin, vertex at $z=-\lambda/2$), and `optics.trace(mirror, X)`
# follows the light from the scene point $X$ aimed at $F$ to the mirror point $R$ and returns the
# reflected direction. We take $\lambda = 2$ (focal length $a = 1$, as in Fig. 2). The mirror is drawn
# as the locus of traced mirror points; every reflected ray is drawn along the *returned* direction
# (nothing is assumed parallel), and the orthographic image is $(R_x, R_y)$.


# %%
def xz_direction(deg, r=1.0):
    """The point at distance r in the x-z plane, at angle deg (degrees) from the +z axis."""
    return (r * math.sin(math.radians(deg)), 0.0, r * math.cos(math.radians(deg)))


def mirror_locus(mirror, degrees):
    """Traced mirror points for directions in the x-z plane (nan where the ray misses the mirror)."""
    out = []
    with mpmath.workdps(50):
        for deg in degrees:
            try:
                out.append([float(c) for c in optics.trace(mirror, xz_direction(deg)).mirror_point])
            except optics.NoImageError:
                out.append([np.nan] * 3)
    return np.array(out)


parabolic = optics.ConicMirror(1, 2)
assert parabolic.kind == "paraboloid" and parabolic.second_focus is None  # F2 at infinity
z_ortho = -3.5  # where we draw the orthographic image plane (any height gives the same image)
fig1_traces = []
with mpmath.workdps(50):
    for deg in (-160, -130, -100, -75, -52, 52, 75, 100, 130, 160):
        fig1_traces.append(optics.trace(parabolic, xz_direction(deg, 12)))

fig, ax = plt.subplots(figsize=(6.5, 6))
locus = mirror_locus(parabolic, np.linspace(-179, 179, 359))
ax.plot(locus[:, 0], locus[:, 2], color="C0", lw=2, label="parabolic mirror (traced)")
ax.axvline(0, color="0.7", lw=0.8)
ax.axhline(z_ortho, color="0.4", lw=1)
ax.text(-4.9, z_ortho - 0.35, "image plane of the orthographic camera", fontsize=8)
for k, tr in enumerate(fig1_traces):
    R = np.array([float(c) for c in tr.mirror_point])
    d_in = np.array([float(c) for c in tr.incoming_direction])
    d_out = np.array([float(c) for c in tr.reflected_direction])
    assert tr.reaches_camera
    ax.plot(
        [R[0] - 12 * d_in[0], R[0]],
        [R[2] - 12 * d_in[2], R[2]],
        color="C3",
        lw=0.9,
        label="incoming light, aimed at F" if k == 0 else None,
    )
    ax.plot([R[0], 0], [R[2], 0], color="C3", lw=0.6, ls=":")  # toward the focus (virtual)
    u_out = (z_ortho - R[2]) / d_out[2]  # follow the returned reflected direction to the image plane
    ax.plot(
        [R[0], R[0] + u_out * d_out[0]],
        [R[2], z_ortho],
        color="C2",
        lw=0.9,
        label="reflected light (traced direction)" if k == 0 else None,
    )
    ax.plot(float(tr.image[0]), z_ortho, "k.", ms=6)
ax.plot(0, 0, "ko")
ax.annotate("F (focus = effective viewpoint)", (0, 0), textcoords="offset points", xytext=(6, 4), fontsize=8)
ax.set_xlim(-5, 5)
ax.set_ylim(-4.2, 4.5)
ax.set_aspect("equal")
ax.set_xlabel("x")
ax.set_ylabel("z (the mirror axis)")
ax.set_title("Fig. 1 (right): rays through the focus leave parallel to the axis", fontsize=10)
ax.legend(fontsize=8, loc="upper center")
plt.tight_layout()
plt.show()
worst = max(tr.focal_residual for tr in fig1_traces)
print(f"largest angle between a reflected ray and the axis: {mpmath.nstr(worst, 3)} rad (at 50 digits)")

# %% [markdown]
# ### Lemma 1
#
# In the plane, take a parabola with focus $F$ (the origin), focal length $a$ and directrix
# $d: y=-2a$; let $\ell$ be the line through $F$ perpendicular to the axis ($y=0$).
#
# * **Definition 1.** $Q$ is the orthographic projection to $\ell$ of the point $R$ where the ray $FP$
#   meets the parabola (the mirror reflects rays through $F$ parallel to the axis).
# * **Definition 2.** $Q'$ is the projection *from the north pole $N=(0,2a)$* to $\ell$ of the point $R'$
#   where the ray $FP$ meets the circle about $F$ of radius $2a$.
#
# > **Lemma 1.** $Q = Q'$. In 3D: parabolic projection = central projection to the sphere followed by
# > stereographic projection from the north pole.
#
# The project builds both points from these words (`proofs/lemma1_parabolic_stereographic.py`). For the
# image point of the direction $(x, y)$:

# %%
show(r"Q_{\text{Def. 1}}", QUANTITIES["lemma1.def1"].value[0])
show(r"Q'_{\text{Def. 2}}", QUANTITIES["lemma1.def2"].value[0])

# %% [markdown]
# They look different; multiply the second by $(y+\sqrt{x^2+y^2})/(y+\sqrt{x^2+y^2})$ and use
# $(\sqrt{x^2+y^2})^2 - y^2 = x^2$. The engine proves it by the same algebra: $s=\sqrt{x^2+y^2}$ becomes
# an auxiliary symbol with the side relation $s^2 = x^2+y^2$, and the numerator of $Q - Q'$ reduces to zero
# modulo that relation. The paper's synthetic proof (Fig. 3) is checked step by step as well:

# %%
show_claims(
    "lemma1.2d",
    "lemma1.3d",
    "lemma1.circle_parabola",
    "lemma1.proof.FRX_isosceles",
    "lemma1.proof.RFN_isosceles",
    "lemma1.proof.CX_QX",
    "lemma1.proof.C_is_Q",
)

# %% [markdown]
# ### Figure 2, computed
#
# The points of the proof are derived symbolically (`lemma1.proof_points()`); we evaluate them with
# numpy for $a = 1$. The parabola and the circle are drawn as the loci of $R$ and $R'$ when the
# direction of $P$ turns, so the curves themselves come from the construction.

# %%
a_val = 1.0
pts = lemma1.proof_points()
num = {k: sp.lambdify((S.x, S.y, lemma1.a), list(v), "numpy") for k, v in pts.items()}


def point(name, direction):
    return np.array(num[name](direction[0], direction[1], a_val), dtype=float)


# directions all around, except a wedge about the axis (there R runs off to infinity)
theta = np.radians(np.linspace(90 + 32, 450 - 32, 400))
dirs = np.stack([np.cos(theta), np.sin(theta)])
R_curve = np.array(num["R"](dirs[0], dirs[1], a_val), dtype=float)
full = np.linspace(0, 2 * np.pi, 400)
Rp_curve = np.array(num["R'"](np.cos(full), np.sin(full), a_val), dtype=float)

P_dir = (math.cos(math.radians(-35)), math.sin(math.radians(-35)))  # the scene point's direction
P = {k: point(k, P_dir) for k in pts}

fig, axes = plt.subplots(1, 2, figsize=(11, 5), sharey=True)
for ax, title in zip(
    axes, ("Definition 1: orthographic from the parabola", "Definition 2: from N via the circle"), strict=True
):
    ax.axhline(0, color="0.6", lw=0.8)
    ax.axhline(-2 * a_val, color="0.3", lw=1, ls="--")
    ax.text(-3.3, -2 * a_val + 0.08, "directrix d", fontsize=9)
    ax.text(-3.3, 0.08, r"$\ell$", fontsize=11)
    ax.set_title(title, fontsize=11)
    ax.set_aspect("equal")
    ax.set_xlim(-3.5, 3.5)
    ax.set_ylim(-2.6, 2.6)
    ax.set_xlabel("x")
axes[0].set_ylabel("y")
ax = axes[0]
ax.plot(*R_curve, color="C0", label="parabola (locus of R)")
ax.plot([0, 3.2 * P_dir[0]], [0, 3.2 * P_dir[1]], color="C3", lw=1, label="ray FP")
ax.plot([P["R"][0], P["Q"][0]], [P["R"][1], P["Q"][1]], color="C2", ls=":", label="orthographic to $\\ell$")
for k in ("F", "R", "Q"):
    ax.plot(*P[k], "ko", ms=4)
    ax.annotate(k, P[k], textcoords="offset points", xytext=(5, 5))
ax.legend(loc="upper left", fontsize=8)
ax = axes[1]
ax.plot(*Rp_curve, color="C1", label="circle, radius 2a (locus of R')")
ax.plot(*R_curve, color="C0", alpha=0.25)
ax.plot([0, 3.2 * P_dir[0]], [0, 3.2 * P_dir[1]], color="C3", lw=1)
ax.plot(
    [P["N"][0], P["R'"][0]], [P["N"][1], P["R'"][1]], color="C2", ls=":", label="from N through R' to $\\ell$"
)
ax.plot([P["Q"][0], P["X"][0]], [P["Q"][1], P["X"][1]], color="0.5", lw=0.8, ls="-.", label="line RQ (proof)")
for k in ("F", "N", "R'", "Q'", "Y", "X", "R"):
    ax.plot(*P[k], "ko", ms=4)
    ax.annotate(
        "Q' = C" if k == "Q'" else k, P[k], textcoords="offset points", xytext=(5, -12 if k == "Q'" else 5)
    )
ax.legend(loc="upper left", fontsize=8)
plt.tight_layout()
plt.show()
print("Q = {:.12f},  Q' = {:.12f},  C = {:.12f}".format(P["Q"][0], P["Q'"][0], P["C"][0]))

# %% [markdown]
# In the correct drawing $C$, $Q$ and $Q'$ coincide (the paper's Fig. 3 is "intentionally drawn
# incorrectly" to show them apart). Note also that the circle and the parabola meet on $\ell$ at
# $(\pm 2a, 0)$ and that the directrix touches the circle at $Y$ (claims `lemma1.circle_parabola`,
# `lemma1.directrix_tangent`).

# %% [markdown]
# ## 2. Lemma 2 and Theorem 1: every central catadioptric projection is some $s_{l,m}$ (Section 3)
#
# The mirror conic is given by its focus $F_1$ (the origin), eccentricity $\epsilon$ and semi-latus
# rectum $\lambda$ through the focus-directrix property $|X| = \epsilon y + \lambda$; the image line is
# $y = \mu$. The catadioptric projection (Step 1) intersects the line $F_1P$ with the conic and projects
# both intersection points from the second focus $F_2$ (found by the project from the focus condition)
# to the image line. The sphere model (Step 2) does the same with the unit circle and an *unknown*
# point $B=(0,l)$, image line $y=m$. Its image pair, Eq. (2), in line coordinates $(X, W)$:

# %%
Q1p, Q2p = lemma2.sphere_images_2d_lm()
show(r"Q'_1", Q1p.T)
show(r"F_2", QUANTITIES["lemma2.F2"].value.T)

# %% [markdown]
# ### Figure 4, computed: the focal property of the conics
#
# > *Figure 4.* "In general a conic reflects any ray of light incident with one of its foci (here
# > $F_1$) to a ray of light incident with its other focus ($F_2$). Central catadioptric devices
# > utilize this property and achieve a single effective viewpoint at one of the foci of a conic
# > ($F_1$)."
#
# Step 1 projects from $F_2$ because of this property. We trace it with `proofs.witnesses.optics` for an
# ellipse
# ($\epsilon = 1/2$, $\lambda = 3/2$: light leaving $F_1$) and a hyperbola ($\epsilon = 2$,
# $\lambda = 3/2$, the mirror of Section 4: light from the scene aimed at $F_1$). The reflected rays are
# drawn along the traced directions, a little past $F_2$: that they pass through $F_2$ is what the
# figure shows, and `focal_residual` measures it (the claim `lemma2.focal_reflection`, shown with
# Lemma 2 below, proves the same symbolically). The $F_2$ of the optics (`mirror.second_focus`) is
# compared with the $F_2$ derived above by the project.

# %%
F2_derived = QUANTITIES["lemma2.F2"].value  # homogeneous (0, y, w) in the plane of the axis
lam4 = Fraction(3, 2)
conic_cases = [  # name, eccentricity, directions drawn for the mirror, distance of the light's source
    ("ellipse", Fraction(1, 2), np.linspace(-180, 180, 361), 0.4),
    ("hyperbola", Fraction(2), np.linspace(61, 299, 239), 10),
]
fig4_rows = [
    "| mirror | $F_2$ (optics) | $F_2$ (derived) | largest distance of a reflected ray from $F_2$ |",
    "|---|---|---|---|",
]
fig, axes4 = plt.subplots(1, 2, figsize=(12, 5.4))
for ax, (name, e4, degs, dist) in zip(axes4, conic_cases, strict=True):
    cm = optics.ConicMirror(e4, lam4)
    F2_opt = float(cm.second_focus[2])
    F2_sym = F2_derived.subs({S.eps: sp.Rational(e4.numerator, e4.denominator), S.lam: sp.Rational(3, 2)})
    F2_sym_z = F2_sym[1] / F2_sym[2]
    assert abs(F2_opt - float(F2_sym_z)) < 1e-12  # the optics' F2 is the F2 the project derived
    locus = mirror_locus(cm, degs)
    ax.plot(locus[:, 0], locus[:, 2], color="C0", lw=2, label=f"{name} (traced)")
    ax.axvline(0, color="0.7", lw=0.8)
    with mpmath.workdps(50):
        rays = [
            optics.trace(cm, xz_direction(deg, dist)) for deg in (-150, -120, -90, -70, 75, 100, 130, 165)
        ]
    for k, tr in enumerate(rays):
        R = np.array([float(c) for c in tr.mirror_point])
        d_in = np.array([float(c) for c in tr.incoming_direction])
        d_out = np.array([float(c) for c in tr.reflected_direction])
        assert tr.reaches_camera
        start = R - (np.linalg.norm(R) if name == "ellipse" else 8) * d_in  # F1 itself, or a scene point
        ax.plot(
            [start[0], R[0]],
            [start[2], R[2]],
            color="C3",
            lw=0.9,
            label="light incident with $F_1$" if k == 0 else None,
        )
        if name == "hyperbola":
            ax.plot([R[0], 0], [R[2], 0], color="C3", lw=0.6, ls=":")  # toward F1 (virtual)
        end = R + 1.15 * math.dist(R, (0, 0, F2_opt)) * d_out  # along the traced direction, past F2
        ax.plot(
            [R[0], end[0]],
            [R[2], end[2]],
            color="C2",
            lw=0.9,
            label="reflected light (traced direction)" if k == 0 else None,
        )
    ax.plot(0, 0, "ko")
    ax.annotate(r"$F_1$", (0, 0), textcoords="offset points", xytext=(6, 4))
    ax.plot(0, F2_opt, "ks")
    ax.annotate(r"$F_2$", (0, F2_opt), textcoords="offset points", xytext=(6, 4))
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("z (the mirror axis)")
    ax.set_title(rf"{name}: $\epsilon = {e4}$, $\lambda = 3/2$, $F_2 = (0, 0, {F2_opt:g})$", fontsize=10)
    ax.legend(fontsize=8, loc="lower left" if name == "ellipse" else "upper left")
    worst = max(tr.focal_residual for tr in rays)
    fig4_rows.append(f"| {name} | {F2_opt:g} | ${sp.latex(F2_sym_z)}$ | {mpmath.nstr(worst, 3)} |")
axes4[0].set_xlim(-2.6, 2.6)
axes4[0].set_ylim(-1.5, 3.5)
axes4[1].set_xlim(-5, 5)
axes4[1].set_ylim(-3, 4)
plt.tight_layout()
plt.show()
display(Markdown("\n".join(fig4_rows)))

# %% [markdown]
# **Step 3** asks for $l, m$ independent of the point $(x, y, w)$ making Eq. (1) and Eq. (2) equal up to
# scale. The project *solves* for them (the 2x2 minors, with $\sqrt{x^2+y^2}$ replaced by a symbol, are
# polynomials in $x, y, w$ whose coefficients must vanish: a linear system in $l, m$). There are two
# solutions, one per labelling of the pair; they describe the same projection:

# %%
for sol in lemma2.step3_solutions():
    display(
        Math(rf"\text{{{sol['labelling']}}}:\quad l = {sp.latex(sol['l'])},\qquad m = {sp.latex(sol['m'])}")
    )
show_claims("lemma2.step3.two_solutions", "lemma2.3d.equivalence", "lemma2.focal_reflection")

# %% [markdown]
# > **Theorem 1 (Projective equivalence).** With $\mu=0$ and $\lambda=2p$ (latus rectum $4p$) the four
# > mirrors give $s_{l,m}$ with
#
# The table is computed by `theorem1_projective_equivalence.sphere_parameters(case)` (the parabolic case
# is $\epsilon = 1$; the perspective case the limit $\epsilon\to\infty$ with
# $\lambda = 2f(\epsilon^2-1)/\epsilon$, $\mu=-3f$: a planar mirror at distance $2f$). Each row is then
# re-checked *in 3D*, independently of the 2D lemma, against the case's own mirror.

# %%
rows = [r"\begin{array}{l|c|c|c}", r"\text{case} & l & m & F_2 \\ \hline"]
for case in thm1.CASES:
    l_c, m_c = thm1.sphere_parameters(case)
    F2 = thm1.mirror(case)[1]
    rows.append(rf"\text{{{case}}} & {sp.latex(l_c)} & {sp.latex(m_c)} & {sp.latex(F2.T)} \\")
rows.append(r"\end{array}")
display(Math("\n".join(rows)))
show_claims(*(f"theorem1.{case}.equivalence" for case in thm1.CASES), "theorem1.corollary3.reciprocal")

# %% [markdown]
# The $m$ column uses the sign of $s_{l,m}$ (image plane $z=-m$; the paper: "note that we have changed the
# sign of $m$"), hence the `convention` in the verdicts.
#
# **Corollary 3.** $l(\epsilon) = 2\epsilon/(1+\epsilon^2)$ is invariant under $\epsilon\mapsto 1/\epsilon$:
# an elliptic mirror and a hyperbolic mirror of reciprocal eccentricity have the same second projection
# centre. On a logarithmic $\epsilon$ axis the graph is symmetric about $\epsilon=1$.
#
# ### Figure 5, computed
#
# Left: where $B$ sits on the sphere's axis for several mirrors. Right: $l(\epsilon)$, evaluated from the
# *derived* expression (lambdified), with the four cases.

# %%
l_of_eps = sp.lambdify(S.eps, lemma2.lemma2_l(), "numpy")
eps_grid = np.logspace(-2, 2, 801)
l_grid = l_of_eps(eps_grid)
assert np.allclose(l_grid, l_of_eps(1 / eps_grid))  # Corollary 3, numerically

fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(12, 4.8), gridspec_kw={"width_ratios": [1, 1.6]})
t = np.linspace(0, 2 * np.pi, 300)
ax0.plot(np.cos(t), np.sin(t), color="0.3")
ax0.axvline(0, color="0.7", lw=0.8)
examples = [
    (0.3, "C0", r"elliptic $\epsilon=0.3$ / hyperbolic $\epsilon=1/0.3$"),
    (1.0, "C1", r"parabolic $\epsilon=1$: north pole"),
    (0.6, "C2", r"elliptic $\epsilon=0.6$ / hyperbolic $\epsilon=1/0.6$"),
    (1e9, "C3", r"perspective $\epsilon\to\infty$: centre"),
]
S_pt = np.array([math.sin(math.radians(125)), math.cos(math.radians(125))])  # one point of the sphere
ax0.plot(*S_pt, "k*", ms=9)
ax0.annotate("sphere point", S_pt, textcoords="offset points", xytext=(-70, -4), fontsize=8)
z_img = -1.15  # a common image plane, for the picture
s_plus = lemma2.spherical_projection_pair(S.l, S.m)[0]  # the derived s_{l,m}, '+' root
s_u = sp.lambdify((S.l, S.m, S.x, S.y, S.z), s_plus[0] / s_plus[2], "numpy")
for e, col, lab in examples:
    lv = float(l_of_eps(e))
    ax0.plot(0, lv, "o", color=col, ms=7, label=lab)
    u_img = s_u(lv, -z_img, S_pt[0], 0.0, S_pt[1])  # image of the sphere point under s_{l,-z_img}
    ax0.plot([0, u_img], [lv, z_img], color=col, lw=0.8, ls="--")
    ax0.plot(u_img, z_img, "|", color=col, ms=10)
ax0.axhline(z_img, color="0.5", lw=1)
ax0.text(0.3, z_img + 0.05, "image plane", fontsize=8)
ax0.set_aspect("equal")
ax0.set_xlim(-1.6, 1.3)
ax0.set_ylim(-1.3, 1.3)
ax0.set_xlabel("x")
ax0.set_ylabel("z")
ax0.set_title("second projection centre B = (0, 0, l)", fontsize=10)
ax0.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13))

ax1.semilogx(eps_grid, l_grid, color="k")
ax1.axvspan(1e-2, 1, color="C0", alpha=0.08)
ax1.axvspan(1, 1e2, color="C2", alpha=0.08)
ax1.text(0.03, 0.05, "elliptic", color="C0")
ax1.text(3, 0.05, "hyperbolic", color="C2")
ax1.annotate(
    r"perspective: $\epsilon\to\infty$, $l\to 0$",
    (100, 0.02),
    textcoords="offset points",
    xytext=(-150, 70),
    fontsize=8,
    arrowprops={"arrowstyle": "->", "color": "0.4"},
)
ax1.plot(1, 1, "o", color="C1")
ax1.annotate("parabolic: l = 1", (1, 1), textcoords="offset points", xytext=(8, -4))
for e, col, _ in examples[:1] + examples[2:3]:
    lv = float(l_of_eps(e))
    ax1.plot([e, 1 / e], [lv, lv], "o--", color=col, lw=0.8)
    ax1.annotate(
        f"l({e:g}) = l(1/{e:g}) = {lv:.3f}",
        (1 / e, lv),
        textcoords="offset points",
        xytext=(8, -3),
        fontsize=8,
        color=col,
    )
ax1.set_xlabel(r"eccentricity $\epsilon$ (log scale)")
ax1.set_ylabel(r"$l(\epsilon) = $" + f"${sp.latex(lemma2.lemma2_l())}$")
ax1.set_ylim(0, 1.08)
ax1.set_title("height of the second projection centre (derived)", fontsize=10)
plt.tight_layout()
plt.show()

# %% [markdown]
# ## 3. Point images: the hyperbolic double covering (Section 3.1)
#
# For $0 < l < 1$ (elliptic and hyperbolic mirrors) $B$ lies strictly inside the sphere. In the paper's
# words: "Points on the sphere at a height below this second projection center are in one-to-one mapping
# with points of the plane. Points on the sphere at exactly the same height as the projection point are
# mapped to the line at infinity. Points on the sphere above the projection point are also in
# one-to-one correspondence with points of the plane. [...] it is actually a double covering."
#
# The project proves both halves: the two sphere points over one image point (`point_images.lift_pair`,
# the line from $B$ through the image point cut with the sphere) lie on opposite sides of $B$, and the
# points at the height of $B$ have $W = 0$:

# %%
show_claims("point_images.hyperbolic.two_sheets", "point_images.hyperbolic.infinity")

# %% [markdown]
# ### Figure 6, computed
#
# > *Figure 6.* "Points below the point $B$ are projected to the lower copy of the plane; points above the
# > point $B$ are projected to the upper copy of the plane. Points at the same height as $B$ are projected
# > to the line at infinity. Notice that the images $Q_1$ and $Q_2$ are near each other but are
# > respectively projected from points $P_1$ and $P_2$ which are not near each other."
#
# We take the hyperbolic mirror $\epsilon = 2$, so $l = l(2) = 4/5$, and $m = 6/5$. Both $s_{l,m}$ (from
# `spherical_projection_pair`) and the lift (from `lift_pair`) are the derived sympy expressions,
# lambdified. $Q_1$ and $Q_2$ are two nearby image points; $P_1$ is the lift of $Q_1$ below $B$ and $P_2$
# the lift of $Q_2$ above $B$. *Left:* the cross-section $y = 0$. The ray from $B$ through a point below
# $B$ meets the image plane $z = -m$ (the lower copy); through a point above $B$ it meets it only behind
# $B$, so we draw the upper copy as the image plane reflected through $B$ (its coordinate $u$ runs the
# other way), where that ray arrives forward. The dotted line shows where $Q_2$ lands in the one image
# plane: next to $Q_1$. *Right:* the image coordinate $u$ of the sphere point at angle $\theta$ from the
# north pole, with the sign of the homogeneous $W$ choosing the copy: every $u$ is reached twice.

# %%
l6 = lemma2.lemma2_l().subs(S.eps, 2)  # the derived l(eps) at eps = 2: 4/5
m6 = sp.Rational(6, 5)
lf6, mf6 = float(l6), float(m6)
s_pair = lemma2.spherical_projection_pair(S.l, S.m)[0]  # '+' root: the sphere point in the direction of X
s_num = sp.lambdify((S.l, S.m, S.x, S.y, S.z), list(s_pair), "numpy")  # homogeneous (U, V, W)
lift_num = sp.lambdify((S.l, S.m, S.x, S.y), [list(Sp) for Sp in point_images.lift_pair(S.l, S.m)], "numpy")


def lifts(u):
    """The two sphere points over the image point (u, 0): (below B, above B)."""
    pts = sorted((np.array(p, dtype=float) for p in lift_num(lf6, mf6, u, 0.0)), key=lambda p: p[2])
    assert pts[0][2] < lf6 < pts[1][2]  # claim point_images.hyperbolic.two_sheets, numerically
    return pts


def image_u(p):
    U, _, W = s_num(lf6, mf6, *p)
    return U / W


u_Q1, u_Q2 = -1.6, -1.75
P1, P2 = lifts(u_Q1)[0], lifts(u_Q2)[1]
assert abs(image_u(P1) - u_Q1) < 1e-12 and abs(image_u(P2) - u_Q2) < 1e-12  # s_{l,m} maps them back

fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(12.5, 5.6), gridspec_kw={"width_ratios": [1.15, 1]})
th = np.radians(np.linspace(-180, 180, 1441))  # angle from the north pole, in the x-z plane
circ = np.stack([np.sin(th), np.zeros_like(th), np.cos(th)])
U6, _, W6 = (np.asarray(c, dtype=float) * np.ones_like(th) for c in s_num(lf6, mf6, *circ))
below, above = W6 > 0, W6 < 0
ax0.plot(np.where(below, circ[0], np.nan), circ[2], color="C0", lw=2.5, label="below B: lower copy")
ax0.plot(np.where(above, circ[0], np.nan), circ[2], color="C3", lw=2.5, label="above B: upper copy")
x_inf = math.sqrt(1 - lf6**2)
ax0.plot([-x_inf, x_inf], [lf6, lf6], "k--", lw=0.8)
ax0.plot([-x_inf, x_inf], [lf6, lf6], "ko", ms=4, label="height of B: line at infinity")
z_up = 2 * lf6 + mf6  # the image plane z = -m reflected through B
ax0.axhline(-mf6, color="C0", lw=1.2)
ax0.text(1.2, -mf6 - 0.25, r"lower copy ($z=-m$), $u \rightarrow$", fontsize=8, color="C0")
ax0.axhline(z_up, color="C3", lw=1.2)
ax0.text(1.2, z_up + 0.1, r"upper copy, $\leftarrow u$", fontsize=8, color="C3")
Bpt = np.array([0.0, lf6])
Q1_pt = np.array([u_Q1, -mf6])
Q2_up = 2 * Bpt - np.array([u_Q2, -mf6])  # the point u_Q2 of the upper copy
ax0.plot([Bpt[0], Q1_pt[0]], [Bpt[1], Q1_pt[1]], color="C0", lw=0.9)
ax0.plot([Bpt[0], Q2_up[0]], [Bpt[1], Q2_up[1]], color="C3", lw=0.9)
ax0.plot([Bpt[0], u_Q2], [Bpt[1], -mf6], color="C3", lw=0.8, ls=":")  # the same ray, behind B
for name6, pnt, off in (
    ("$P_1$", (P1[0], P1[2]), (-22, -4)),
    ("$P_2$", (P2[0], P2[2]), (6, 4)),
    ("$Q_1$", Q1_pt, (-6, -15)),
    ("$Q_2$", (u_Q2, -mf6), (-22, 5)),
    ("$Q_2$ (upper copy)", Q2_up, (6, -12)),
    ("B", Bpt, (6, -3)),
):
    ax0.plot(*pnt, "ks" if name6 == "B" else "ko", ms=5)
    ax0.annotate(name6, pnt, textcoords="offset points", xytext=off, fontsize=9)
ax0.set_aspect("equal")
ax0.set_xlim(-3.2, 3.4)
ax0.set_ylim(-1.7, 3.4)
ax0.set_xlabel("x")
ax0.set_ylabel("z")
ax0.set_title(f"cross-section: l = {l6}, m = {m6}", fontsize=10)
ax0.legend(fontsize=8, loc="upper left")

u6 = np.divide(U6, W6, out=np.full_like(U6, np.nan), where=W6 != 0)
deg6 = np.degrees(th)
ax1.plot(deg6, np.where(below, u6, np.nan), color="C0", lw=2, label=r"$W > 0$ (below B)")
ax1.plot(deg6, np.where(above, u6, np.nan), color="C3", lw=2, label=r"$W < 0$ (above B)")
th_B = math.degrees(math.acos(lf6))
for sgn in (-1, 1):
    ax1.axvline(sgn * th_B, color="k", ls="--", lw=0.8)
ax1.text(th_B + 3, 7, "height of B:\nu at infinity", fontsize=8)
for name6, pnt in (("$P_1$", P1), ("$P_2$", P2)):
    deg_p = math.degrees(math.atan2(pnt[0], pnt[2]))
    ax1.plot(deg_p, image_u(pnt), "ko", ms=5)
    ax1.annotate(
        f"{name6} -> u = {image_u(pnt):.2f}",
        (deg_p, image_u(pnt)),
        textcoords="offset points",
        xytext=(6, -14),
        fontsize=9,
    )
ax1.axhspan(u_Q2, u_Q1, color="0.85")
ax1.set_ylim(-9, 9)
ax1.set_xlim(-180, 180)
ax1.set_xlabel(r"angle $\theta$ of the sphere point from the north pole (degrees)")
ax1.set_ylabel(r"image coordinate $u = U/W$")
ax1.set_title(r"$s_{l,m}$ on the circle $y=0$: a double covering", fontsize=10)
ax1.legend(fontsize=8, loc="lower left")
plt.tight_layout()
plt.show()
print(
    f"|Q1 - Q2| = {abs(u_Q1 - u_Q2):.2f} in the image, |P1 - P2| = {np.linalg.norm(P1 - P2):.2f} on the unit "
    f"sphere (angle {math.degrees(math.acos(np.clip(P1 @ P2, -1, 1))):.0f} deg)"
)

# %% [markdown]
# ## 4. An optical check: reflecting rays off a hyperbolic mirror
#
# `proofs.witnesses.optics` knows nothing of the sphere model: it intersects the line of light with the mirror
# $|X| = \epsilon z + \lambda$, applies the law of reflection at the mirror point (normal = gradient of the
# surface), and intersects the reflected ray with the image plane $z=-\mu$, all at 50 significant digits.
# It also reports how far the reflected ray passes from $F_2$ (the focal property is measured, not
# assumed).
#
# We take $\epsilon = 2$, $\lambda = 3/2$ and put the image plane between the mirror and the camera at
# $F_2$, at $z = -5/4$. Mind the signs: `optics.ConicMirror(eps, lam, mu)` has its image plane at
# $z = -\mu$, while Lemma 2's image line $[0, 1, -\mu]$ is $y = \mu$ (its $y$-intercept), so Lemma 2
# gets $\mu = -5/4$. Lemma 2 (general $\mu$) then gives the sphere model; the two images must agree
# ("up to translation from $\ell'$ to $\ell$": image coordinates are measured in each image plane).

# %%
eps0, lam0, mu0 = sp.Integer(2), sp.Rational(3, 2), sp.Rational(-5, 4)  # mu0: Lemma 2's mu
# optics: image plane z = -mu_optics = mu0 (exact inputs as Fractions)
mirror = optics.ConicMirror(Fraction(2), Fraction(3, 2), Fraction(5, 4))
params = {S.eps: eps0, S.lam: lam0, S.mu: mu0}
l0 = lemma2.lemma2_l().subs(params)
m0 = (-lemma2.lemma2_m()).subs(params)  # s_{l,m} sign convention
display(
    Math(
        rf"\epsilon = {sp.latex(eps0)},\ \lambda = {sp.latex(lam0)},\ \mu = {sp.latex(mu0)}"
        rf"\quad\Longrightarrow\quad l = {sp.latex(l0)},\ m = {sp.latex(m0)}"
    )
)
P1, _ = lemma2.spherical_projection_pair(l0, m0)
model = sp.lambdify((S.x, S.y, S.z), [P1[0] / P1[2], P1[1] / P1[2]], "mpmath")

angles = [-150, -120, -95, -70, 70, 100, 125, 155]  # direction of X from the +z axis, in degrees (x-z plane)
rows = [
    "| direction | traced image u | sphere model u | difference | reflected ray to F2 |",
    "|---|---|---|---|---|",
]
traces = []
with mpmath.workdps(50):
    for ang in angles:
        X = (8 * mpmath.sin(mpmath.radians(ang)), 0, 8 * mpmath.cos(mpmath.radians(ang)))
        tr = optics.trace(mirror, X)
        u_model, _ = model(*X)
        traces.append((X, tr, u_model))
        rows.append(
            f"| {ang} deg | {mpmath.nstr(tr.image[0], 15)} | {mpmath.nstr(u_model, 15)} "
            f"| {mpmath.nstr(abs(tr.image[0] - u_model), 3)} | {mpmath.nstr(tr.focal_residual, 3)} |"
        )
display(Markdown("\n".join(rows)))
assert all(abs(tr.image[0] - u) < mpmath.mpf(10) ** -40 for _, tr, u in traces)

# %%
F2z = float(mirror.second_focus[2])
fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(12, 5.2))
# left: the optics. The mirror is drawn as the locus of traced mirror points.
with mpmath.workdps(50):
    sheet = []
    for ang in np.linspace(-178, 178, 357):
        try:
            sheet.append(
                [
                    float(c)
                    for c in optics.trace(
                        mirror, (math.sin(math.radians(ang)), 0, math.cos(math.radians(ang)))
                    ).mirror_point
                ]
            )
        except optics.NoImageError:
            sheet.append([np.nan] * 3)
sheet = np.array(sheet)
ax0.plot(sheet[:, 0], sheet[:, 2], color="C0", lw=2, label="hyperbolic mirror (traced)")
ax0.axhline(float(mu0), color="0.4", lw=1)
ax0.text(-5.8, float(mu0) + 0.08, r"image plane $z=\mu=-5/4$", fontsize=8)
for X, tr, _ in traces:
    Xf, R = [float(c) for c in X], [float(c) for c in tr.mirror_point]
    u = float(tr.image[0])
    ax0.plot([Xf[0], R[0]], [Xf[2], R[2]], color="C3", lw=0.8)  # incoming light
    ax0.plot([R[0], 0], [R[2], 0], color="C3", lw=0.6, ls=":")  # toward the viewpoint (virtual)
    ax0.plot([R[0], 0], [R[2], F2z], color="C2", lw=0.8)  # reflected, through F2
    ax0.plot(u, float(mu0), "k.", ms=6)
ax0.plot(0, 0, "ko")
ax0.annotate(r"$F_1$", (0, 0), textcoords="offset points", xytext=(5, 5))
ax0.plot(0, F2z, "ks")
ax0.annotate(r"$F_2$ (camera)", (0, F2z), textcoords="offset points", xytext=(6, -4))
ax0.set_xlim(-6, 6)
ax0.set_ylim(-2.6, 3.4)
ax0.set_aspect("equal")
ax0.set_xlabel("x")
ax0.set_ylabel("z (the mirror axis)")
ax0.set_title("optics: law of reflection (proofs.witnesses.optics, 50 digits)", fontsize=10)
ax0.legend(fontsize=8, loc="upper left")
# right: the sphere model with the derived l, m
lf, mf = float(l0), float(m0)
ax1.plot(np.cos(t), np.sin(t), color="C1", lw=2, label="unit sphere")
ax1.axhline(-mf, color="0.4", lw=1)
ax1.text(-2.15, -mf + 0.05, f"image plane z = -m = {-m0}", fontsize=8)
for X, _, u_model in traces:
    Xf = np.array([float(c) for c in X])
    Rp = Xf / np.linalg.norm(Xf)
    u = float(u_model)
    ax1.plot([1.6 * Rp[0], 0], [1.6 * Rp[2], 0], color="C3", lw=0.6, ls=":")
    ax1.plot([Rp[0], 0, u], [Rp[2], lf, -mf], color="C2", lw=0.8)  # the line through R', B and the image
    ax1.plot(u, -mf, "k.", ms=6)
ax1.plot(0, lf, "ks")
ax1.annotate(f"B = (0, 0, {l0})", (0, lf), textcoords="offset points", xytext=(6, 4))
ax1.plot(0, 0, "ko")
ax1.set_xlim(-2.2, 2.2)
ax1.set_ylim(-1.6, 1.7)
ax1.set_aspect("equal")
ax1.set_xlabel("x")
ax1.set_ylabel("z")
ax1.set_title(f"sphere model $s_{{l,m}}$, l = {l0}, m = {m0} (derived)", fontsize=10)
ax1.legend(fontsize=8, loc="upper left")
plt.tight_layout()
plt.show()

# %% [markdown]
# The dots on the two image lines are the same numbers (the table above: they agree to about 50
# digits). The test suite repeats this for all four mirrors and random scene points
# (`tests/test_optical_witness.py`).
#
# ## Exercises
#
# 1. **Halfway up.** For which eccentricities is $B$ halfway between the centre and the north pole
#    ($l = 1/2$)? Solve with the derived $l(\epsilon)$ and check that the answers are reciprocal.
# 2. **Check the printed formula.** Theorem 1 prints $m = \frac{2\epsilon(2p-1)}{1+\epsilon^2}$ for the
#    hyperbolic case. Check it with `proofs.errata.checker.check` against `theorem1.hyperbolic.m`; then check
# the
#    same formula with the sign of $m$ of Lemma 2 (i.e. $-\frac{2\epsilon(2p-1)}{1+\epsilon^2}$) and
#    read the counterexample.
# 3. **Reciprocal mirrors, optically.** Trace a few scene points with the hyperbolic mirror
#    $\epsilon = 2$, $\lambda = 2$ and with the elliptic mirror $\epsilon = 1/2$, $\lambda = 2$ (both
#    $\mu = 0$). Compare the images. Which of Theorem 1's formulas predicts what you see?
# 4. **A tilted camera (Note 1).** The paper only treats image lines perpendicular to $F_1F_2$ and says in
#    a footnote that any other line changes the projection "only by a line homography". For the
#    hyperbolic mirror $\epsilon = 2$, $\lambda = 2$, $\mu = 0$, project a few points both to the line
#    $y = 0$ and to the tilted line $x + 3y = 1$ (`proofs.kernel.geometry.quadratic_projection`), and find the
#    $3 \times 3$ matrix that takes the first images to the second. Why does it not depend on the mirror?

# %% [markdown]
# ---
# ## Solutions
# *(The cells below are collapsed in Jupyter; expand them after trying the exercises.)*

# %% jupyter={"source_hidden": true} tags=["solution"]
# Solution 1: solve l(eps) = 1/2 with the derived expression.
sols = sp.solve(sp.Eq(lemma2.lemma2_l(), sp.Rational(1, 2)), S.eps)
display(Math(r"\epsilon \in \left\{" + ", ".join(sp.latex(s) for s in sols) + r"\right\}"))
assert sp.simplify(sols[0] * sols[1] - 1) == 0  # reciprocal: one elliptic, one hyperbolic mirror

# %% jupyter={"source_hidden": true} tags=["solution"]
# Solution 2: the printed m holds in the s_{l,m} convention; Lemma 2's sign fails.
v = check("theorem1.hyperbolic.m", r"\frac{2\epsilon(2p-1)}{1+\epsilon^2}")
print("printed:", v.verdict, "| convention:", v.convention)
v = check("theorem1.hyperbolic.m", r"-\frac{2\epsilon(2p-1)}{1+\epsilon^2}")
print("other sign:", v.verdict, "|", v.certificate.detail)

# %% jupyter={"source_hidden": true} tags=["solution"]
# Solution 3: the images are identical. Theorem 1: l = 2 eps/(1+eps^2) and m = 2 eps (2p-1)/(1+eps^2) are
# both invariant under eps -> 1/eps (Corollary 3), so the two mirrors are the same s_{l,m}.
hyp, ell = optics.ConicMirror(2, 2), optics.ConicMirror("0.5", 2)
with mpmath.workdps(50):
    for X in [(1, 0.3, 0.5), (2, -1, -3), (-0.5, 2, 0.25)]:
        a_img, b_img = optics.trace(hyp, X).image, optics.trace(ell, X).image
        print(
            [mpmath.nstr(c, 12) for c in a_img],
            [mpmath.nstr(c, 12) for c in b_img],
            "difference",
            mpmath.nstr(max(abs(a_img[0] - b_img[0]), abs(a_img[1] - b_img[1])), 3),
        )
m_of = thm1.sphere_parameters("hyperbolic")[1]
print("m(1/eps) - m(eps) =", sp.simplify(m_of.subs(S.eps, 1 / S.eps) - m_of))

# %% jupyter={"source_hidden": true} tags=["solution"]
# Solution 4: the last step of q(c, F1, F2, l) is the projection of the mirror point R from F2 to the image
# line; for another line l' the map H = (l'.F2) I - F2 l'^T (proofs.kernel.geometry.perspectivity) takes the
# image on l to the image on l' for *every* R, so it cannot depend on the mirror, only on F2.
from proofs.kernel.geometry import perspectivity, quadratic_projection, vec  # noqa: E402

vals = {S.eps: 2, S.lam: 2, S.mu: 0}
Q, F2 = lemma2.conic_2d().subs(vals), lemma2.second_focus_2d().subs(vals)
perpendicular, tilted = vec(0, 1, 0), vec(1, 3, -1)  # y = 0 and x + 3y = 1
H = perspectivity(F2, tilted)
display(Math(r"F_2 = " + sp.latex(F2.T) + r",\quad H = " + sp.latex(H)))
for P_ in (vec(1, 2, 1), vec(-3, 1, 1), vec(2, -5, 1)):
    _, images = quadratic_projection(Q, lemma2.F1, F2, perpendicular, P_)
    _, tilted_images = quadratic_projection(Q, lemma2.F1, F2, tilted, P_)
    for A, T in zip(images, tilted_images, strict=True):
        # proportional homogeneous vectors have a zero cross product (exactly)
        assert all(sp.radsimp(sp.expand(c)) == 0 for c in (H * A).cross(T))
print("H maps every image on y = 0 to the image on x + 3y = 1 (all points: claims note1.* in REPORT.md)")
