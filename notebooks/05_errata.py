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
# # Lecture 5: What the checker found in the paper, and how to check a formula yourself
#
# *Companion to Geyer & Daniilidis (IJCV 2001): the printed formulas against the derivations.*
#
# `proofs/paper_catalog.toml` transcribes every displayed formula and quantitative sentence of the paper
# **as printed** (from the markdown conversion, never corrected). Each entry names the derived quantity it
# should equal; `proofs.errata.catalog.judge(entry)` parses the printed LaTeX and asks the proof engine:
#
# | verdict | meaning |
# |---|---|
# | `holds` / `-with-convention` | agrees with the derivation (exact certificate) / under a stated convention|
# | `typo` | the printed formula fails (exact rational counterexample); the corrected formula is given |
# | `garbled` | conversion damage, not the authors' (the entry says why); the reconstruction is checked |
# | `wrong-claim` | a sentence whose formula fails |
# | `unproven` | not decided (no derived quantity attached yet, or the LaTeX cannot be read) |
# | `definition`, `cited` | states no result of the paper |
#
# Plan (about 20 minutes): run the catalog; the table of everything that does not simply hold; a look
# at two findings; then `proofs.errata.checker.check` on formulas of your own; exercises.

# %%
import collections
import signal
import time

import matplotlib.pyplot as plt
import numpy as np
import sympy as sp
from IPython.display import Markdown, Math, display

from proofs.errata import catalog
from proofs.errata.checker import CheckError, check, undefined_where, verdict_word
from proofs.kernel.engine import recheck
from proofs.kernel.registry import QUANTITIES, load_all

load_all()

# %% [markdown]
# ## 1. The catalog

# %%
entries = catalog.load()
kinds = collections.Counter(e.kind for e in entries)
with_formula = [e for e in entries if e.quantity and e.compare and not e.cited]
display(
    Markdown(
        f"{len(entries)} entries: "
        + ", ".join(f"{n} {k}" for k, n in kinds.most_common())
        + f". **{len(with_formula)}** state a formula with a derived quantity to compare with; "
        f"{sum(1 for e in entries if e.claims)} sentences are decided by registered claims "
        "(those are the claims run in Lectures 1-4)."
    )
)
e = next(x for x in entries if x.id == "thm1.case1.F2")
display(
    Markdown(
        f"An entry, `{e.id}` ({e.where}):\n\n* printed: `{e.printed}`\n* compare: `{e.compare}`\n"
        f"* quantity: `{e.quantity}`, relation `{QUANTITIES[e.quantity].relation}`"
    )
)

# %% [markdown]
# ## 2. Judging the printed formulas
#
# Judging the whole catalog takes minutes of CPU: every `holds` is an exact Groebner-basis reduction,
# every failure triggers a search for a one-edit correction, and the step-by-step entries of Lemma 2's
# proof and of Appendix 1 are large matrices. For the lecture we judge the printed formulas of
# **Theorem 1 and Sections 3.1 to 5** (line images, duality, calibration), each entry with a time cap
# and the whole run with a time budget (on a slow machine the last entries are listed as not reached).
# Set `SCOPE = ""` and `BUDGET = float("inf")` to judge every formula entry (a few minutes);
# `make verify` writes the complete errata sheet, `REPORT.md`, including the sentences decided by claims.

# %%
SCOPE = (
    "thm1.",
    "sec3_1.",
    "sec3_2.",
    "sec3_3.",
    "sec4.",
    "lemma3.",
    "lemma4.",
    "thm2.",
    "duality.",
    "sec5.",
)
CAP = 10.0  # seconds per entry; an entry over the cap is listed as such (its verdict: make verify)
BUDGET = 35.0  # seconds for the whole run; entries not reached by then are listed as such (slow machines)
chosen = [e for e in with_formula if e.id.startswith(SCOPE)]


class _OverCap(Exception):
    pass


def _over_cap(signum, frame):
    raise _OverCap


def judge_with_cap(entry):
    """catalog.judge(entry), or a row saying that it ran over CAP seconds or raised."""
    t0 = time.perf_counter()
    old = signal.signal(signal.SIGALRM, _over_cap)
    signal.setitimer(signal.ITIMER_REAL, CAP)
    try:
        row = catalog.judge(entry)
    except _OverCap:
        row = {
            "id": f"paper.{entry.id}",
            "where": entry.where,
            "printed": entry.printed,
            "verdict": "over the time cap",
            "reason": f"not decided within {CAP:g} s here",
        }
    except Exception as exc:  # reported, as `python -m proofs` does
        row = {
            "id": f"paper.{entry.id}",
            "where": entry.where,
            "printed": entry.printed,
            "verdict": "error",
            "reason": f"{type(exc).__name__}: {exc}",
        }
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    row["seconds"] = time.perf_counter() - t0
    return row


