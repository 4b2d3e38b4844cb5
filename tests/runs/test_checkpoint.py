"""Checkpoint files: atomic pair, verification, fallback to the previous good one, pruning."""
import json

import numpy as np
import pytest

from neuroevo.runs import checkpoint as ck
from neuroevo.errors import UserError


def _meta(g):
    return {"state": {"generation": g}, "config": {"a": 1}, "config_hash": "h",
            "code_version": ck.code_version()}


def _write(tmp_path, g, keep=3):
    arrays = {"pop_genes": np.arange(6.0).reshape(2, 3) + g, "n": np.array([g])}
    return ck.write_checkpoint(tmp_path, g, _meta(g), arrays, keep)


def test_round_trip_and_prune(tmp_path):
    for g in range(5):
        _write(tmp_path, g, keep=2)
    cks = ck.list_checkpoints(tmp_path)
    assert [g for g, _ in cks] == [3, 4]
    assert sorted(p.name for p in (tmp_path / "checkpoints").iterdir()) == [
        "gen_000003.json", "gen_000003.npz", "gen_000004.json", "gen_000004.npz"]
    meta, arrays, path = ck.load_latest(tmp_path)
    assert meta["generation"] == 4 and meta["format"] == ck.FORMAT
    np.testing.assert_array_equal(arrays["pop_genes"], np.arange(6.0).reshape(2, 3) + 4)
    # only relative names inside
    assert meta["npz"] == "gen_000004.npz"


@pytest.mark.parametrize("damage", ["truncate_npz", "truncate_json", "garbage_json",
                                    "missing_npz", "foreign"])
def test_bad_newest_falls_back(tmp_path, damage):
    _write(tmp_path, 0)
    p = _write(tmp_path, 1)
    npz = p.with_suffix(".npz")
    if damage == "truncate_npz":
        npz.write_bytes(npz.read_bytes()[:50])
    elif damage == "truncate_json":
        p.write_bytes(p.read_bytes()[:40])
    elif damage == "garbage_json":
        p.write_bytes(b"\x00\xff not json")
    elif damage == "missing_npz":
        npz.unlink()
    elif damage == "foreign":
        p.write_text(json.dumps({"format": "something-else", "version": 1}))
    warnings = []
    meta, arrays, path = ck.load_latest(tmp_path, warn=warnings.append)
    assert meta["generation"] == 0
    assert len(warnings) == 1 and "gen_000001.json is corrupt" in warnings[0]
    assert "\n" not in warnings[0]


def test_no_valid_checkpoint_is_a_user_error(tmp_path):
    p = _write(tmp_path, 0)
    p.with_suffix(".npz").write_bytes(b"PK\x03\x04 truncated")
    with pytest.raises(UserError, match="no valid checkpoint"):
        ck.load_latest(tmp_path, warn=lambda m: None)
    with pytest.raises(UserError, match="no checkpoints found"):
        ck.load_latest(tmp_path / "nothing")


def test_no_pickle_in_npz(tmp_path):
    p = _write(tmp_path, 0)
    with np.load(p.with_suffix(".npz"), allow_pickle=False) as z:
        assert all(z[k].dtype != object for k in z.files)


def test_atomic_write_leaves_no_temp(tmp_path):
    ck.atomic_write_bytes(tmp_path / "f.bin", b"abc")
    assert [x.name for x in tmp_path.iterdir()] == ["f.bin"]
    assert (tmp_path / "f.bin").read_bytes() == b"abc"


def test_code_version_names_sources():
    cv = ck.code_version()
    assert cv["package"]
    assert any(k.startswith("plant/") for k in cv["sources"])
    assert "neuroevo/evolution/loop.py" in cv["sources"]


def test_code_version_covers_every_result_module():
    """The hashed sources are found in the tree, not listed by hand: every module
    of the packages is there but the result-neutral ones (views, CLI, ...), and
    no listed file is missing from disk."""
    import pathlib
    root = pathlib.Path(ck.__file__).resolve().parents[2]
    cv = ck.code_version()["sources"]
    for must in ("neuroevo/config/__init__.py", "neuroevo/backends/spec.py", "neuroevo/backends/dask_cluster.py",
                 "neuroevo/sim/closed_loop.py", "genomes/network.py", "plant/jit.py", "plant/step.py"):
        assert must in cv, must
    assert not any(k.startswith("neuroevo/view/") or k == "neuroevo/cli.py" for k in cv)
    assert all((root / k).is_file() for k in cv)
    on_disk = {f.relative_to(root).as_posix() for pkg in ("plant", "genomes", "neuroevo")
               for f in (root / pkg).rglob("*.py")}
    neutral = {k for k in on_disk if any(k == n or k.startswith(n + "/") for n in ck.RESULT_NEUTRAL)}
    assert set(cv) == on_disk - neutral


def test_code_version_is_taken_at_import_not_when_first_asked():
    """A run names the code it loaded: the sources are hashed when the module
    is imported, not at the first checkpoint (files edited while a run goes
    on must not relabel it)."""
    import subprocess
    import sys
    out = subprocess.run(
        [sys.executable, "-c", "import sys, neuroevo.runs.checkpoint; "
         "print(sys.modules['neuroevo.version']._CODE_VERSION is not None)"],
        capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "True"
