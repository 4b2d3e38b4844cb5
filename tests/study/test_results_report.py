"""``neuroevo study report`` on a committed results folder alone (study.json + study.csv, no
runs): the registered verdicts are recomputed from study.csv and checked against study.json.

The committed precision study is the fixture; its P1 p value is recomputed here straight
from the csv column with scipy (not with the project's code) and Holm by hand."""
import csv
import json
import pathlib
import shutil

import numpy as np
import pytest
from scipy import stats

from neuroevo.cli import main

ROOT = pathlib.Path(__file__).resolve().parents[2]
PRECISION = ROOT / "experiments" / "studies" / "results" / "precision"


def _column(d, condition, column):
    with open(d / "study.csv", newline="") as fh:
        return np.array([float(r[column]) for r in csv.DictReader(fh) if r["condition"] == condition])


def test_verdicts_recomputed_from_the_csv_equal_study_json(capsys):
    assert main(["study", "report", str(PRECISION), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["same_as_study_json"] is True
    hyps = {h["id"]: h for h in out["predictions"]["hypotheses"]}
    # P1 by hand: one-sided Wilcoxon of free's tau_b against 0, Holm over the four raw p
    tau = _column(PRECISION, "free", "probe_muscle1_tau_b")
    assert tau.size == 16
    p1 = stats.wilcoxon(tau, alternative="greater").pvalue
    assert hyps["P1_size_order_free"]["p"] == pytest.approx(p1, rel=1e-12)
    raw = sorted(h["p"] for h in hyps.values())
    rank = sorted(range(4), key=lambda i: [h["p"] for h in hyps.values()][i])
    holm = [min(1.0, max((4 - k) * raw[k] for k in range(j + 1))) for j in range(4)]
    for j, i in enumerate(rank):
        assert list(hyps.values())[i]["p_corrected"] == pytest.approx(holm[j], rel=1e-12)
    assert hyps["P1_size_order_free"]["estimate"] == pytest.approx(float(np.median(tau)))


def test_a_changed_csv_is_caught(tmp_path, capsys):
    d = tmp_path / "precision"
    shutil.copytree(PRECISION, d)
    rows = list(csv.DictReader(open(d / "study.csv", newline="")))
    for r in rows:                       # every free run's tau_b made negative
        if r["condition"] == "free":
            r["probe_muscle1_tau_b"] = repr(-abs(float(r["probe_muscle1_tau_b"])))
    with open(d / "study.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    assert main(["study", "report", str(d)]) == 1
    assert "DIFFERENT FROM study.json" in capsys.readouterr().out


def test_a_folder_without_results_gets_one_line(tmp_path, capsys):
    (tmp_path / "study.json").write_text("{}")
    (tmp_path / "study.csv").write_text("condition,seed\n")
    assert main(["study", "report", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no registered predictions" in err[0]


REGISTERED = ["control", "precision", "seed_hypothesis", "fatigue", "energy"]


@pytest.mark.parametrize("study", REGISTERED)
def test_every_registered_study_reports_its_committed_verdicts(study, capsys):
    """Each of the five registered studies' committed study.csv gives back the verdicts its
    study.json records, and every registered hypothesis has one of the three verdicts."""
    d = ROOT / "experiments" / "studies" / "results" / study
    assert main(["study", "report", str(d), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["same_as_study_json"] is True
    hyps = out["predictions"]["hypotheses"]
    assert hyps and {h["verdict"] for h in hyps} <= {"supported", "not supported", "inconclusive"}


def test_energy_task_effect_by_hand():
    """energy's E3 (free): one-sided Mann-Whitney U of slow_free's tau_b against
    cyclic_free's, recomputed with scipy from the csv; Holm over the five raw p by hand."""
    d = ROOT / "experiments" / "studies" / "results" / "energy"
    rep = json.loads((d / "study.json").read_text())
    hyps = {h["id"]: h for h in rep["predictions"]["hypotheses"]}
    slow = _column(d, "slow_free", "probe_muscle1_tau_b")
    cyc = _column(d, "cyclic_free", "probe_muscle1_tau_b")
    assert slow.size == cyc.size == 16
    p = stats.mannwhitneyu(slow, cyc, alternative="greater").pvalue
    e3 = hyps["E3_task_effect_free"]
    assert e3["p"] == pytest.approx(p, rel=1e-9)
    raw = sorted(h["p"] for h in hyps.values())
    k = raw.index(e3["p"])
    holm = min(1.0, max((5 - j) * raw[j] for j in range(k + 1)))
    assert e3["p_corrected"] == pytest.approx(holm, rel=1e-12)
    # the rule (docs/studies.md): corrected p below alpha, estimate in the predicted direction
    assert holm < 0.05 and e3["estimate"] > 0 and e3["verdict"] == "supported"
    e1 = hyps["E1_slow_size_order"]
    assert e1["p"] == pytest.approx(stats.wilcoxon(slow, alternative="greater").pvalue, rel=1e-12)
