"""Bad input never crashes, hangs or passes for a verdict: `python -m proofs check` and `latex.parse`.

Exit codes of ``check``: 0 holds, 1 fails, 2 everything else (bad input, unproven, time limit), always
with one line on stderr and never a traceback.
"""

from __future__ import annotations

import string
import subprocess
import sys
import time

import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from proofs import __main__ as cli
from proofs.errata.latex import LatexError, parse
from proofs.kernel import symbols as S

HYP = "theorem1.hyperbolic.l"  # 2 epsilon / (1 + epsilon^2)
PAR = "theorem1.parabolic.l"  # 1


def run(*args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    cmd = [sys.executable, "-m", "proofs", "check", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False)


def assert_one_line_error(r: subprocess.CompletedProcess[str], *words: str) -> None:
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    assert "Traceback" not in r.stderr, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), r.stderr
    for w in words:
        assert w in lines[0], r.stderr


# each class of bad input: the formula and words its one-line message must contain
BAD = [
    # exact arithmetic
    (r"\frac{1}{0}", "division by zero"),
    (r"\frac{1}{\epsilon - \epsilon}", "division by zero"),
    # not an algebraic formula
    (r"\sin\epsilon", "functions such as sin are not supported"),
    (r"\epsilon = \epsilon", "an equation or inequality"),
    (r"\epsilon > 1", "an equation or inequality"),
    ("100000!", "factorials are not supported"),
    (r"\infty", "infinity"),
    (r"\imaginaryunit", "imaginary unit"),
    ("I", "imaginary unit"),
    (r"\frac{d}{d\epsilon} \epsilon", "derivatives are not supported"),
    # too large: refused before anything huge is built
    (r"10^{10^{10}}", "exponent", "limit of 1000"),
    (r"\epsilon^{1000000000}", "exponent", "limit of 1000"),
    ("1" * 1001, "more than 1000 digits"),
]


@pytest.mark.parametrize(("tex", "words"), [(b[0], b[1:]) for b in BAD], ids=[b[0][:30] for b in BAD])
def test_bad_input_exit_2_one_line(tex, words):
    t0 = time.perf_counter()
    r = run(PAR, "--", tex, timeout=60)
    assert_one_line_error(r, *words)
    assert time.perf_counter() - t0 < 30  # refused, not computed


def test_time_limit_kills_the_check():
    """A legal but expensive formula (a trinomial to the 1000th power) stops at the wall-clock limit."""
    t0 = time.perf_counter()
    r = run("--timeout", "1", HYP, r"(\epsilon+p+1)^{1000}", timeout=60)
    elapsed = time.perf_counter() - t0
    assert_one_line_error(r, "time limit of 1 s reached")
    assert elapsed < 15, elapsed


def test_decimals_are_exact_on_the_command_line():
    r = run(PAR, "--", "1 + 0.00000000000000000001")
    assert r.returncode == 1, (r.stdout, r.stderr)  # 1 + 10^-20 is not 1
    assert "verdict: fails" in r.stdout
    r = run(PAR, "--", r"\frac{0.1+0.2}{0.3}")
    assert r.returncode == 0, (r.stdout, r.stderr)
    assert "verdict: holds" in r.stdout


def test_formula_starting_with_minus_without_dashes():
    r = run(HYP, r"-\frac{2\epsilon}{1+\epsilon^2}")
    assert r.returncode == 1, (r.stdout, r.stderr)  # a verdict, not an argparse error
    assert "verdict: fails" in r.stdout
    r = run(HYP, r"-(-\frac{2\epsilon}{1+\epsilon^2})", "--timeout", "60")
    assert r.returncode == 0, (r.stdout, r.stderr)
    assert "verdict: holds" in r.stdout


def test_help_shows_example_and_exit_codes():
    r = run("--help")
    assert r.returncode == 0
    assert "example:" in r.stdout and "exit codes:" in r.stdout and "--timeout" in r.stdout


