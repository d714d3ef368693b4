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
# # Lecture 4: Calibration from lines
#
# *Companion to Geyer & Daniilidis (IJCV 2001), Section 5 (Figs. 9 and 10).*
#
# A perspective camera cannot be calibrated from the images of lines alone; a catadioptric camera can,
# because the projection brings the line at infinity in from infinity (the fronto-parallel horizon).
#
# * **Counting.** Perspective: every line adds 2 constraints and 2 unknowns, *always 3 short*.
#   Parabolic: a line image is a circle (3 constraints) for 2 new unknowns: **3 lines** suffice.
#   Hyperbolic: a conic (5 constraints) for 2 unknowns: **2 lines** suffice.
# * **Fig. 9.** In the parabolic case, the sphere whose equator is a line-image circle contains the point
#   $(c_x, c_y, 2f)$ above the image centre ($2f$ is the radius of the horizon). Three such spheres meet
#   in $(c_x, c_y, \pm 2f)$: image centre and focal length at once.
# * **Eq. (4).** With noise, minimise
#   $\sum_i \big((d^i_x - c_x)^2 + (d^i_y - c_y)^2 + 4f^2 - r_i^2\big)^2$ over $(c_x, c_y, f)$, where
#   $(d^i, r_i)$ are the fitted circles.
#
# The certified statements come from `proofs.paper.sec5_calibration` (exact Jacobian ranks, the sphere
# through $(c_x, c_y, 2f)$, Eq. (4) as a linear least-squares problem); the numbers from the project's
# numeric calibration `proofs.witnesses.calibrate` (circle fits, the closed form of Eq. (4), a final
# Levenberg-Marquardt refinement). Plan (about 25 minutes): counting; Fig. 9; Eq. (4); a synthetic
# Fig. 10 (calibration and rectification of a planar grid); exercises.

# %%
import math

import matplotlib.pyplot as plt
import numpy as np
import sympy as sp
from IPython.display import Markdown, Math, display

from proofs.errata.report import claims_table
from proofs.kernel import symbols as S
from proofs.kernel.registry import load_all
from proofs.paper import sec3_lemma2_sphere_equivalence as lemma2
from proofs.paper import sec5_calibration as sec5
from proofs.witnesses import calibration as calibrate

load_all()


def show_claims(*ids):
    """Run registered claims and show their verdicts (each must hold: this is a lecture)."""
    display(Markdown(claims_table(ids, require_holds=True)))


# %% [markdown]
# ## 1. Counting unknowns and constraints, made exact
#
# The paper counts: unknowns = intrinsics + 2 per line (the plane's normal), constraints = 3 per circle or
# 5 per conic (or 2 per straight line). The project replaces the counting by the *exact rank* of the
# Jacobian of the observed conics with respect to all unknowns, at a random rational configuration
# (sympy rationals: no rounding). Rank deficit 0 means locally identifiable.

# %%
rows = ["| camera | intrinsics | N = 1 | N = 2 | N = 3 | N = 4 |", "|---|---|---|---|---|---|"]
for case in sec5.CASES:
    exact = sec5.deficits_by_n(case, 1)  # intrinsic directions left free by N lines
    paper = [min(len(sec5.INTRINSICS[case]), sec5.paper_count(case, N)) for N in sec5.NS]
    cells = [f"{int(e)} (paper {p})" for e, p in zip(exact, paper, strict=True)]
    rows.append(f"| {case} | {', '.join(map(str, sec5.INTRINSICS[case]))} | " + " | ".join(cells) + " |")
display(
    Markdown(
        "**Intrinsic directions the line images leave free (exact rank), against the paper's count**\n\n"
        + "\n".join(rows)
    )
)
show_claims(
    "calibration.identifiable.perspective",
    "calibration.identifiable.parabolic",
    "calibration.identifiable.hyperbolic",
    "calibration.count.perspective_symmetry",
)

# %% [markdown]
# The perspective deficit 3 is structural: for any two perspective cameras there is a change of the
# normals that produces the same line images (last claim), so no number of lines helps.
#
# ## 2. Figure 9: the sphere through $(c_x, c_y, 2f)$
#
# For the parabolic camera with image centre $c$ and focal length $f$ (horizon radius $2f$), the line
# image of the plane with normal $\hat n$ is the circle with
# $d = c - 2f\,(n_x, n_y)/n_z$ and $r^2 = 4f^2/n_z^2$, derived from the line-image conic $C_{\hat n}$ of
# Lecture 2 (`calibration.parabolic.circle`). Hence $|c-d|^2 + (2f)^2 = r^2$: the sphere with equator
# the circle passes through $(c_x, c_y, 2f)$.

