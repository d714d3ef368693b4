"""Point sets shared by the tests of the generated code."""

from __future__ import annotations

import numpy as np


def directions(rng: np.random.Generator, n: int) -> np.ndarray:
    """``n`` random unit vectors (rows)."""
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)