def test_broken_pipe_is_quiet():
    """stdout closed before the verdict is printed (as when piped into head): no traceback."""
    cmd = [sys.executable, "-m", "proofs", "check", HYP, r"\frac{2\epsilon}{1-\epsilon^2}"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()  # long before the interpreter has imported sympy
    err = proc.stderr.read()
    assert proc.wait(timeout=120) == 1
    assert "Traceback" not in err and "BrokenPipe" not in err, err


def test_unexpected_exception_is_an_internal_error(monkeypatch):
    def boom(*_args, **_kwargs):
        raise RuntimeError("boom\nsecond line")

    monkeypatch.setattr(cli, "check", boom)
    assert cli._check_result(HYP, "x") == ("", "error: internal error: RuntimeError: boom second line", 2)


def test_formula_after_dashes():
    f = cli.formula_after_dashes
    assert f(["check", HYP, "-x"]) == ["check", "--", HYP, "-x"]
    assert f(["check", HYP, "--", "-x"]) == ["check", "--", HYP, "-x"]
    assert f(["check", HYP, "-x", "--timeout", "5"]) == ["check", "--timeout", "5", "--", HYP, "-x"]
    assert f(["--only", "check", "check", HYP, "-x"]) == ["--only", "check", "check", "--", HYP, "-x"]
    assert f(["quantities", "--json"]) == ["quantities", "--json"]


# latex.parse directly


@pytest.mark.parametrize(
    ("tex", "value"),
    [
        ("0.1", sp.Rational(1, 10)),
        (r"\frac{0.1+0.2}{0.3}", sp.Integer(1)),
        ("1 + 0.00000000000000000001", 1 + sp.Rational(1, 10**20)),
        ("2.5x", sp.Rational(5, 2) * S.x),
        (r"\epsilon^1.5", S.eps ** sp.Rational(3, 2)),
        (r"\epsilon^{0.5}", sp.sqrt(S.eps)),
        ("3.", sp.Integer(3)),
        (r"\epsilon^{1000}", S.eps**1000),
        ("10^{999}", sp.Integer(10) ** 999),
    ],
)
def test_parse_exact(tex, value):
    e = parse(tex)
    assert e == value
    assert not e.atoms(sp.Float)


@pytest.mark.parametrize(
    ("tex", "words"),
    [
        (r"\frac{0}{0}", "division by zero"),
        ("0^{-1}", "division by zero"),
        (r"-\infty", "infinity"),
        (r"\log\epsilon", "functions such as log"),
        (r"\exp{1}", "functions such as exp"),
        (r"\binom{3}{2}", "binomial"),
        (r"\epsilon!", "factorials"),
        (r"\epsilon \le 1", "equation or inequality"),
        (r"\epsilon^{600}\epsilon^{600}", "exponent 1200"),
        (r"(\epsilon^{600})^{2}", "exponent 1200"),
        (r"\epsilon^{-1001}", "exponent"),
        (r"\epsilon^{\frac{3001}{2}}", "exponent 3001/2"),
        ("10^{1000}", "more than 1000 digits"),
        ("((10^{100})^{1000})^{1000}", "more than 1000 digits"),
        ("x" * 10_001, "longer than"),
    ],
)
def test_parse_refuses(tex, words):
    with pytest.raises(LatexError, match=words.replace("(", r"\(").replace("^", r"\^")) as info:
        parse(tex)
    assert "\n" not in str(info.value)


VOCAB = [
    r"\epsilon", "p", "l", "m", "n_x", "n_z", r"\lambda", r"\theta", "x", "i", "I", "d", "e",
    r"\frac{", r"\sqrt{", r"\sqrt[3]{", "{", "}", "(", ")", "[", "]", "|", r"\left(", r"\right)",
    "^", "_", "'", "^T", "+", "-", r"\cdot", r"\times", r"\pm", r"\mp", ",", "=", ">", "!", ".",
    "0", "1", "2", "10", "0.5", "1000000", r"\infty", r"\sin", r"\cos\theta_k", r"\int", r"\sum",
    r"\begin{pmatrix}", r"\end{pmatrix}", "&", r"\\", r"\hat{", r"\mathbf{", r"\,", " ",
]  # fmt: skip


def _parse_or_latex_error(tex: str) -> None:
    try:
        out = parse(tex)
    except LatexError as exc:
        assert str(exc) and "\n" not in str(exc)
        return
    assert not _has_float(out)


def _has_float(out: object) -> bool:
    if isinstance(out, tuple):
        return any(_has_float(c) for c in out)
    assert isinstance(out, sp.Basic | sp.MatrixBase), type(out)
    return bool(out.atoms(sp.Float))


@settings(deadline=None, max_examples=150, derandomize=True)
@given(
    st.one_of(
        st.text(string.printable, max_size=30), st.lists(st.sampled_from(VOCAB), max_size=12).map("".join)
    )
)
def test_parse_returns_sympy_or_latex_error(tex):
    _parse_or_latex_error(tex)
