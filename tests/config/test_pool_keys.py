"""Graded pools, type scales and the metabolic effort mode at the config and CLI level (issue 20).

- bad input: one line naming the key, exit 2, no run folder;
- an experiment that leaves the new keys at their defaults keeps its config_hash: the
  hashes below were computed with main at 067c71e, before these keys existed;
- ``--set plant.pool=graded`` alone gives a network with one motoneuron per unit.
"""
import pathlib

import pytest

from neuroevo.cli import main
from neuroevo.config import config_hash, load_experiment

ROOT = pathlib.Path(__file__).resolve().parents[2]
HOLD = ROOT / "tests" / "regression" / "experiments" / "hold.yaml"

#: config_hash of the regression table's experiment copies, main at 067c71e
HASH_BEFORE = {
    "demo.yaml": "2be73ab8d98af102e6714f632751d5571e10fb6a85ab762d5d314f336aee47e3",
    "hold.yaml": "117a50d40a347b590062a4b8a8b03fd68fbcc8f072698960bd88a692f8b264fb",
    "perturb.yaml": "4de60a4f216948643828b6d0f732d23230a3ea0fda5abaed96d71fe5ad9d9f2d",
    "track.yaml": "70da988bccc54fc2fb58f8ef81e1958e9774dfcd5b1a10f28c5bb524cefe5c30",
}


@pytest.mark.parametrize("name", sorted(HASH_BEFORE))
def test_config_hash_unchanged_at_defaults(name):
    cfg = load_experiment(ROOT / "tests" / "regression" / "experiments" / name)
    assert config_hash(cfg) == HASH_BEFORE[name]


def test_graded_pool_sizes_the_network():
    cfg = load_experiment(HOLD, {"plant.pool": "graded", "plant.pool_units": 40})
    assert cfg.encoding.params.n_mu == 80
    cfg = load_experiment(HOLD, {"plant.pool": "graded", "plant.pool_units": 120})
    assert cfg.encoding.params.n_mu == 240
    # the seed pool leaves the encoding as it was
    assert load_experiment(HOLD).encoding.params.n_mu == 16


def test_common_drive_follows_a_graded_plants_units(tmp_path):
    """A sized common drive on a graded pool takes the plant's sizes (the exponential ladder,
    hand-computed: P_i = P_1 * 100^(i/(n-1)), 40 units a muscle) and muscles unless the file
    sets them; on the seed pool the encoding's params are left as the file wrote them."""
    text = HOLD.read_text() + "encoding: {name: common_drive, params: {order: sized}}\n"
    base = tmp_path / "cd.yaml"
    base.write_text(text)
    over = {"plant.pool": "graded", "plant.pool_units": 40}
    p = load_experiment(base, over).encoding.params
    sizes = p.unit_sizes
    assert len(sizes) == 80 and p.unit_muscle == [1] * 40 + [2] * 40
    ratio = [sizes[i + 1] / sizes[i] for i in range(39)]
    assert all(abs(r - 100.0 ** (1 / 39)) < 1e-9 for r in ratio)
    assert abs(sizes[39] / sizes[0] - 100.0) < 1e-9 and sizes[40:] == sizes[:40]
    seed = load_experiment(base).encoding.params
    assert seed.unit_sizes is None and seed.unit_muscle is None
    # a file that sets them keeps them (and the plant check still refuses wrong ones)
    with pytest.raises(ValueError, match="encoding.params.unit_sizes"):
        load_experiment(base, {**over, "encoding.params.unit_sizes": [1.0] * 80})


def test_metabolic_mode_is_accepted_and_changes_the_hash():
    base = config_hash(load_experiment(HOLD))
    cfg = load_experiment(HOLD, {"fitness.effort_mode": "metabolic"})
    assert cfg.fitness.effort_mode == "metabolic"
    assert config_hash(cfg) != base


BAD = [
    ({"plant.pool": "graded", "plant.pool_units": "2"}, "plant.pool_units: must be in [3, 500], got 2"),
    ({"plant.pool": "graded", "plant.pool_force_range": "1"}, "plant.pool_force_range: must be > 1"),
    ({"plant.pool_force_range": "0.5"}, "plant.pool_force_range: must be > 1"),
    ({"plant.pool_fraction_FF": "1.5"}, "plant.pool_fraction_FF: must be in [0, 1], got 1.5"),
    ({"plant.pool_fraction_S": "-0.2"}, "plant.pool_fraction_S: must be in [0, 1]"),
    ({"plant.pool_fraction_S": "0.5"}, "plant.pool_fraction_S: pool_fraction_S + pool_fraction_FR "
                                       "+ pool_fraction_FF must sum to 1, got 0.875"),
    ({"plant.desens_scale_FF": "0"}, "plant.desens_scale_FF: must be > 0, got 0.0"),
    ({"plant.desens_scale_S": "-1"}, "plant.desens_scale_S: must be > 0"),
    ({"fitness.effort_mode": "joules"}, "fitness.effort_mode"),
]


def _fails(capsys, argv, expect):
    code = main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert code == 2, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err
    assert expect in lines[0], lines[0]


def _set(over):
    return [x for k, v in over.items() for x in ("--set", f"{k}={v}")]


@pytest.mark.parametrize("over,expect", BAD, ids=[next(iter(o)) + str(i) for i, (o, _) in
                                                  enumerate(BAD)])
def test_bad_input_validate(capsys, over, expect):
    _fails(capsys, ["validate", HOLD, *_set(over)], expect)


@pytest.mark.parametrize("over,expect", BAD[:1] + BAD[3:4] + BAD[6:7])
def test_bad_input_run_starts_nothing(capsys, tmp_path, over, expect):
    _fails(capsys, ["run", HOLD, *_set(over), "--out", tmp_path / "r", "--no-progress"], expect)
    assert not (tmp_path / "r").exists()
