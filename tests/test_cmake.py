"""The top-level CMakeLists.txt: libcatadioptric (static and shared), its header, catadioptric.pc and the
CMake package, built and installed into a temporary prefix; the README's C example compiled against the
installed library through pkg-config with the project's strict flags, run, and compared with numpy."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import tomllib
from pathlib import Path

import numpy as np
import pytest

from codegen import cbuild
from codegen.gen import catadioptric_np as cnp

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
#: the strict flags of the project's own C tests (cbuild.FLAGS), for an executable
STRICT = [f for f in cbuild.FLAGS if f not in ("-shared", "-fPIC")]


def _cmake() -> str:
    found = shutil.which("cmake")
    if found:
        return found
    try:
        import cmake  # pip's cmake: pip install cmake
    except ImportError:
        pytest.skip("cmake not found: install it (apt-get install cmake, or pip install cmake)")
    return str(Path(cmake.CMAKE_BIN_DIR) / "cmake")


def _run(cmd: list[str], **kw) -> subprocess.CompletedProcess[str]:
    done = subprocess.run(cmd, capture_output=True, text=True, check=False, **kw)
    assert done.returncode == 0, f"{' '.join(map(str, cmd))} failed:\n{done.stdout}\n{done.stderr}"
    return done


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(prefix, build dir): configured, built with -Werror and installed into a temporary prefix."""
    if shutil.which("pkg-config") is None:
        pytest.skip("pkg-config not found: install it (apt-get install pkg-config)")
    cmake = _cmake()
    tmp = tmp_path_factory.mktemp("cmake")
    build, prefix = tmp / "build", tmp / "prefix"
    _run(
        [
            cmake,
            "-S",
            str(ROOT),
            "-B",
            str(build),
            f"-DCMAKE_INSTALL_PREFIX={prefix}",
            "-DCATADIOPTRIC_WERROR=ON",
            "-DCMAKE_EXPORT_COMPILE_COMMANDS=ON",
        ]
    )
    _run([cmake, "--build", str(build), "-j", "2"])
    _run([cmake, "--install", str(build)])
    return prefix, build


def _pkg_config(prefix: Path, *args: str) -> list[str]:
    (pc,) = prefix.glob("lib*/pkgconfig/catadioptric.pc")
    env = {**os.environ, "PKG_CONFIG_PATH": str(pc.parent)}
    return _run(["pkg-config", *args, "catadioptric"], env=env).stdout.split()


def test_builds_with_the_documented_flags(installed):
    _, build = installed
    (entry,) = json.loads((build / "compile_commands.json").read_text())
    flags = entry["command"].split()
    assert Path(entry["file"]) == ROOT / "codegen" / "gen" / "catadioptric.c"
    for flag in ("-std=c99", "-O3", "-fno-math-errno", "-ffp-contract=off", "-Werror"):
        assert flag in flags, (flag, entry["command"])
    assert not any(f in ("-ffast-math", "-Ofast") for f in flags)


def test_installs_the_libraries_header_and_pkg_config(installed):
    prefix, _ = installed
    assert (prefix / "include" / "catadioptric.h").read_text() == (
        ROOT / "codegen/gen/catadioptric.h"
    ).read_text()
    (libdir,) = {p.parent for p in prefix.glob("lib*/libcatadioptric.a")}
    assert (libdir / "libcatadioptric.so").exists()
    version = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert (libdir / f"libcatadioptric.so.{version}").exists()
    assert _pkg_config(prefix, "--modversion") == [version]
    assert _pkg_config(prefix, "--cflags") == [f"-I{prefix / 'include'}"]
    assert _pkg_config(prefix, "--libs") == [f"-L{libdir}", "-lcatadioptric"]
    assert _pkg_config(prefix, "--static", "--libs") == [f"-L{libdir}", "-lcatadioptric", "-lm"]
    assert (libdir / "cmake" / "catadioptric" / "catadioptricConfig.cmake").exists()


def _readme_example(tmp: Path) -> Path:
    blocks = re.findall(r"```c\n(.*?)```", README.read_text(), re.S)
    assert len(blocks) == 1, "the README has one C example"
    src = tmp / "example.c"
    src.write_text(blocks[0])
    return src


def _check_output(out: str) -> None:
    got = [float(v) for v in re.findall(r"-?\d[\d.e+-]*", out)]
    l, m = cnp.sphere_parameters(1.2, 0.5)
    q, _, valid = cnp.spherical_projection(l, m, [0.3, -0.2, 0.9])
    assert bool(valid)
    assert np.allclose(got, [l, m, *q], rtol=1e-15, atol=0), (out, l, m, q)


@pytest.mark.parametrize("linkage", ["shared", "static"])
def test_readme_c_example_against_the_installed_library(installed, tmp_path, linkage):
    prefix, _ = installed
    src = _readme_example(tmp_path)
    exe = tmp_path / f"example_{linkage}"
    cflags = _pkg_config(prefix, "--cflags")
    if linkage == "shared":
        libs = _pkg_config(prefix, "--libs")
        libdir = libs[0][2:]
        libs += [f"-Wl,-rpath,{libdir}"]
    else:  # the archive, with the private libm
        libs = _pkg_config(prefix, "--static", "--libs")
        libs = [v if v != "-lcatadioptric" else "-Wl,-Bstatic,-lcatadioptric,-Bdynamic" for v in libs]
    _run(["gcc", *STRICT, *cflags, "-o", str(exe), str(src), *libs])
    if shutil.which("ldd"):
        assert ("libcatadioptric.so" in _run(["ldd", str(exe)]).stdout) == (linkage == "shared")
    _check_output(_run([str(exe)]).stdout)


def test_find_package_consumer(installed, tmp_path):
    """A CMake project using find_package(catadioptric) and catadioptric::static builds the same example."""
    prefix, _ = installed
    src = _readme_example(tmp_path)
    (tmp_path / "CMakeLists.txt").write_text(
        "cmake_minimum_required(VERSION 3.16)\nproject(consumer C)\n"
        "find_package(catadioptric 0.2 REQUIRED CONFIG)\n"
        f"add_executable(example {src.name})\n"
        "set_target_properties(example PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)\n"
        "target_link_libraries(example PRIVATE catadioptric::static)\n"
    )
    cmake = _cmake()
    _run([cmake, "-S", str(tmp_path), "-B", str(tmp_path / "build"), f"-DCMAKE_PREFIX_PATH={prefix}"])
    _run([cmake, "--build", str(tmp_path / "build")])
    _check_output(_run([str(tmp_path / "build" / "example")]).stdout)


@pytest.mark.parametrize("flags", ["-O2 -ffast-math", "-Ofast", "-O3 -ffp-contract=fast"])
def test_fast_math_and_contraction_are_refused(tmp_path, flags):
    cmake = _cmake()
    done = subprocess.run([cmake, "-S", str(ROOT), "-B", str(tmp_path), f"-DCMAKE_C_FLAGS={flags}"],
                          capture_output=True, text=True, check=False)  # fmt: skip
    assert done.returncode != 0
    assert "must not be built with CMAKE_C_FLAGS" in done.stderr and "IEEE" in done.stderr, done.stderr
