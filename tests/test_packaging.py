"""What ``pip install .`` installs: the project's three top-level packages, no ``core``.

A top-level package named ``core`` would collide with anything else of that name in
site-packages (issue 23).  The fast test asks setuptools which packages the
pyproject's ``[tool.setuptools.packages.find]`` finds; the slow one builds the
wheel from a copy of the tracked files and reads its file list.
"""
import pathlib
import subprocess
import sys
import tomllib
import zipfile

import pytest
import setuptools

ROOT = pathlib.Path(__file__).resolve().parents[1]
TOP_LEVEL = {"plant", "genomes", "neuroevo"}


def _found_packages() -> list[str]:
    find = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]["find"]
    return setuptools.find_packages(where=str(ROOT), include=find["include"],
                                    exclude=find.get("exclude", ()))


def test_the_package_list_has_no_top_level_core():
    tops = {p.split(".")[0] for p in _found_packages()}
    assert tops == TOP_LEVEL, tops
    assert not (ROOT / "core").exists()


@pytest.mark.slow
def test_the_built_wheel_installs_no_top_level_core(tmp_path):
    """``pip wheel --no-deps`` of the tracked files (in a copy: the build leaves
    ``build/`` and ``*.egg-info`` behind); every file of the wheel lies under one of
    the three packages or the ``.dist-info``."""
    src = tmp_path / "src"
    files = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True,
                           check=True).stdout.decode().split("\0")
    for rel in filter(None, files):
        if (ROOT / rel).is_file():
            (src / rel).parent.mkdir(parents=True, exist_ok=True)
            (src / rel).write_bytes((ROOT / rel).read_bytes())
    out = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet",
                          "-w", str(tmp_path / "dist"), str(src)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    (wheel,) = (tmp_path / "dist").glob("neuroevo-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    tops = {n.split("/")[0] for n in names if not n.split("/")[0].endswith(".dist-info")}
    assert tops == TOP_LEVEL, tops
    assert "neuroevo/errors.py" in names and "plant/jit.py" in names and "plant/libm.py" in names