# %%
dx_, dy_, r2_ = sec5.circle_centre_formula()
display(Math(r"d = " + sp.latex(sp.Matrix([[dx_, dy_]])) + r",\qquad r^2 = " + sp.latex(r2_)))
show_claims(
    "calibration.parabolic.circle",
    "calibration.parabolic.horizon_antipodal",
    "calibration.parabolic.sphere_fig9",
    "calibration.parabolic.sphere_point",
    "calibration.parabolic.three_spheres",
    "calibration.parabolic.converse",
)

# %%
circle_of = sp.lambdify((S.cx, S.cy, S.f, S.nx, S.ny, S.nz), [dx_, dy_, sp.sqrt(r2_)], "numpy")
c0, f0 = np.array([0.3, -0.2]), 0.5  # a camera, for the picture: horizon radius 2f = 1
normals9 = [np.array(v) / np.linalg.norm(v) for v in ([0.5, 0.3, 0.8], [-0.45, 0.35, 0.85], [0.1, -0.6, 0.8])]
circles9 = [circle_of(c0[0], c0[1], f0, *n) for n in normals9]

fig = plt.figure(figsize=(13, 6))
t = np.linspace(0, 2 * np.pi, 200)
ph, th = np.meshgrid(np.linspace(0, np.pi, 25), np.linspace(0, 2 * np.pi, 49))
for panel, shown in ((1, circles9[:1]), (2, circles9)):
    ax = fig.add_subplot(1, 2, panel, projection="3d")
    ax.plot(
        c0[0] + 2 * f0 * np.cos(t),
        c0[1] + 2 * f0 * np.sin(t),
        0 * t,
        "k--",
        lw=1,
        label="horizon (radius 2f)",
    )
    for k, (ddx, ddy, r) in enumerate(shown):
        col = f"C{k}"
        ax.plot(
            ddx + r * np.cos(t),
            ddy + r * np.sin(t),
            0 * t,
            color=col,
            lw=2,
            label="line image = equator" if k == 0 else None,
        )
        ax.plot_surface(
            ddx + r * np.sin(ph) * np.cos(th),
            ddy + r * np.sin(ph) * np.sin(th),
            r * np.cos(ph),
            color=col,
            alpha=0.12,
            linewidth=0,
        )
    for sgn in (1, -1):
        ax.scatter([c0[0]], [c0[1]], [sgn * 2 * f0], color="k", s=40, depthshade=False)
    ax.text(c0[0], c0[1], 2 * f0 + 0.15, r"$(c_x, c_y, 2f)$")
    ax.plot([c0[0]] * 2, [c0[1]] * 2, [-2 * f0, 2 * f0], "k:", lw=1)
    lim = 2.2
    ax.set_xlim(c0[0] - lim, c0[0] + lim)
    ax.set_ylim(c0[1] - lim, c0[1] + lim)
    ax.set_zlim(-lim, lim)
    # equal scales on the three axes (the box has the data's proportions): the spheres look like spheres
    ax.set_box_aspect([np.ptp(span) for span in (ax.get_xlim(), ax.get_ylim(), ax.get_zlim())])
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(plt.MultipleLocator(1.0))
    ax.set_xlabel("u")
    ax.set_ylabel("v")
    ax.set_zlabel("height above the image plane")
    ax.view_init(elev=22, azim=-55)
    ax.set_title(
        "one line image: its sphere contains (c, 2f)" if panel == 1 else "three spheres meet in (c, +-2f)",
        fontsize=10,
    )
    if panel == 1:
        ax.legend(loc="upper left", fontsize=8)
plt.tight_layout()
plt.show()

# %% [markdown]
# ## 3. Eq. (4) is a linear least-squares problem
#
# Put $u = c_x^2 + c_y^2 + 4f^2$. Each term of Eq. (4) is
# $(|d^i|^2 - r_i^2) - 2d^i_x c_x - 2 d^i_y c_y + u$: **linear** in $(c_x, c_y, u)$. So Eq. (4) is
# $\|A x - b\|^2$ with rows $A_i = (-2d^i_x, -2d^i_y, 1)$, $b_i = r_i^2 - |d^i|^2$, and
# $f = \tfrac12\sqrt{u - |c|^2}$. The engine proves the identity, that the gradient of Eq. (4) in
# $(c_x, c_y, f)$ vanishes exactly at the solutions of the normal equations, that exact circles of three
# lines give back $(c_x, c_y, f)$, and when $A$ is singular:

