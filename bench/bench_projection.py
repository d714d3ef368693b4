"""Benchmark: points per second of the spherical projection s_{l,m}, with the worst ULP error of each.

    python bench/bench_projection.py [--quick]

Entries, all measured in the same run: the generated C batch function (compiled with the flags of
codegen.cbuild.FLAGS), the generated numpy function, a plain hand-written numpy implementation of
(l+m)(x, y)/(l r - z), and a plain copy of the same number of bytes (the memory-bandwidth baseline:
24 bytes read and 34 written per point, as the C batch does). The machine is shared and its speed
drifts, so every entry is timed in rounds (see round_times): a ratio is an entry's time over the copy's
in the same round, the median over the rounds; points per second are the best round's. Two modes:
"warm" (an entry's data in the caches) and "interleaved" (each run after the others). Each mode also
prints the generated numpy's time over the hand-written numpy's (median over rounds), and over a plain
numpy function with the generated one's outputs (both images and the mask; not an issue baseline).
The accuracy column is the worst error in ULP against a 60-digit mpmath evaluation, on random
well-conditioned points (condition number <= 4) and on points near the axis with l = 1 (where the
direct form cancels). The C library is built three times from the same source: with
codegen.cbuild.FLAGS (the default: on x86-64 glibc the loader picks the host's AVX-512/AVX2/baseline clone
of the batch loop), with -DCAT_NO_TARGET_CLONES added (the baseline alone: SSE2 vectors) and with
-march=native added (the host's vector width throughout).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import mpmath
import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from codegen import cbuild  # noqa: E402
from codegen.gen import catadioptric_np as gen  # noqa: E402

COPY = "copy of the same bytes"


def hand_numpy(l: float, m: float, X: np.ndarray) -> np.ndarray:
    r = np.sqrt((X * X).sum(axis=1))
    return (l + m) * X[:, :2] / (l * r - X[:, 2])[:, None]


def hand_numpy_same_outputs(l: float, m: float, X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The generated function's outputs (both images and the validity mask), written plainly: not an
    issue baseline, the price of the generated function's accuracy and NaN discipline."""
    with np.errstate(all="ignore"):
        r = np.sqrt((X * X).sum(axis=1))
        lr = l * r
        q = (l + m) * X[:, :2] / (lr - X[:, 2])[:, None]
        qa = -(l + m) * X[:, :2] / (lr + X[:, 2])[:, None]
        valid = np.isfinite(q).all(axis=1)
    return q, qa, valid


def machine() -> str:
    """The CPU and its widest vector extension (what -march=native builds for): results depend on both."""
    try:
        info = Path("/proc/cpuinfo").read_text()
    except OSError:
        return "unknown CPU"
    fields = dict(
        (k.strip(), v.strip()) for k, _, v in (line.partition(":") for line in info.splitlines()) if v
    )
    flags = set(fields.get("flags", "").split())
    isa = next((f for f in ("avx512f", "avx2", "avx", "sse4_2") if f in flags), "sse2")
    cores = info.count("processor\t:")
    return f"{fields.get('model name', 'unknown CPU')}, {cores} cores, widest vectors: {isa}"


def cv2_projection(l: float, m: float, X: np.ndarray) -> np.ndarray | None:
    """cv2.omnidir.projectPoints with the matching parameters (proofs.paper.sec_x_unified_model), in our
    image axes."""
    try:
        import cv2
    except ImportError:
        return None
    cv2.setNumThreads(1)  # like every other entry; OpenCV's pool threads also spin after a call
    from proofs.paper.sec_x_unified_model import to_omnidir

    xi, gamma = to_omnidir(l, m)
    K = np.array([[gamma, 0.0, 0.0], [0.0, gamma, 0.0], [0.0, 0.0, 1.0]])
    rvec = np.array([[np.pi], [0.0], [0.0]])
    img, _ = cv2.omnidir.projectPoints(X.reshape(-1, 1, 3), rvec, np.zeros((3, 1)), K, xi, np.zeros((1, 4)))
    img = img.reshape(-1, 2)
    return np.column_stack([img[:, 0], -img[:, 1]])


def reference(l: float, m: float, X: np.ndarray) -> np.ndarray:
    out = np.empty((len(X), 2))
    with mpmath.workdps(60):
        L, M = mpmath.mpf(l), mpmath.mpf(m)
        for i, (x, y, z) in enumerate(X):
            x, y, z = mpmath.mpf(x), mpmath.mpf(y), mpmath.mpf(z)
            den = L * mpmath.sqrt(x * x + y * y + z * z) - z
            out[i] = [float((L + M) * x / den), float((L + M) * y / den)]
    return out


