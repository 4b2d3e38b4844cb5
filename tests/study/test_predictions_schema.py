"""The ``predictions:`` block of a study file: validated before anything runs, one line
naming the key, exit status 2, no folder made; the columns a study will produce known
from its base config alone."""
import json

import pytest

from neuroevo.cli import main
from neuroevo.study.columns import experiment_columns, level_name
from neuroevo.study.schema import load_study, study_hash

LEVELS_BASE = """\
name: tinylv
seed: 5
population: 6
generations: 3
encoding: {name: common_drive, params: {order: sized}}
task: {name: levels, episodes: 1, duration_s: 2.0, force_levels: [0.025, 0.1]}
algorithm: {name: ga, elitism: 1}
"""

STUDY = """\
name: tiny-study
base: base.yaml
conditions:
  a: {}
  b: {fitness.weights.desens: 0.0}
seeds: [1, 2]
reference: a
probe: null
predictions:
  seeds: 2
  alpha: 0.05
  correction: holm
  hypotheses:
    - id: H1
      theory: "Senn et al. 1997"
      statement: "size order"
      statistic: probe_muscle1_tau_b
      test: wilcoxon
      condition: a
      value: 0.0
      direction: greater
      sesoi: 0.1
    - id: H2
      theory: "Dideriksen et al. 2013"
      statement: "no difference"
      statistic: task_muscle1_rho
      test: mannwhitney
      conditions: [a, b]
      direction: two-sided
      sesoi: 0.2
    - id: H3
      theory: "the seed"
      statement: "share ordered"
      statistic: cost
      test: binomial
      condition: b
      value: 0.5
      p0: 0.025
      direction: greater
      sesoi: 0.1
"""


@pytest.fixture
def write(study_files):
    """``write(study=STUDY, base=None) -> path``: ``study_files`` with this file's study."""
    return lambda study=STUDY, base=None: study_files(study, base)


def test_a_valid_block_loads_and_leaves_the_hash_alone(write):
    rs = load_study(write())
    assert [h.id for h in rs.study.predictions.hypotheses] == ["H1", "H2", "H3"]
    bare = STUDY.split("predictions:")[0]
    rs0 = load_study(write(bare))
    assert rs0.study.predictions is None
    # the block decides no run's result: a study without it keeps its hash, with it the same
    assert study_hash(rs) == study_hash(rs0)
    json.dumps(rs.to_dict())


BAD = [
    # (what, (old, new), words the one line must contain)
    ("seeds differ", ("  seeds: 2\n", "  seeds: 3\n"), ["predictions.seeds", "3", "2 seeds"]),
    ("alpha too big", ("alpha: 0.05", "alpha: 0.6"), ["predictions.alpha", "(0, 0.5]", "0.6"]),
    ("alpha zero", ("alpha: 0.05", "alpha: 0"), ["predictions.alpha", "(0, 0.5]"]),
    ("bad correction", ("correction: holm", "correction: fdr"), ["predictions.correction", "fdr"]),
    ("duplicate id", ("id: H2", "id: H1"), ["predictions.hypotheses[1].id", "'H1'", "unique"]),
    ("unknown condition", ("condition: a\n      value", "condition: z\n      value"),
     ["predictions.hypotheses[0].condition", "'z'", "a, b"]),
    ("unknown condition of two", ("conditions: [a, b]", "conditions: [a, q]"),
     ["predictions.hypotheses[1].conditions[1]", "'q'"]),
    ("unknown statistic", ("statistic: probe_muscle1_tau_b", "statistic: probe_muscle1_taub"),
     ["predictions.hypotheses[0].statistic", "probe_muscle1_taub", "probe_muscle1_tau_b"]),
    ("levels column on a hold task", ("statistic: task_muscle1_rho",
                                      "statistic: task_level10_error"),
     ["predictions.hypotheses[1].statistic", "task_level10_error"]),
    ("beta without a sized common drive", ("statistic: cost", "statistic: beta_muscle1"),
     ["predictions.hypotheses[2].statistic", "beta_muscle1"]),
    ("perm column without permutations", ("statistic: cost", "statistic: perm_p"),
     ["predictions.hypotheses[2].statistic", "perm_p"]),
    ("wilcoxon without condition", ("      condition: a\n      value: 0.0\n", "      value: 0.0\n"),
     ["predictions.hypotheses[0].condition", "wilcoxon", "needs"]),
    ("mannwhitney without conditions", ("      conditions: [a, b]\n", ""),
     ["predictions.hypotheses[1].conditions", "[A, B]"]),
    ("mannwhitney with one condition", ("conditions: [a, b]", "conditions: [a]"),
     ["predictions.hypotheses[1].conditions", "two conditions"]),
    ("mannwhitney same twice", ("conditions: [a, b]", "conditions: [a, a]"),
     ["predictions.hypotheses[1].conditions", "different"]),
    ("binomial without p0", ("      p0: 0.025\n", ""), ["predictions.hypotheses[2].p0", "needs"]),
    ("p0 out of range", ("p0: 0.025", "p0: 1.5"), ["predictions.hypotheses[2].p0", "(0, 1)"]),
    ("p0 on a wilcoxon", ("      value: 0.0\n", "      value: 0.0\n      p0: 0.5\n"),
     ["predictions.hypotheses[0].p0", "binomial"]),
    ("bad test", ("test: wilcoxon", "test: ttest"), ["predictions.hypotheses[0].test", "ttest"]),
    ("bad direction", ("direction: greater\n      sesoi: 0.1", "direction: up\n      sesoi: 0.1"),
     ["predictions.hypotheses[0].direction", "up"]),
    ("negative sesoi", ("sesoi: 0.2", "sesoi: -0.2"), ["predictions.hypotheses[1].sesoi", ">= 0"]),
    ("unknown key", ("      sesoi: 0.2\n", "      sesoi: 0.2\n      power: 0.8\n"),
     ["predictions.hypotheses[1]", "power"]),
    ("missing theory", ('      theory: "the seed"\n', ""), ["predictions.hypotheses[2].theory",
                                                            "missing"]),
]


