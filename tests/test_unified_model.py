"""The sphere model against OpenCV's unified camera model (cv2.omnidir.projectPoints)."""

from __future__ import annotations

import numpy as np
import pytest

from codegen import cbuild
from codegen.functions import spec
from codegen.gen import catadioptric_np as gen
from proofs.paper.sec_x_unified_model import from_omnidir, to_omnidir

cv2 = pytest.importorskip("cv2", reason="opencv-contrib-python-headless is a test dependency")


@pytest.mark.parametrize(("l", "m"), [(0.8, 0.9), (1.0, 0.5), (0.3, 2.0), (0.0, 1.5)])
def test_projection_matches_cv2_omnidir(l, m):
    # the generated conversion; proofs.paper.sec_x_unified_model agrees:
    xi, gamma = gen.omnidir_parameters(l, m)
    assert (xi, gamma) == to_omnidir(l, m)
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


def test_generated_conversion_c_and_numpy(tmp_path):
    ffi, lib = cbuild.load(cbuild.compile_library(tmp_path))
    for l, m in [(0.8, 0.9), (1.0, -0.5), (0.0, 2.0), (0.25, 1e300)]:
        status, out = cbuild.call_scalar(ffi, lib, spec("omnidir_parameters"), (l, m))
        assert status == lib.CAT_OK and (out["xi"][0], out["gamma"][0]) == gen.omnidir_parameters(l, m)
        back = gen.sphere_from_omnidir(*gen.omnidir_parameters(l, m))
        assert back[0] == l and abs(back[1] - m) <= 2 * np.spacing(abs(l + m))
        xg = gen.omnidir_parameters(l, m)
        status, out = cbuild.call_scalar(ffi, lib, spec("sphere_from_omnidir"), xg)
        assert status == lib.CAT_OK and (out["l"][0], out["m"][0]) == back
    for bad in ((1.5, 1.0), (0.5, 0.0), (float("nan"), 1.0)):
        with pytest.raises(ValueError, match="sphere_from_omnidir: "):
            gen.sphere_from_omnidir(*bad)
        status, out = cbuild.call_scalar(ffi, lib, spec("sphere_from_omnidir"), bad)
        assert status == lib.CAT_INVALID_PARAMETERS and np.isnan(out["l"][0])
    with pytest.raises(ValueError, match="omnidir_parameters: invalid parameters: l \\+ m must be nonzero"):
        gen.omnidir_parameters(0.5, -0.5)
