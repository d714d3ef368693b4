"""The derivation cache of `check`: the same values, keyed by the sources, never used by the verification."""

from __future__ import annotations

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
    env = {"CATADIOPTRIC_CACHE": str(tmp_path), "PATH": "/usr/bin:/bin"}
    args = [
        sys.executable,
        "-m",
        "proofs",
        "check",
        "theorem1.hyperbolic.l",
        r"\frac{2\epsilon}{1-\epsilon^2}",
    ]
    runs = [
        subprocess.run(
            [sys.executable, "-m", "proofs", "check", *extra, "theorem1.hyperbolic.l", tex],
            capture_output=True,
            text=True,
            env=env,
            timeout=300,
        )
        for extra in ([], [], ["--no-cache"])
    ]
    assert [r.returncode for r in runs] == [1, 1, 1]
    assert (
        runs[0].stdout.splitlines()[:2] == runs[1].stdout.splitlines()[:2] == runs[2].stdout.splitlines()[:2]
    )
    assert any(tmp_path.rglob("theorem1.hyperbolic.l.srepr"))
