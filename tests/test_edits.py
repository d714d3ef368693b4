"""Textual edits of printed formulas: the changed sub-formulas, and carrying an edit to the printed item."""

from __future__ import annotations

import pytest

from proofs.errata.edits import balanced, candidates, pieces, transfer


@pytest.mark.parametrize(
    "old, new, expected",
    [
        (
            r"(-1)^{i}\sqrt{1-l^{2}-n_{z}})",
            r"(-1)^{i}\sqrt{1-l^{2}}-n_{z})",
            [(r"\sqrt{1-l^{2}-n_{z}}", r"\sqrt{1-l^{2}}-n_{z}")],
        ),
        (
            r"-\frac{-l^2 + n_x^2 + n_y}{(l+m)^2}",
            r"-\frac{-l^2 + n_x^2 + n_y^2}{(l+m)^2}",
            [("n_y", "n_y^2")],
        ),
        (
            r"\left(l\sqrt{1-n_z^2}, 0, ln_z\right)",
            r"\left(-l\sqrt{1-n_z^2}, 0, ln_z\right)",
            [(r"l\sqrt{1-n_z^2}", r"-l\sqrt{1-n_z^2}")],
        ),
        (
            r"a((-1)^{i}s-n_{z}), b((-1)^{i}s-n_{z})",
            r"a((-1)^{i}s+n_{z}), b((-1)^{i}s+n_{z})",
            [("-n_{z}", "+n_{z}")] * 2,
        ),
        (r"- 2(-1)^{i}\epsilon", r"- 2(-1)^{i+1}\epsilon", [("(-1)^{i}", "(-1)^{i+1}")]),
        (r"\frac{l^2 n_x^2}{2}", r"\frac{l^2 n_z^2}{2}", [("n_x^2", "n_z^2")]),
        (
            r"= F_{1} + \frac{1}{(-1)^{i}s - \epsilon y - w}F",
            r"= F_{1} + \frac{\lambda}{(-1)^{i}s - \epsilon y - \lambda w}P",
            [("1", r"\lambda"), ("w", r"\lambda w"), ("F", "P")],
        ),
    ],
)
def test_pieces_are_balanced_and_small(old, new, expected):
    found = pieces(old, new)
    assert found == expected
    assert all(balanced(o) and balanced(n) for o, n in found)


def test_candidates_try_term_signs_before_constants():
    kinds = [(c.kind, c.new_piece) for c in candidates(r"(0, 0, 4p\epsilon, \epsilon^2 - 1)")]
    assert kinds[0] == ("sign", r"-4p\epsilon")
    labels = [c for c in candidates(r"(x, -2(-1)^{i}y)", pair=True) if c.kind == "label"]
    assert labels and labels[0].text == r"(x, -2(-1)^{i+1}y)"


def test_transfer_keeps_the_printed_spelling():
    checked = r"k_{c} l\sqrt{1 - n_z^2} + k_{h} l n_z + k_{i}"
    cand = next(candidates(checked))
    renamed = {"k_{c}": "c", "k_{h}": "h", "k_{i}": "i"}
    assert (
        transfer(r"cl\sqrt{1 - n_z^2} + hln_z + i = 0", checked, cand, renamed)
        == r"-cl\sqrt{1 - n_z^2} + hln_z + i = 0"
    )
    vertex = r"\left(l\sqrt{1-n_z^2}, 0, ln_z\right)"
    cand = next(candidates(vertex))
    printed = r"\mathbf{Q}' \left( l \sqrt{1 - n_z^2}, 0, l n_z \right)^T = 0."
    assert (
        transfer(printed, vertex, cand) == r"\mathbf{Q}' \left( -l \sqrt{1 - n_z^2}, 0, l n_z \right)^T = 0."
    )