t0 = time.perf_counter()
results = []
for e in chosen:
    if time.perf_counter() - t0 < BUDGET:
        results.append(judge_with_cap(e))
    else:
        results.append(
            {
                "id": f"paper.{e.id}",
                "where": e.where,
                "printed": e.printed,
                "verdict": "not reached",
                "reason": f"the lecture's budget of {BUDGET:g} s was used up",
            }
        )
wall = time.perf_counter() - t0
counts = collections.Counter(r["verdict"] for r in results)
display(
    Markdown(
        f"Judged **{len(results)}** of the {len(with_formula)} printed formulas in {wall:.1f} s: "
        + ", ".join(f"{k} **{n}**" for k, n in counts.most_common())
    )
)

# %% [markdown]
# The complete verdicts of every catalogued item (formulas *and* sentences) are in the committed
# `report.json`, written by the last `make verify` and checked against a fresh run by the test suite.
# Here are its findings, everything that is not a plain *holds*:

# %%
import json  # noqa: E402
from pathlib import Path  # noqa: E402


def find_report(name="report.json"):
    """The repository's report.json, beside its pyproject.toml: above the working directory (the lectures
    run in notebooks/) or above the imported toolchain's folder. (With the toolchain installed as
    catadioptric.proofs, the file is not next to the package.)"""
    for start in (Path.cwd(), Path(catalog.__file__).resolve().parent):
        for folder in (start, *start.parents):
            if (folder / name).is_file() and (folder / "pyproject.toml").is_file():
                return folder / name
    raise FileNotFoundError(f"{name}: not above {Path.cwd()}; open the lecture in the repository (make lab)")


report_path = find_report()
committed = [r for r in json.loads(report_path.read_text()) if r["id"].startswith("paper.")]
findings = [r for r in committed if r["verdict"] not in ("holds", "definition", "cited")]


def _short(r):
    """The correction (LaTeX source, as code) or the reason, for a table cell."""
    if r.get("correct"):
        return "`" + str(r["correct"])[:90].replace("|", "/").replace("`", "'") + "`"
    return str(r.get("reason") or "")[:90].replace("|", "/")


display(
    Markdown(
        f"`report.json`: {len(committed)} printed items: "
        + ", ".join(f"{k} **{n}**" for k, n in collections.Counter(r["verdict"] for r in committed).items())
        + "\n\n| id | verdict | correct |\n|---|---|---|\n"
        + "\n".join(f"| `{r['id']}` | {r['verdict']} | {_short(r)} |" for r in findings)
    )
)

# %% [markdown]
# Verdicts by section of the paper, over every catalogued item of `report.json` (formulas and sentences,
# the last `make verify`), in the paper's order; the run above judged the formulas of a subset:

# %%
import re  # noqa: E402


def section(where):
    """The paper's section of a catalog entry, from its place ('Sec. 3.2, Eq. (3)', 'Appendix 1'; a
    footnote counts with the section it annotates), and a sort key in the paper's order."""
    m = re.search(r"footnote to (Sec\. [\d.]+)", where) or re.match(r"(Sec\. [\d.]+|Appendix \d+)", where)
    if m is None:
        return "other", (9, ())
    name = m.group(1).rstrip(".")
    number = tuple(int(n) for n in re.findall(r"\d+", name))
    return name, (0 if name.startswith("Sec.") else 1, number)


keys = dict(section(r["where"]) for r in committed)
SECTIONS = sorted(keys, key=keys.get)
VERDICTS = ["holds", "holds-with-convention", "typo", "garbled", "wrong-claim", "unproven", "definition"]
verdicts = [v for v in [*VERDICTS, "cited"] if any(r["verdict"] == v for r in committed)]
verdicts += sorted({r["verdict"] for r in committed} - set(verdicts))
count = collections.Counter((section(r["where"])[0], r["verdict"]) for r in committed)
colours = {
    "holds": "#4c9f70",
    "holds-with-convention": "#9fd5a8",
    "typo": "#d1495b",
    "garbled": "#edae49",
    "wrong-claim": "#8e2c48",
    "unproven": "#9a9a9a",
    "definition": "#d9d9d9",
    "cited": "#b7c7d9",
}
others = iter(f"C{k}" for k in range(10))  # a verdict new to this lecture gets a colour of its own
fig, ax = plt.subplots(figsize=(11, 4.6))
bottom = np.zeros(len(SECTIONS))
for v in verdicts:
    row = np.array([count[s, v] for s in SECTIONS])
    ax.bar(SECTIONS, row, bottom=bottom, label=v, color=colours.get(v) or next(others))
    bottom += row
