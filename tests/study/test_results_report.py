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
