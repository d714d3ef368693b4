"""The README's examples run as written (documentation that cannot drift silently)."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import numpy as np

from codegen import cbuild
from codegen.gen import catadioptric_np as cnp
from codegen.generate import GEN_DIR

README = Path(__file__).resolve().parent.parent / "README.md"


def test_readme_python_blocks_run():
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    assert blocks, "the README has no Python example"
    for code in blocks:
        scope: dict[str, object] = {}
        exec(compile(code, "README.md", "exec"), scope)  # noqa: S102 - our own documentation
        if "valid" in scope:
            assert bool(scope["valid"].all())  # type: ignore[attr-defined]


def test_readme_c_example_compiles_and_agrees_with_numpy(tmp_path):
    """The C example builds with the project's strict flags and prints what the numpy functions give."""
    blocks = re.findall(r"```c\n(.*?)```", README.read_text(), re.S)
    assert len(blocks) == 1, "the README has one C example"
    (tmp_path / "example.c").write_text(blocks[0])
    flags = [f for f in cbuild.FLAGS if f not in ("-shared", "-fPIC")]
    exe = tmp_path / "example"
    subprocess.run(["gcc", *flags, f"-I{GEN_DIR}", "-o", str(exe), str(tmp_path / "example.c"),
                    str(GEN_DIR / "catadioptric.c"), "-lm"], check=True, capture_output=True, text=True)
    out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout
    got = [float(v) for v in re.findall(r"-?\d[\d.e+-]*", out)]
    l, m = cnp.sphere_parameters(1.2, 0.5)
    q, _, valid = cnp.spherical_projection(l, m, [0.3, -0.2, 0.9])
    assert bool(valid)
    assert np.allclose(got, [l, m, *q], rtol=1e-15, atol=0), (out, l, m, q)
