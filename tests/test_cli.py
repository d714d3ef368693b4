"""The command line: `python -m proofs check` exit codes and messages, `quantities`."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest


def run(*args: str) -> subprocess.CompletedProcess[str]:
    cmd = [sys.executable, "-m", "proofs", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300, check=False)


def test_check_holds_exit_0():
    r = run("check", "theorem1.hyperbolic.l", r"\frac{2\epsilon}{1+\epsilon^2}")
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines()[0] == "verdict: holds" and "ideal-reduction" in r.stdout
    assert "convention:" not in r.stdout and "undefined where" not in r.stdout


def test_check_names_a_cancelled_denominator_that_vanishes_on_the_domain():
    """2 eps (eps - 2)/((1 + eps^2)(eps - 2)) agrees with l, except at eps = 2 where it is undefined."""
    r = run("check", "theorem1.hyperbolic.l", r"\frac{2\epsilon(\epsilon-2)}{(1+\epsilon^2)(\epsilon-2)}")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0] == "verdict: holds"
    assert [x for x in lines if x.startswith("undefined where: ")] == [
        "undefined where: epsilon - 2 = 0 (a denominator as written, not proven non-zero on the domain)"
    ]
    # eps - 1 > 0 on the whole domain (eps > 1): nothing to name
    r = run("check", "theorem1.hyperbolic.l", r"\frac{2\epsilon(\epsilon-1)}{(1+\epsilon^2)(\epsilon-1)}")
    assert r.returncode == 0 and "undefined where" not in r.stdout, r.stdout


def test_check_a_quantity_with_a_convention_says_so():
    """The report's word for Theorem 1's m (s_{l,m}'s m is minus Lemma 2's): holds-with-convention, exit 0."""
    r = run("check", "theorem1.parabolic.m", "2p-1")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0] == "verdict: holds-with-convention"
    assert any(x.startswith("convention: s_{l,m} uses the image plane") for x in lines), r.stdout


def test_check_imaginary_root_holds_with_convention_exit_0():
    """sqrt(1 - eps^2)^2 is 1 - eps^2 in complex arithmetic, but the root is imaginary for every eps > 1."""
    r = run("check", "theorem1.hyperbolic.l", r"\frac{2\epsilon}{\sqrt{1-\epsilon^2}^2+2\epsilon^2}")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0] == "verdict: holds-with-convention"
    assert any(x.startswith("convention: ") and "not a real formula" in x for x in lines), r.stdout


def test_check_fails_exit_1_with_counterexample():
    r = run("check", "theorem1.hyperbolic.l", r"\frac{2\epsilon}{1-\epsilon^2}")
    assert r.returncode == 1
    assert "verdict: fails" in r.stdout and "counterexample" in r.stdout and "epsilon =" in r.stdout


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("check", "no.such.quantity", "x"), "unknown quantity"),
        (("check", "theorem1.hyperbolic.l", r"\frac{2\epsilon}{"), "does not parse"),
        (("check", "theorem1.hyperbolic.l", r"\frac{2\epsilon}{1+q^2}"), "unknown symbol 'q'"),
        (("check", "theorem1.hyperbolic.l", r"\frac{2\epsilon}{1+\epsilon^2} + n_x"), "not known to"),
        (("check", "line_image.foci", r"((l+m)n_x, (l+m)n_y, \sqrt{1-l^2}-n_z)"), "is a pair"),
    ],
)
def test_check_bad_input_exit_2(args, message):
    r = run(*args)
    assert r.returncode == 2
    assert message in r.stderr, r.stderr


def test_quantities_json_lists_symbols():
    r = run("quantities", "--json")
    assert r.returncode == 0
    rows = {q["name"]: q for q in json.loads(r.stdout)}
    assert "theorem1.hyperbolic.l" in rows and "line_image.conic" in rows
    latex = {s["latex"] for s in rows["theorem1.hyperbolic.l"]["symbols"]}
    assert latex == {r"\epsilon", "p"}
