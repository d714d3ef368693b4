"""The Earley predictor of proofs.errata.earley parses exactly as lark's own (trees and errors alike)."""

from __future__ import annotations

import lark
import pytest
from sympy.parsing.latex.lark.latex_parser import LarkLaTeXParser

from proofs.errata import earley
from proofs.errata.catalog import load
from proofs.errata.latex import normalise

MALFORMED = [
    r"\frac{2\epsilon}{",
    r"1 + + 2",
    r"\sqrt{1-l^2",
    r"(l+m) \cdot n_x)",
    r"\frac{1}{0} \cdot ",
    r"2 \cdot \epsilon \frac",
    r"n_{x",
    "",
]


def _corpus() -> list[str]:
    """The catalog's formulas as sympy's parser receives them (short ones: the stock parser is slow)."""
    texts = []
    for e in load():
        for t in (e.compare, e.reconstruction, e.raw.get("substituted")):
            if t and len(normalise(t)) <= 80:
                texts.append(normalise(t))
    texts += [r"\frac{2\epsilon}{1+\epsilon^2}", r"(-1)^{i} \cdot \sqrt{1-l^{2}}-n_{z}", "0"]
    return list(dict.fromkeys(texts))


def _outcome(parser: lark.Lark, text: str) -> tuple[str, ...]:
    try:
        return ("tree", repr(parser.parse(text)))
    except lark.exceptions.LarkError as exc:
        return ("error", type(exc).__name__, str(exc))


@pytest.fixture(scope="module")
def parsers() -> tuple[lark.Lark, lark.Lark]:
    stock = LarkLaTeXParser(transform=False).parser
    fast = LarkLaTeXParser(transform=False).parser
    assert earley.speed_up(fast) or lark.__version__ != "1.3.1"  # installed on the lark it was written for
    return stock, fast


def test_same_trees_and_errors_as_lark(parsers):
    stock, fast = parsers
    texts = _corpus() + MALFORMED
    assert len(texts) > 60
    for text in texts:
        assert _outcome(fast, text) == _outcome(stock, text), text


def test_a_predictor_that_skips_too_much_is_caught(parsers):
    """Marking every non-terminal predicted after the first prediction (wrong: not a closure) loses
    parses; the comparison above would see it."""
    stock, _ = parsers
    wrong_edits = (
        earley.EDITS[0],
        (
            earley.EDITS[1][0],
            earley.EDITS[1][1].replace("self._predicted_origins[item.expect]", "self.NON_TERMINALS"),
        ),
    )
    wrong = LarkLaTeXParser(transform=False).parser
    if not earley.speed_up(wrong, wrong_edits):
        pytest.skip(f"lark {lark.__version__}: the predictor is lark's own")
    differ = [t for t in _corpus()[:30] if _outcome(wrong, t) != _outcome(stock, t)]
    assert differ


def test_sympy_reads_with_the_fast_predictor():
    from sympy.parsing.latex.lark import latex_parser

    from proofs.errata.latex import parse

    assert str(parse(r"\frac{2\epsilon}{1+\epsilon^2}")) == "2*epsilon/(epsilon**2 + 1)"
    inner = latex_parser._lark_latex_parser.parser.parser.parser
    assert (getattr(inner, "_predicted_origins", None) is not None) or lark.__version__ != "1.3.1"
