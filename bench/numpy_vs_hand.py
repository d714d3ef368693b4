"""The generated numpy functions against plain hand-written numpy, at N = 10^3 and 10^6.

    python bench/numpy_vs_hand.py [--quick]

The hand-written baselines are what an engineer would write from the paper's closed forms, with no
guards, no masks and no care for cancellation: the image (l + m)(x, y)/(l r - z) of Lemma 2 and the lift
to the unit sphere of Section 3.1 (the ray from (0, 0, l) through (q, -m), its far intersection for l + m >
0). Each round runs every entry once in a fresh random order; the ratio is the median over the rounds of
generated / hand-written (at 10^3 points each entry is the mean of many calls).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from codegen.gen import catadioptric_np as gen  # noqa: E402

L, M = 0.8, 0.9


def hand_projection(l: float, m: float, X: np.ndarray) -> np.ndarray:
    """q = (l + m)(x, y)/(l r - z), r = |X| (Lemma 2), as written from the formula."""
    r = np.sqrt((X * X).sum(axis=1))
    return (l + m) * X[:, :2] / (l * r - X[:, 2])[:, None]


def hand_lift(l: float, m: float, q: np.ndarray) -> np.ndarray:
    """The sphere point B + t ((q, -m) - B), B = (0, 0, l), |.| = 1, the root of the sign of k = l + m
    (the point below B): t = (l k +- sqrt(k^2 + (1 - l^2) |q|^2))/(|q|^2 + k^2) (Section 3.1). Written
    into one preallocated array (faster than stacking columns: the stricter baseline)."""
    k = l + m
    rho2 = (q * q).sum(axis=1)
    sD = np.sqrt(k * k + (1 - l * l) * rho2)
    t = (l * k + sD if k > 0 else l * k - sD) / (rho2 + k * k)
    S = np.empty((len(q), 3))
    S[:, :2] = t[:, None] * q
    S[:, 2] = l - t * k
    return S


def _inputs(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    X = rng.normal(size=(n, 3))
    q = hand_projection(L, M, rng.normal(size=(n, 3)))
    return X, q


def ratios(n: int, rounds: int, rng: np.random.Generator) -> dict[str, float]:
    """generated / hand-written time for the projection and the lift at n points (median over rounds)."""
    X, q = _inputs(rng, n)
    entries: dict[str, Callable[[], Any]] = {
        "projection, generated": lambda: gen.spherical_projection(L, M, X),
        "projection, hand": lambda: hand_projection(L, M, X),
        "lift, generated": lambda: gen.lift(L, M, q),
        "lift, hand": lambda: hand_lift(L, M, q),
    }
    reps = max(1, 2000 // max(1, n // 1000)) if n <= 10**4 else 1
    times: dict[str, list[float]] = {k: [] for k in entries}
    order = np.random.default_rng(5)
    for _ in range(rounds):
        for name in order.permutation(list(entries)):
            fn = entries[name]
            t0 = time.perf_counter()
            for _ in range(reps):
                fn()
            times[name].append((time.perf_counter() - t0) / reps)
    out = {}
    for f in ("projection", "lift"):
        g, h = times[f"{f}, generated"], times[f"{f}, hand"]
        out[f] = statistics.median(a / b for a, b in zip(g, h, strict=True))
        out[f + " us"] = (statistics.median(g) * 1e6, statistics.median(h) * 1e6)
    return out


def main(argv: list[str] | None = None) -> dict[int, dict[str, float]]:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="10^3 and 10^5 points, fewer rounds")
    args = ap.parse_args(argv)
    rng = np.random.default_rng(2)
    sizes = (10**3, 10**5) if args.quick else (10**3, 10**6)
    rounds = 5 if args.quick else 15
    print(f"generated numpy / hand-written numpy (median of {rounds} interleaved rounds)")
    print(f"{'function':<12} {'N':>8} {'generated us':>14} {'hand us':>10} {'generated / hand':>18}")
    results = {}
    for n in sizes:
        r = ratios(n, rounds, rng)
        results[n] = r
        for f in ("projection", "lift"):
            g, h = r[f + " us"]
            print(f"{f:<12} {n:>8} {g:>14.1f} {h:>10.1f} {r[f]:>18.2f}")
    return results


if __name__ == "__main__":
    main()