# %%
A_, b_ = sec5.eq4_system(sec5.DXS, sec5.DYS, [r**2 for r in sec5.RS])
display(Math(r"A = " + sp.latex(A_) + r",\qquad b = " + sp.latex(b_)))
show_claims(
    "calibration.eq4.linear",
    "calibration.eq4.normal_equations",
    "calibration.eq4.recovers",
    "calibration.eq4.det",
)

# %% [markdown]
# ## 4. A synthetic Figure 10: calibrate and rectify a planar grid
#
# `proofs.witnesses.calibrate.render_grid` images a tilted $9\times 9$ planar grid (18 lines, 40 points each)
# with a
# parabolic camera: image centre $(517.3, 503.9)$ px, $f = 200$ px (horizon radius 400 px). First, its
# numeric projection is the derived sphere model $s_{1,m}$ with $1 + m = 2f$, shifted by the centre:

# %%
truth = {"cx": 517.3, "cy": 503.9, "f": 200.0}
K_true = calibrate.camera_matrix(truth["cx"], truth["cy"], 2 * truth["f"])
scene = calibrate.render_grid(K_true)

P1 = lemma2.spherical_projection_pair(1, S.m)[0]
derived = sp.lambdify((S.m, S.x, S.y, S.z), [P1[0] / P1[2], P1[1] / P1[2]], "numpy")
rng = np.random.default_rng(2001)
X = scene.origin + rng.uniform(-1, 1, (50, 1)) * scene.axes[0] + rng.uniform(-1, 1, (50, 1)) * scene.axes[1]
u, v = derived(2 * truth["f"] - 1, X[:, 0], X[:, 1], X[:, 2])
gap = np.abs(np.column_stack([u + truth["cx"], v + truth["cy"]]) - calibrate.project(X, 1.0, K_true)).max()
print(f"max |calibrate.project - derived s_(1,m)| over 50 grid points: {gap:.1e} px")
print(f"sphere model against the optical ray tracer (paraboloid): {calibrate.optics_witness(scene):.1e} px")

# %% [markdown]
# Now add Gaussian noise ($\sigma = 0.5$ px per coordinate) and calibrate: circle fits, Eq. (4) in closed
# form, then a joint refinement of the intrinsics and the 18 normals.

# %%
sigma = 0.5
noisy = [P + sigma * rng.standard_normal(P.shape) for P in scene.lines]
result = calibrate.calibrate_parabolic(noisy)
rows = ["| | c_x (px) | c_y (px) | f (px) |", "|---|---|---|---|"]
rows.append(f"| truth | {truth['cx']:.2f} | {truth['cy']:.2f} | {truth['f']:.2f} |")
rows.append("| Eq. (4), closed form | " + " | ".join(f"{v:.2f}" for v in result.closed_form) + " |")
rows.append(f"| refined | {result.cx:.2f} | {result.cy:.2f} | {result.f:.2f} |")
rows.append(f"| predicted std | {result.std['cx']:.2f} | {result.std['cy']:.2f} | {result.std['f']:.2f} |")
display(
    Markdown("\n".join(rows) + f"\n\nRMS distance of the points to their line images: {result.rms:.3f} px")
)

N_est, U_est = calibrate.plane_from_pencils(result.normals, scene.family)
angle = math.degrees(math.acos(min(1.0, abs(float(N_est @ scene.normal)))))
print(
    f"grid plane normal: estimated {np.round(N_est, 4)}, true {np.round(scene.normal, 4)}, "
    f"error {angle:.3f} deg"
)

# %%
image = calibrate.render_image(scene)
plane_xy = calibrate.rectify_points(np.vstack(noisy), 1.0, result.K, N_est, U_est)  # grid points, rectified
rectified = calibrate.rectify_image(image, 1.0, result.K, N_est, U_est, extent=1.05 * np.abs(plane_xy).max())

