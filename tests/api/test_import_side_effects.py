"""``import neuroevo`` changes nothing process-wide and touches no file (issue 23).

In a fresh interpreter (with its own ``XDG_CACHE_HOME``): os.environ, every
``numba.config`` setting and the numba cache folder are compared before and after
``import neuroevo``; the plant, whose ``__init__`` configures numba, is not imported.
The control: ``import plant`` does configure (the cache folder of this code version
appears and ``numba.config.CACHE_DIR`` points there), so the comparison can see it.
"""
import json
import os
import subprocess
import sys

SNAPSHOT = r"""
import json, os, pathlib, sys
import numba

cache = pathlib.Path(os.environ["XDG_CACHE_HOME"])

def state():
    cfg = {k: repr(getattr(numba.config, k)) for k in dir(numba.config) if k.isupper()}
    files = sorted(str(p.relative_to(cache)) for p in cache.rglob("*"))
    return {"environ": dict(os.environ), "numba": cfg, "files": files}

before = state()
import {module}
after = state()
print(json.dumps({"before": before, "after": after,
                  "plant_imported": "plant" in sys.modules,
                  "cache_dir": numba.config.CACHE_DIR}))
"""


def _run(module: str, tmp_path) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["XDG_CACHE_HOME"] = str(tmp_path)
    out = subprocess.run([sys.executable, "-c", SNAPSHOT.replace("{module}", module)], env=env,
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def test_import_neuroevo_changes_nothing(tmp_path):
    r = _run("neuroevo", tmp_path)
    assert r["after"]["environ"] == r["before"]["environ"]
    assert r["after"]["numba"] == r["before"]["numba"]
    assert r["after"]["files"] == r["before"]["files"] == []
    assert not r["plant_imported"]


def test_the_kernels_first_use_configures_numba(tmp_path):
    """The control: importing the plant (the first kernel-building package) sets the
    cache folder under XDG_CACHE_HOME/neuroevo/numba/<source hash> and creates it."""
    r = _run("plant", tmp_path)
    assert r["plant_imported"]
    assert r["after"]["numba"] != r["before"]["numba"]
    assert r["cache_dir"].startswith(str(tmp_path / "neuroevo" / "numba")), r["cache_dir"]
    assert "neuroevo/numba" in r["after"]["files"] and r["before"]["files"] == []
    assert r["after"]["environ"] == r["before"]["environ"]
