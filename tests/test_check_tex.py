"""`python -m proofs check-tex FILE` (marked formulas in notes) and the messages of `check`."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from proofs.errata.checker import CheckError, check, counterexample_words
from proofs.errata.latex import LatexError, parse
from proofs.errata.notes import scan

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "notebooks" / "notes_example.tex"

#: the verdict of every mark of notebooks/notes_example.tex, by the line of its formula
EXPECTED = {
    12: ("theorem1.hyperbolic.l", "holds"),
    15: ("theorem1.hyperbolic.F2", "fails"),  # the paper's sign typo
    19: ("theorem1.perspective.lambda", "holds"),
    23: ("theorem1.corollary3.l_prime", "holds"),  # \frac{1}{\epsilon'}
    29: ("line_image.parabolic.radius", "holds"),
    31: ("line_image.eccentricity", "fails"),  # |n_z| written n_z
    35: ("line_image.foci", "error"),  # a brace left open
    38: ("lemma3.l_dual", "holds"),
}


def run(*args: str, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    cmd = [sys.executable, "-m", "proofs", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False, cwd=ROOT)


@pytest.fixture(scope="module")
def example(tmp_path_factory):
    out = tmp_path_factory.mktemp("check_tex") / "verdicts.json"
    r = run("check-tex", str(EXAMPLE), "--json", str(out))
    return r, json.loads(out.read_text())


def test_example_verdict_per_mark(example):
    r, _ = example
    assert r.returncode == 1, (r.stdout, r.stderr)
    for line, (quantity, verdict) in EXPECTED.items():
        assert f"notes_example.tex:{line}: {quantity}: {verdict}\n" in r.stdout, (line, r.stdout)
    assert "8 marked formulas: error 1, fails 2, holds 5" in r.stdout
    assert "Traceback" not in r.stdout + r.stderr


def test_example_json_one_entry_per_mark(example):
    _, rows = example
    marks = [k for k, ln in enumerate(EXAMPLE.read_text().splitlines()) if ln.lstrip().startswith("% check:")]
    assert len(rows) == len(marks) == len(EXPECTED)
    assert {r["line"]: (r["quantity"], r["verdict"]) for r in rows} == EXPECTED
    for r in rows:
        assert set(r) == {
            "line",
            "quantity",
            "latex",
            "verdict",
            "certificate",
            "convention",
            "undefined_where",
            "fix",
        }
    by_line = {r["line"]: r for r in rows}
    # the wrong formula with a one-edit correction gets it; the counterexample is in words
    assert "sign" in by_line[15]["fix"] and r"- 4 \epsilon p" in by_line[15]["fix"]
    assert "derived" in by_line[31]["certificate"] and "yours" in by_line[31]["certificate"]
    assert "residual" not in by_line[31]["certificate"]
    # the malformed one: where in the formula, and where in the file
    assert "never closed" in by_line[35]["certificate"] or "does not close" in by_line[35]["certificate"]
    assert "line 35, column" in by_line[35]["certificate"]


def test_all_hold_exits_0_and_markdown_marks(tmp_path):
    md = tmp_path / "notes.md"
    md.write_text(
        "# Notes\n\n<!-- check: theorem1.parabolic.m -->\n$$ m = 2p - 1 $$\n\n"
        "```\n<!-- check: no.such.quantity -->\n$$ x $$\n```\n"
        "<!-- check: theorem1.hyperbolic.l -->\n"
        "Inline: $l = \\frac{2\\epsilon}{1+\\epsilon^2}$ as in Fig. 5.\n"
    )
    r = run("check-tex", str(md))
    assert r.returncode == 0, (r.stdout, r.stderr)
    # m of s_{l,m} is minus Lemma 2's m: the report's word, and the convention
    assert "notes.md:4: theorem1.parabolic.m: holds-with-convention\n" in r.stdout
    assert "    convention: s_{l,m} uses the image plane" in r.stdout
    assert "notes.md:11: theorem1.hyperbolic.l: holds\n" in r.stdout
    assert "2 marked formulas: holds 1, holds-with-convention 1" in r.stdout  # the fenced block is not read


def test_imaginary_roots_and_cancelled_denominators_are_named(tmp_path):
    """As ``check`` prints them: the convention of an imaginary root, the zeros of a cancelled denominator."""
    notes = tmp_path / "notes.tex"
    notes.write_text(
        "% check: theorem1.hyperbolic.l\n\\[ \\frac{2\\epsilon}{\\sqrt{1-\\epsilon^2}^2+2\\epsilon^2} \\]\n"
        "% check: theorem1.hyperbolic.l\n"
        "\\[ \\frac{2\\epsilon(\\epsilon-2)}{(1+\\epsilon^2)(\\epsilon-2)} \\]\n"
    )
    out = tmp_path / "v.json"
    r = run("check-tex", str(notes), "--json", str(out))
    assert r.returncode == 0, (r.stdout, r.stderr)
    assert "notes.tex:2: theorem1.hyperbolic.l: holds-with-convention\n" in r.stdout
    assert "notes.tex:4: theorem1.hyperbolic.l: holds\n" in r.stdout
    assert "    undefined where: epsilon - 2 = 0 (a denominator as written)" in r.stdout
    imaginary, removable = json.loads(out.read_text())
    assert "not a real formula" in imaginary["convention"] and imaginary["undefined_where"] == []
    assert removable["convention"] is None and removable["undefined_where"] == ["epsilon - 2 = 0"]


def test_bad_input_reported_with_its_line_and_the_rest_checked(tmp_path):
    notes = tmp_path / "bad.tex"
    notes.write_text(
        "% check: theorem1.hyperbolic.L\n\\[ 1 \\]\n"  # unknown quantity: the closest name is proposed
        "% check: theorem1.parabolic.l\n\n"  # a mark with no formula after it
        "% check: theorem1.parabolic.l\n\\[ 1 \\]\n"
    )
    r = run("check-tex", str(notes))
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert (
        "bad.tex:2: theorem1.hyperbolic.L: error" in r.stdout
        and "did you mean theorem1.hyperbolic.l" in r.stdout
    )
    assert "bad.tex:3: theorem1.parabolic.l: error\n    a mark with no formula after it" in r.stdout
    assert "bad.tex:6: theorem1.parabolic.l: holds" in r.stdout


def test_one_time_limit_for_the_whole_run(tmp_path):
    notes = tmp_path / "slow.tex"
    notes.write_text(
        "".join(
            f"% check: line_image.foci\n\\[ ((l+m)n_x, (l+m)n_y, \\pm\\sqrt{{1-l^2}}-n_z + {k}) \\]\n"
            for k in range(4)
        )
    )
    r = run("check-tex", str(notes), "--timeout", "0.5")
    assert r.returncode == 2
    assert r.stdout.count("not checked: the time limit of 0.5 s was reached") == 4, r.stdout


def test_scan_align_rows_and_equations():
    text = "\n".join(
        [
            r"% check: theorem1.parabolic.m",  # one mark for every row of the align
            r"\begin{align*}",
            r"  m &= 2p - 1 \label{eq:m} \\",
            r"    &= 2p-1,",
            r"\end{align*}",
            r"\begin{align}",
            r"  a &= b \\",  # not marked: not checked
            r"% check: line_image.foci",
            r"  f_i &= ((l+m)n_x, (l+m)n_y, \\",  # a formula broken over two rows
            r"      &\quad \pm\sqrt{1-l^2}-n_z)",
            r"\end{align}",
            r"% check: theorem1.parabolic.l",
            r"$$ a = b = c $$",
        ]
    )
    got = [(f.line, f.quantity, f.latex, f.error) for f in scan(text)]
    assert got[0] == (3, "theorem1.parabolic.m", "2p - 1", None)
    assert got[1] == (4, "theorem1.parabolic.m", "2p-1", None)
    assert got[2][:2] == (9, "line_image.foci") and "\\pm" in got[2][2] and "\\\\" not in got[2][2]
    assert got[3][0] == 13 and "chain of equations" in got[3][3]
    assert len(got) == 4


# -- messages ------------------------------------------------------------------------------------------


def test_unknown_quantity_proposes_the_closest_names():
    with pytest.raises(CheckError) as e:
        check("theorem1.hyperbolic.L", "1")
    assert "did you mean theorem1.hyperbolic.l" in str(e.value)


def test_unknown_symbol_lists_the_quantitys_own_symbols():
    with pytest.raises(CheckError) as e:
        check("theorem1.hyperbolic.l", r"\frac{2\epsilon}{1+q^2}")
    msg = str(e.value)
    assert "unknown symbol 'q'" in msg and r"\epsilon, p" in msg
    assert "n_x" not in msg and "lambda" not in msg


@pytest.mark.parametrize(
    ("latex", "column", "words"),
    [
        (r"\frac{2\epsilon}{1+\epsilon^2}}", 31, "closes nothing"),
        (r"2\epsilon(1+", 10, "never closed"),
        (r"0.25 \epsilon + * 2", 17, "expected an operand"),  # the column of the input, not of the rewrite
        (r"\pm\sqrt{2} + * 2", 15, "unexpected '*'"),
        ("1 + ", 4, "ends too early"),
    ],
)
def test_parse_error_names_the_users_column_and_what_was_expected(latex, column, words):
    with pytest.raises(LatexError) as e:
        parse(latex)
    msg = str(e.value)
    assert e.value.column == column and f"column {column}" in msg and words in msg, msg
    assert "Expected one of" not in msg


def test_counterexample_in_words():
    v = check("theorem1.hyperbolic.l", r"\frac{2\epsilon}{1-\epsilon^2}")
    words = counterexample_words(v)
    assert words.startswith("at \\epsilon = ") and "derived " in words and ", yours " in words
    assert "smaller by" in words or "larger by" in words
    assert "residual" not in words
    r = run("check", "theorem1.hyperbolic.l", r"\frac{2\epsilon}{1-\epsilon^2}")
    assert r.returncode == 1 and "counterexample: at \\epsilon = " in r.stdout and "residual" not in r.stdout


def test_output_piped_into_head_ends_quietly():
    for args in ("quantities", f"check-tex {EXAMPLE}"):
        r = subprocess.run(
            f"{sys.executable} -m proofs {args} | head -1",
            shell=True,
            capture_output=True,
            text=True,
            timeout=300,
            cwd=ROOT,
            check=False,
        )
        assert r.stdout.count("\n") == 1 and r.stderr == "", (args, r.stderr)


def test_help_shows_examples_and_exit_codes():
    for sub in ("check", "check-tex"):
        r = run(sub, "--help")
        assert r.returncode == 0 and "example" in r.stdout and "exit codes:" in r.stdout, r.stdout