fig, axes = plt.subplots(1, 3, figsize=(15, 5.2))
axes[0].imshow(image, cmap="gray")
axes[0].set_title("synthetic parabolic image of a planar grid", fontsize=10)
ax = axes[1]
for k, (P, circ) in enumerate(zip(noisy, result.circles, strict=True)):
    col = "C0" if scene.family[k] == 0 else "C3"
    ax.plot(P[:, 0], P[:, 1], ".", color=col, ms=2)
    ax.plot(circ.cx + circ.r * np.cos(t), circ.cy + circ.r * np.sin(t), color=col, lw=0.6, alpha=0.7)
ax.plot(
    result.cx + 2 * result.f * np.cos(t),
    result.cy + 2 * result.f * np.sin(t),
    "k--",
    lw=1.2,
    label="estimated horizon (radius 2f)",
)
ax.plot(result.cx, result.cy, "k+", ms=12)
ax.set_xlim(0, 1024)
ax.set_ylim(1024, 0)
ax.set_aspect("equal")
ax.set_xlabel("u (px)")
ax.set_ylabel("v (px)")
ax.legend(fontsize=8, loc="lower left")
ax.set_title(
    f"points (noise {sigma} px) and fitted circles; parallel lines meet\nat vanishing points", fontsize=10
)
axes[2].imshow(rectified, cmap="gray")
axes[2].set_title("rectified: reprojection to a plane parallel to the grid", fontsize=10)
for a in (axes[0], axes[2]):
    a.set_xticks([])
    a.set_yticks([])
plt.tight_layout()
plt.show()

# %% [markdown]
# In the rectified view the grid lines are straight and meet at right angles again: lines are mapped to
# lines and angles are preserved, as in the paper's Fig. 10 (right).
#
# ## Exercises
#
# 1. **Two lines are not enough.** Try Eq. (4) with the circles of only two of the grid lines
#    (`calibrate.eq4_closed_form`). What happens, and which claim of `calibration_section5` explains it?
# 2. **One family is not enough.** Calibrate with the 9 lines of one family only (parallel lines in space).
#    Why does it fail? (Hint: where are the circle centres?)
# 3. **Noise.** Calibrate at $\sigma = 0, 0.5, 1, 2$ px (5 trials each) and plot the focal-length error
#    against the predicted standard deviation.

# %% [markdown]
# ---
# ## Solutions
# *(Collapsed in Jupyter; expand after trying.)*

# %% jupyter={"source_hidden": true} tags=["solution"]
# Solution 1: two spheres meet in a circle, so (c_x, c_y, f) is a one-parameter family; A^T A is singular.
two = [calibrate.fit_circle(P) for P in scene.lines[:1] + scene.lines[-1:]]
try:
    calibrate.eq4_closed_form(two)
except ValueError as exc:
    print("ValueError:", exc)
show_claims("calibration.eq4.two_circles_singular", "calibration.eq4.two_circles_rank")

# %% jupyter={"source_hidden": true} tags=["solution"]
# Solution 2: parallel lines have normals on one great circle (orthogonal to their common direction), so
# the circle centres c - 2f (n_x, n_y)/n_z are collinear: det A = 0 (claim calibration.eq4.det).
one_family = [P for P, fam in zip(scene.lines, scene.family, strict=True) if fam == 0]  # exact data
try:
    calibrate.calibrate_parabolic(one_family)
except ValueError as exc:
    print("ValueError:", exc)
show_claims("calibration.degenerate.parabolic_parallel", "calibration.degenerate.parabolic_two_pencils")

# %% jupyter={"source_hidden": true} tags=["solution"]
# Solution 3: errors grow linearly with the noise and match the predicted standard deviation.
levels, trials = [0.0, 0.5, 1.0, 2.0], 5
err, pred = [], []
for s in levels:
    e_f, p_f = [], []
    for _ in range(trials):
        res = calibrate.calibrate_parabolic([P + s * rng.standard_normal(P.shape) for P in scene.lines])
        e_f.append(abs(res.f - truth["f"]))
        p_f.append(res.std["f"])
    err.append(np.sqrt(np.mean(np.square(e_f))))
    pred.append(np.mean(p_f))
fig, ax = plt.subplots(figsize=(6, 4))
ax.plot(levels, err, "o-", label="RMS |f - f_true| (5 trials)")
ax.plot(levels, pred, "s--", label="predicted std of f")
ax.set_xlabel("noise sigma (px)")
ax.set_ylabel("focal length error (px)")
ax.legend()
plt.show()
