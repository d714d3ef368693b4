"""The derivation cache of `check`: the same values, keyed by the sources, never used by the verification."""

from __future__ import annotations

import os
import subprocess
import sys

import sympy as sp

from proofs.kernel import cache
from proofs.kernel.registry import QUANTITIES


def test_round_trip_gives_the_derived_values(tmp_path, monkeypatch):
    monkeypatch.setenv("CATADIOPTRIC_CACHE", str(tmp_path))
    for name in ("theorem1.hyperbolic.l", "line_image.conic", "lemma2.R_prime"):
        v = QUANTITIES[name].value
        cache.store(name, v)
        back = cache.load(name)
        assert sp.srepr(back) == sp.srepr(v)
    assert cache.directory().parent == tmp_path and len(cache.directory().name) == 32


def test_a_damaged_entry_is_derived_again(tmp_path, monkeypatch):
    monkeypatch.setenv("CATADIOPTRIC_CACHE", str(tmp_path))
    d = cache.directory()
    d.mkdir(parents=True)
    (d / "theorem1.hyperbolic.l.srepr").write_text("Integer(")
    assert cache.load("theorem1.hyperbolic.l") is None


def test_check_with_and_without_the_cache_agree(tmp_path):
    env = {**os.environ, "CATADIOPTRIC_CACHE": str(tmp_path)}
    tex = r"\frac{2\epsilon}{1-\epsilon^2}"
    runs = []
    for extra in ([], [], ["--no-cache"]):
        cmd = [sys.executable, "-m", "proofs", "check", *extra, "theorem1.hyperbolic.l", tex]
        runs.append(subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300))
    assert [r.returncode for r in runs] == [1, 1, 1], [r.stderr for r in runs]
    first = [r.stdout.splitlines()[:2] for r in runs]
    assert first[0] == first[1] == first[2], first
    assert any(tmp_path.rglob("theorem1.hyperbolic.l.srepr"))