@pytest.mark.parametrize("what,change,words", BAD, ids=[b[0] for b in BAD])
@pytest.mark.parametrize("cmd", ["validate", "run"])
def test_bad_block_one_line_exit_2(tmp_path, capsys, what, change, words, cmd, write):
    old, new = change
    assert old in STUDY, old
    p = write(STUDY.replace(old, new, 1))
    argv = ["study", cmd, str(p)] + (["--out", str(tmp_path / "out")] if cmd == "run" else [])
    rc = main(argv)
    err = capsys.readouterr().err.strip()
    assert rc == 2, err
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    for w in words:
        assert w in err, (w, err)
    assert not (tmp_path / "out").exists()


def test_the_error_names_the_line(capsys, write):
    p = write(STUDY.replace("statistic: probe_muscle1_tau_b", "statistic: nope"))
    assert main(["study", "validate", str(p)]) == 2
    line = next(i for i, t in enumerate(STUDY.splitlines(), 1) if "probe_muscle1_tau_b" in t)
    assert f"{p}:{line}: predictions.hypotheses[0].statistic" in capsys.readouterr().err


def test_level_names_by_percent():
    # by hand: 0.02 -> 2 %, 0.025 -> 2.5 %, 0.1 -> 10 %, 0.2 -> 20 %, 0.07 -> 7 % (7.000000000000001)
    assert [level_name(x) for x in (0.02, 0.025, 0.1, 0.2, 0.07, 0.4)] == \
        ["2", "2.5", "10", "20", "7", "40"]


def test_columns_from_the_base_config_alone(write):
    """A levels task with a sized common drive: the per-level and beta columns are known
    before anything runs, and the hold task has none of them."""
    rs = load_study(write(STUDY.split("predictions:")[0], base=LEVELS_BASE))
    cols = experiment_columns(rs.experiments["a"])
    for c in ("task_level2.5_error", "task_level10_error", "task_muscle1_level2.5_active_units",
              "task_muscle2_level10_rate_peak_Hz", "task_muscle1_level10_rate_mean_Hz",
              "task_muscle1_level2.5_switches_per_s", "beta_muscle1", "beta_muscle2",
              "probe_muscle1_tau_b", "task_muscle2_recruitment_range"):
        assert c in cols, c
    assert not any("level5" in c for c in cols)
    hold = experiment_columns(load_study(write(STUDY)).experiments["a"])
    assert not any("level" in c or c.startswith("beta_") or c.startswith("perm_") for c in hold)
    assert len(set(cols)) == len(cols)


def test_study_files_with_predictions_validate():
    """Every study file in experiments/studies (the registered ones too) loads."""
    import pathlib
    root = pathlib.Path(__file__).resolve().parents[2] / "experiments" / "studies"
    for p in sorted(root.glob("*.yaml")):
        load_study(p)
