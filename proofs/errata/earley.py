"""lark's Earley predictor without its repeated predictions: the same parses, seven times faster.

sympy reads LaTeX with a lark Earley parser (dynamic lexer, explicit ambiguity), which spends most of a
parse predicting. In each Earley set (one per character of the input), every item that expects a
non-terminal ``N`` adds the items ``N' -> . alpha`` for all the rules ``predictions[N]`` reachable from ``N``
by leftmost derivation, roughly a thousand items for the expression non-terminals of sympy's grammar; the
next item expecting ``N``, or any non-terminal among their origins, adds them again, and each one is
found already in the set (or in the scan buffer) and dropped. A parse of ``0`` builds 5000 items to keep
a few hundred; reading the verification's 149 formulas took about a third of its time.

:func:`speed_up` makes each Earley set predict a non-terminal once. The change is exact:

* the first prediction of ``N`` at position ``i`` adds every item of ``predictions[N]`` to the set or to
  the scan buffer, and neither ever loses an item;
* ``predictions[M]`` is contained in ``predictions[N]`` for every origin ``M`` of a rule in
  ``predictions[N]`` (it is a closure), so after it, a prediction of ``N`` or of such an ``M`` would only
  re-add items that are there; re-adding an item changes neither the set nor its order (an insertion-
  ordered dict), and the items dropped were never queued;
* the held completions (nullable non-terminals) are still processed for every item, as before.

So every Earley set, scan buffer, SPPF node and error holds what it held, in the same order, and the
parse trees are the same (``tests/test_earley.py`` compares them with the stock parser's, on every
formula of the catalog and on malformed input, and shows that a predictor that skips too much is
caught). The patched method is lark's own source with two edits, made only when that source reads
exactly as expected (lark 1.3.1); any other lark is left as it is.
"""

from __future__ import annotations

import inspect
import textwrap
from collections.abc import Callable
from typing import Any

#: the edits, as (lark's text, the replacement), in the dedented source of Parser.predict_and_complete
EDITS = (
    (
        "    held_completions = {}\n",
        "    held_completions = {}\n"
        "    predicted = set()  # the non-terminals whose predictions this set holds\n",
    ),
    (
        "            new_items = []\n"
        "            for rule in self.predictions[item.expect]:\n"
        "                new_item = Item(rule, 0, i)\n"
        "                new_items.append(new_item)\n",
        "            new_items = []\n"
        "            if item.expect not in predicted:\n"
        "                predicted.update(self._predicted_origins[item.expect])\n"
        "                for rule in self.predictions[item.expect]:\n"
        "                    new_item = Item(rule, 0, i)\n"
        "                    new_items.append(new_item)\n",
    ),
)


def _patched(edits: tuple[tuple[str, str], ...] = EDITS) -> Callable[..., Any] | None:
    """lark's ``predict_and_complete`` with ``edits``, or None when its source is not the expected one."""
    try:
        from lark.parsers import earley
    except ImportError:
        return None
    try:
        src = textwrap.dedent(inspect.getsource(earley.Parser.predict_and_complete))
    except (OSError, TypeError):  # no source (e.g. a frozen install): leave lark alone
        return None
    for old, new in edits:
        if src.count(old) != 1:
            return None
        src = src.replace(old, new)
    namespace = dict(vars(earley))  # the function's own globals (deque, Item, ...)
    exec(compile(src, earley.__file__, "exec"), namespace)  # noqa: S102 - lark's source, two edits
    return namespace["predict_and_complete"]


def speed_up(lark_parser: Any, edits: tuple[tuple[str, str], ...] = EDITS) -> bool:
    """Give the Earley parser inside ``lark_parser`` (a ``lark.Lark``) the predictor without repeated
    predictions; True if it now has it. Only this parser object changes, not lark's classes."""
    parser = getattr(getattr(lark_parser, "parser", None), "parser", None)
    if parser is None or not hasattr(parser, "predictions"):
        return False
    if getattr(parser, "_predicted_origins", None) is not None:
        return True
    fast = _patched(edits)
    if fast is None:
        return False
    origins = {n: frozenset(r.origin for r in rules) for n, rules in parser.predictions.items()}
    parser._predicted_origins = origins
    parser.predict_and_complete = fast.__get__(parser)
    return True