def ulp_error(got: np.ndarray, ref: np.ndarray) -> float:
    ok = np.isfinite(ref).all(axis=1)
    g, r = got[ok], ref[ok]
    bad = ~np.isfinite(g)
    if bad.any():
        return float("inf")
    return float(np.max(np.abs(g - r) / np.spacing(np.abs(r) + np.finfo(float).tiny)))


def round_times(entries: dict[str, Callable[[], object]], rounds: int, mode: str) -> dict[str, list[float]]:
    """Per entry, its time in each of ``rounds`` rounds; a round runs every entry in turn.

    ``warm``: in a round, an entry runs three times back to back and its time is the best of the last two
    (its data are then in the caches: the best case of every entry, the copy's most of all).
    ``interleaved``: once per round, so each run starts after the others have used the caches (as inside
    a pipeline). Ratios are taken within a round, so a slow spell of the shared machine, which lasts
    longer than a round, changes an entry and its baseline alike; the order is a fresh (seeded) random
    permutation in every round, so no entry always follows the same one (cv2 leaves the caches cold; a
    rotation of a fixed order would keep every entry behind the same neighbour).
    """
    times: dict[str, list[float]] = {name: [] for name in entries}
    runs = 3 if mode == "warm" else 1
    names = list(entries)
    order = np.random.default_rng(7)
    for _ in range(rounds):
        for name in order.permutation(names):
            run = entries[name]
            best = float("inf")
            for k in range(runs):
                t0 = time.perf_counter()
                run()
                if k or runs == 1:
                    best = min(best, time.perf_counter() - t0)
            times[name].append(best)
    return times


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="smaller sizes and fewer repeats")
    args = ap.parse_args(argv)
    rng = np.random.default_rng(1)
    tmp = Path(tempfile.mkdtemp())
    ffi, lib = cbuild.load(cbuild.compile_library(tmp))
    # the same source with the host's vector width (AVX2/AVX-512 where present), and with the baseline
    # (SSE2) alone; still -std=c99, so no floating-point contraction: identical results
    builds = {"C batch (generated)": lib}
    other = (("C batch, -march=native", "-march=native"), ("C batch, SSE2 only", "-DCAT_NO_TARGET_CLONES"))
    for name, flag in other:
        try:
            builds[name] = cbuild.load(cbuild.compile_library(tmp / flag.strip("-"), extra=(flag,)))[1]
        except RuntimeError as exc:  # e.g. a compiler that does not know the host
            print(f"no build with {flag}: {str(exc).splitlines()[-1]}")

    def c_batch(l: float, m: float, X: np.ndarray, out: dict, lib: object) -> None:
        n = len(X)
        lib.cat_spherical_projection_batch(
            l,
            m,
            n,
            ffi.from_buffer("double[]", X),
            ffi.from_buffer("double[]", out["q"]),
            ffi.from_buffer("double[]", out["qa"]),
            ffi.from_buffer("unsigned char[]", out["v"]),
            ffi.from_buffer("unsigned char[]", out["va"]),
        )

    # accuracy: random well-conditioned points (hyperbolic l; kappa = 1 + (l r + |z|)/|l r - z| <= 4, i.e.
    # away from the cone l r = z where the image goes to infinity) and near-axis points with l = 1
    # (uniform draws and correctly rounded operations only: the same points on every machine, as in
    # tests/points.py; tests/test_bench.py asserts this column)
    Xr = rng.uniform(-1.0, 1.0, size=(6000, 3))
    rr = np.sqrt((Xr * Xr).sum(axis=1))
    Xr = Xr[1 + (0.8 * rr + np.abs(Xr[:, 2])) / np.abs(0.8 * rr - Xr[:, 2]) <= 4][:2000]
    # z > 0 near the axis: l r - z cancels in the direct form when l = 1
    Xa = np.column_stack(
        [rng.uniform(-1e-7, 1e-7, 2000), rng.uniform(-1e-7, 1e-7, 2000), rng.uniform(0.01, 1.0, 2000)]
    )
    cases = [("random, l=0.8", 0.8, 0.9, Xr), ("near axis, l=1", 1.0, 1.5, Xa)]
    acc: dict[str, list[float]] = {
        **{name: [] for name in builds},
        "numpy (generated)": [],
        "numpy (hand-written)": [],
        "numpy (hand, same outputs)": [],
    }
    have_cv2 = cv2_projection(0.8, 0.9, np.ones((1, 3))) is not None
    if have_cv2:
        acc["cv2.omnidir.projectPoints"] = []
    for _, l, m, X in cases:
        ref = reference(l, m, X)
        out = {
            "q": np.empty((len(X), 2)),
            "qa": np.empty((len(X), 2)),
            "v": np.empty(len(X), np.uint8),
            "va": np.empty(len(X), np.uint8),
        }
        for name, built in builds.items():
            c_batch(l, m, np.ascontiguousarray(X), out, built)
            acc[name].append(ulp_error(out["q"], ref))
        acc["numpy (generated)"].append(ulp_error(gen.spherical_projection(l, m, X)[0], ref))
        with np.errstate(all="ignore"):
            acc["numpy (hand-written)"].append(ulp_error(hand_numpy(l, m, X), ref))
            acc["numpy (hand, same outputs)"].append(ulp_error(hand_numpy_same_outputs(l, m, X)[0], ref))
        if have_cv2:
            acc["cv2.omnidir.projectPoints"].append(ulp_error(cv2_projection(l, m, X), ref))

    sizes = (10**3, 10**5) if args.quick else (10**3, 10**6)
    repeats = 5 if args.quick else 15  # rounds
    print(f"machine: {machine()}")
    print("(time / copy in this table: over a numpy copy of the same bytes, timed from Python; the goal's "
          "baseline, a C copy timed from C, is bench/batch.py's)")
    print(f"compiler flags: {' '.join(cbuild.FLAGS)}")
    print(
        f"{'mode':<12} {'N':>8} {'entry':<27} {'points/s':>12} {'time / copy':>14} "
        f"{'worst ULP (random; near axis l=1)':>36}"
    )
    for mode, n in [(mode, n) for mode in ("warm", "interleaved") for n in sizes]:
        X = np.ascontiguousarray(rng.normal(size=(n, 3)))
        out = {
            "q": np.empty((n, 2)),
            "qa": np.empty((n, 2)),
            "v": np.empty(n, np.uint8),
            "va": np.empty(n, np.uint8),
        }
        src = np.empty(n * 24, np.uint8)
        dst = np.empty(n * 34, np.uint8)
        src[:] = 1

        def copy(dst: np.ndarray = dst, src: np.ndarray = src, n: int = n) -> None:
            dst[: n * 24] = src
            dst[n * 24 :] = src[: n * 10]

        entries: dict[str, Callable[[], object]] = {
            **{name: (lambda X=X, out=out, built=built: c_batch(0.8, 0.9, X, out, built))
               for name, built in builds.items()},
            "numpy (generated)": lambda X=X: gen.spherical_projection(0.8, 0.9, X),
            "numpy (hand-written)": lambda X=X: hand_numpy(0.8, 0.9, X),
            "numpy (hand, same outputs)": lambda X=X: hand_numpy_same_outputs(0.8, 0.9, X),
            COPY: copy,
        }
        if have_cv2:
            entries["cv2.omnidir.projectPoints"] = lambda X=X: cv2_projection(0.8, 0.9, X)
        times = round_times(entries, repeats, mode)
        base = times[COPY]
        rows = []
        for name, ts in times.items():
            ratio = statistics.median(t / c for t, c in zip(ts, base, strict=True))
            rows.append((ratio, name, n / min(ts)))
        for ratio, name, rate in sorted(rows):
            a = acc.get(name)
            acc_s = f"{a[0]:.2g}; {a[1]:.2g}" if a else "-"
            print(f"{mode:<12} {n:>8} {name:<27} {rate:>12.3g} {ratio:>14.2f} {acc_s:>36}")
        gen_t = times["numpy (generated)"]
        over = {k: statistics.median(g / h for g, h in zip(gen_t, times[k], strict=True))
                for k in ("numpy (hand-written)", "numpy (hand, same outputs)")}
        print(f"{mode:<12} {n:>8} numpy generated / hand-written: {over['numpy (hand-written)']:.2f} "
              f"(/ hand, same outputs: {over['numpy (hand, same outputs)']:.2f})")


if __name__ == "__main__":
    main()