ax.margins(y=0.06)
ax.set_xlabel("section of the paper")
ax.set_ylabel("catalogued items")
ax.yaxis.set_major_locator(plt.MaxNLocator(integer=True))
ax.set_title(f"every catalogued item of the paper by verdict ({len(committed)} items, report.json)")
ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), title="verdict", title_fontsize=8)
fig.tight_layout()
plt.show()
display(Markdown(", ".join(f"{s}: {sum(count[s, v] for v in verdicts)}" for s in SECTIONS)))

# %% [markdown]
# ### Everything that does not simply hold


# %%
def cell(s, width=110):
    s = str(s or "").replace("|", r"\|").replace("\n", " ")
    return s if len(s) <= width else s[: width - 1] + "…"


rows = ["| entry | where | verdict | printed | correct | reason |", "|---|---|---|---|---|---|"]
for r in results:
    if r["verdict"] in ("holds", "holds-with-convention"):
        continue
    rows.append(
        f"| `{r['id']}` | {r['where']} | **{r['verdict']}** | `{cell(r.get('printed'), 70)}` "
        f"| `{cell(r.get('correct'), 70)}` | {cell(r.get('reason'))} |"
    )
display(Markdown("\n".join(rows)))

# %% [markdown]
# The `typo`, `garbled` and `wrong-claim` rows are the findings. An `unproven` row, when there is one, is
# printed LaTeX the reader cannot parse as is (a matrix torn across a page, a juxtaposition) or an entry
# without a derived quantity yet: not an error of the paper. Two findings in detail.
#
# ### The second focus in Theorem 1
#
# Theorem 1 prints $F_2 = (0, 0, 4p\epsilon, \epsilon^2 - 1)$ for the elliptic and hyperbolic mirrors with
# $F_1$ at the origin. The derivation (the focus condition on the mirror $|X| = \epsilon z + 2p$) gives

# %%
show_F2 = QUANTITIES["theorem1.elliptic.F2"].value
display(Math(r"F_2 = " + sp.latex(show_F2.T) + r"\ \sim\ (0,\ 0,\ -4\epsilon p,\ \epsilon^2 - 1)"))
v = check("theorem1.elliptic.F2", r"(0, 0, 4p\epsilon, \epsilon^2-1)")
print("printed:  ", v.verdict, "|", v.certificate.detail)
v = check("theorem1.elliptic.F2", r"(0, 0, -4p\epsilon, \epsilon^2-1)")
print("corrected:", v.verdict)

# %% [markdown]
# For an ellipse ($\epsilon < 1$) the printed point lies *below* $F_1$, on the wrong side: the sign of
# the third coordinate is lost (the same in case 3). Lemma 2, Step 1, prints
# $F_2 = (0, -2\epsilon, \lambda^{-1}(\epsilon^2-1))$ in 2D, which has the right sign.
#
# ### The foci in Eq. (3)
#
# Eq. (3) as converted reads $f_i = ((l+m)n_x, (l+m)n_y, (-1)^i\sqrt{1-l^2-n_z})$: the radical swallowed
# $n_z$. The same foci are printed correctly in Section 4 and in Appendix 1, so the catalog marks the
# entry `garbled` and checks the reconstruction:

# %%
for tex in (r"((l+m)n_x, (l+m)n_y, (-1)^i\sqrt{1-l^2-n_z})", r"((l+m)n_x, (l+m)n_y, (-1)^i\sqrt{1-l^2}-n_z)"):
    v = check("line_image.foci", tex)
    print(f"{v.verdict:6s} {tex}")

# %% [markdown]
# ## 3. Check a formula yourself
#
# `proofs.errata.checker.check(quantity, latex)` parses the LaTeX with the paper's symbols, brings it to the
# shape of the derived quantity and decides the quantity's relation (`equal`, `proportional` for
# homogeneous objects, `same_pair` for point pairs written with $(-1)^i$). The same is on the command
# line: `python -m proofs check theorem1.hyperbolic.l '\frac{2\epsilon}{1+\epsilon^2}'`. What can be
# checked, and with which symbols:

# %%
rows = ["| quantity | relation | symbols | description |", "|---|---|---|---|"]
for name in (
    "theorem1.hyperbolic.l",
    "theorem1.hyperbolic.m",
    "horizon.radius",
    "lemma3.l_dual",
    "line_image.foci",
    "line_image.conic",
):
    q = QUANTITIES[name]
    rows.append(
        f"| `{name}` | {q.relation} | {', '.join(str(s) for s in q.domain.order)} | {q.description} |"
    )
display(
    Markdown("\n".join(rows) + f"\n\n({len(QUANTITIES)} quantities in all: `python -m proofs quantities`.)")
)

# %% [markdown]
# **A formula that holds.** $l = \frac{2\epsilon}{1+\epsilon^2}$ for the hyperbolic mirror. The
# certificate is an ideal reduction: the residual's numerator is a combination of the side relations,
# with the cofactors kept, so it can be re-checked by plain expansion (`proofs.kernel.engine.recheck`).

# %%
v = check("theorem1.hyperbolic.l", r"\frac{2\epsilon}{1+\epsilon^2}")
print("verdict:    ", v.verdict)
print("certificate:", v.certificate.kind, "-", v.certificate.detail)
print("witness:    ", v.witness)
print("re-checked by expansion:", recheck(v.certificate))

# %% [markdown]
# **A formula that fails.** With the sign in the denominator flipped the engine returns an exact
# admissible point where the two sides differ, with both values: a statement about rational numbers
# anyone can verify by hand.

# %%
v = check("theorem1.hyperbolic.l", r"\frac{2\epsilon}{1-\epsilon^2}")
print("verdict:    ", v.verdict)
print("certificate:", v.certificate.detail)
pt = v.certificate.data["point"]
eps_val = pt[sp.Symbol("epsilon", positive=True)]
display(
    Math(
        rf"\epsilon = {sp.latex(eps_val)}:\quad \frac{{2\epsilon}}{{1+\epsilon^2}} = "
        rf"{sp.latex(2 * eps_val / (1 + eps_val**2))},\qquad \frac{{2\epsilon}}{{1-\epsilon^2}} = "
        rf"{sp.latex(2 * eps_val / (1 - eps_val**2))}"
    )
)

# %% [markdown]
# **Right in complex arithmetic, but not a real formula.** For the hyperbola $\epsilon > 1$, so
# $\sqrt{1-\epsilon^2}$ is imaginary everywhere. Writing $\sqrt{1-\epsilon^2}^2$ for $1-\epsilon^2$ gives
# the right number, yet no real point of the domain makes sense of it; sympy even cancels the root while
# reading the LaTeX. The checker records every root as written, so the verdict says how it was read.
# A cancelled denominator is named too: the formula is undefined where it vanishes.

# %%
v = check("theorem1.hyperbolic.l", r"\frac{2\epsilon}{\sqrt{1-\epsilon^2}^2+2\epsilon^2}")
print("verdict:   ", verdict_word(v))
print("convention:", v.convention)
v = check("theorem1.hyperbolic.l", r"\frac{2\epsilon(\epsilon-2)}{(1+\epsilon^2)(\epsilon-2)}")
print("verdict:   ", verdict_word(v), "- undefined where", ", ".join(undefined_where(v)))

# %% [markdown]
# **Bad input is an error, not a verdict**: an unknown quantity, LaTeX that does not parse, or a symbol
# the quantity does not know raise `CheckError` (exit status 2 on the command line).

# %%
for name, tex in (("theorem1.hyperbolic.l", r"\frac{2\epsilon}{1+\mu^2}"), ("theorem1.hyperbolc.l", "1")):
    try:
        check(name, tex)
    except CheckError as exc:
        print("CheckError:", exc)

# %% [markdown]
# ## Exercises
#
# 1. **Lemma 3's dual parameter.** Check $l' = \sqrt{1-l^2}$ against `lemma3.l_dual`, then the tempting
#    $l' = 1 - l^2$. Verify the counterexample by hand.
# 2. **Find the one-edit fix.** For the printed $F_2$ of Theorem 1, case 3 (`theorem1.hyperbolic.F2`), let
#    the project find a single edit that makes the formula hold (`catalog.smallest_correction`).
# 3. **Which axis is major?** Eq. (3) prints $a = \left|\frac{l(l+m)n_z}{l^2-n_x^2-n_y^2}\right|$ and
#    calls it the minor axis. Check the formula against `line_image.a` (the semi-axis along the line
#    through the image centre) and decide from the derived $a^2 - b^2$ which axis is the major one.

