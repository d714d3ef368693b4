"""The sphere model against OpenCV's unified camera model (cv2.omnidir.projectPoints)."""

from __future__ import annotations

import numpy as np
import pytest

from codegen.gen import catadioptric_np as gen
from proofs.unified_model import from_omnidir, to_omnidir

cv2 = pytest.importorskip("cv2", reason="opencv-contrib-python-headless is a test dependency")


@pytest.mark.parametrize(("l", "m"), [(0.8, 0.9), (1.0, 0.5), (0.3, 2.0), (0.0, 1.5)])
def test_projection_matches_cv2_omnidir(l, m):
    xi, gamma = to_omnidir(l, m)
    rng = np.random.default_rng(3)
    X = rng.normal(size=(500, 3))
    q, _, valid = gen.spherical_projection(l, m, X)
    K = np.array([[gamma, 0.0, 0.0], [0.0, gamma, 0.0], [0.0, 0.0, 1.0]])
    rvec = np.array([[np.pi], [0.0], [0.0]])  # our frame -> OpenCV's: rotation by pi about x
    img, _ = cv2.omnidir.projectPoints(X.reshape(-1, 1, 3), rvec, np.zeros((3, 1)), K, xi, np.zeros((1, 4)))
    img = img.reshape(-1, 2)
    ours = np.column_stack([q[:, 0], -q[:, 1]])  # OpenCV's v axis is reversed
    ok = valid & (np.abs(ours).max(axis=1) < 1e6)
    assert ok.sum() > 300
    err = np.abs(img[ok] - ours[ok]).max(axis=1) / (1 + np.abs(ours[ok]).max(axis=1))
    print(f"l={l}, m={m}: xi={xi}, gamma={gamma}, worst relative difference vs cv2.omnidir = {err.max():.2e}")
    assert err.max() < 1e-9


def test_conversion_round_trip_and_bad_input():
    for l, m in [(0.8, 0.9), (1.0, -0.5), (0.0, 2.0)]:
        assert np.allclose(from_omnidir(*to_omnidir(l, m)), (l, m), rtol=0, atol=1e-15)
    with pytest.raises(ValueError):
        to_omnidir(1.5, 0.0)
    with pytest.raises(ValueError):
        to_omnidir(0.5, -0.5)
    with pytest.raises(ValueError):
        from_omnidir(float("nan"), 1.0)