# %% [markdown]
# ---
# ## Solutions
# *(Collapsed in Jupyter; expand after trying.)*

# %% jupyter={"source_hidden": true} tags=["solution"]
# Solution 1
print(check("lemma3.l_dual", r"\sqrt{1-l^2}").verdict)
v = check("lemma3.l_dual", "1-l^2")
print(v.verdict, "|", v.certificate.detail)
l_val = v.certificate.data["point"][sp.Symbol("l", nonnegative=True)]
print(f"by hand: sqrt(1 - l^2) = {sp.sqrt(1 - l_val**2)}, 1 - l^2 = {1 - l_val**2} at l = {l_val}")

# %% jupyter={"source_hidden": true} tags=["solution"]
# Solution 2: the search tries sign, exponent and coefficient edits, each first at two exact points.
fix = catalog.smallest_correction(QUANTITIES["theorem1.hyperbolic.F2"], r"(0, 0, 4p\epsilon, \epsilon^2-1)")
print(fix)

# %% jupyter={"source_hidden": true} tags=["solution"]
# Solution 3: the printed a holds (up to the conventions of | |); a^2 - b^2 >= 0, so a is the MAJOR semi-axis,
# as Appendix 1 says: the sentence after Eq. (3) swaps the names (catalog entry sec3_2.eq3.axes_names).
print("a:", check("line_image.a", r"\left|\frac{l(l+m)n_z}{l^2-n_x^2-n_y^2}\right|").verdict)
from proofs.paper import sec3p2_line_images as line_images  # noqa: E402

diff = sp.factor(line_images.axis_along_squared() - line_images.axis_across_squared())
display(Math(r"a^2 - b^2 = " + sp.latex(diff)))
from proofs.kernel.registry import CLAIMS  # noqa: E402

print("line_image.a_is_major:", CLAIMS["line_image.a_is_major"].run().verdict)

# %% [markdown]
# ---
# ## Check what you write: `check-tex`
#
# The same checks run over your own notes. Mark a formula with a comment on the line before it,
# `% check: QUANTITY` in LaTeX or `<!-- check: QUANTITY -->` in Markdown (before a display `$$...$$`,
# `\[...\]`, an `equation` or `align` environment, or a line with one inline `$...$`); a formula
# `lhs = rhs` is compared by its right side. `python -m proofs check-tex FILE` prints, for every mark,
# the line, the quantity, the verdict, the certificate or the counterexample, and for a wrong formula the
# smallest edit that makes it hold, where one exists. It exits 0 when every marked formula holds, 1 when
# one fails, 2 for bad input (each reported with its line; the rest is still checked).
#
# `notebooks/notes_example.tex` is such a file, with right formulas, two wrong ones and one that does not
# parse:

# %%
import subprocess  # noqa: E402
import sys  # noqa: E402

# the lectures run in notebooks/; else the checkout the toolchain is imported from
places = (Path.cwd(), Path(catalog.__file__).resolve().parents[2] / "notebooks")
notes = next(folder / "notes_example.tex" for folder in places if (folder / "notes_example.tex").is_file())
run = subprocess.run(
    [sys.executable, "-m", "proofs", "check-tex", str(notes)], capture_output=True, text=True, check=False
)
print(run.stdout)
print("exit status:", run.returncode)

# %% [markdown]
# ### Exercise
#
# 4. **Make the notes hold.** Copy `notes_example.tex`, correct the three formulas the run reports (the
#    printed $F_2$: take the proposed edit; the eccentricity: what does the counterexample's sign say
#    about $n_z$?; the foci: close the brace where the error points), and run `check-tex` on your copy
#    until it exits 0.

# %% jupyter={"source_hidden": true} tags=["solution"]
# Solution 4: the three corrections, then the same command on the corrected copy.
import tempfile  # noqa: E402

fixed = (
    notes.read_text()
    .replace(r"(0, 0, 4p\epsilon, \epsilon^2 - 1)", r"(0, 0, -4p\epsilon, \epsilon^2 - 1)")
    .replace(r"{l n_z}", r"{l|n_z|}")
    .replace(r"\pm\sqrt{1-l^2 - n_z)", r"\pm\sqrt{1-l^2} - n_z)")
)
with tempfile.TemporaryDirectory() as tmp:
    copy = Path(tmp) / "my_notes.tex"
    copy.write_text(fixed)
    run = subprocess.run(
        [sys.executable, "-m", "proofs", "check-tex", str(copy)], capture_output=True, text=True, check=False
    )
print(run.stdout.splitlines()[-1], "| exit status:", run.returncode)
