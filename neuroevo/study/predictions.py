"""Verdicts of a study's pre-registered hypotheses (the ``predictions:`` block).

:func:`verdicts` takes the block (``schema.PredictionsConfig``) and the study's rows
(``folder.collect_runs``) and returns the ``predictions`` section of ``study.json``.
The rule (``docs/studies.md``, stated the same way there):

p is the test's p (``scipy.stats.wilcoxon`` one-sample signed-rank of the statistic in
``condition`` against ``value``; ``scipy.stats.mannwhitneyu`` of ``conditions`` A
against B, A minus B (A shifted by ``-value``); ``scipy.stats.binomtest`` of the number
of runs in ``condition`` whose statistic exceeds ``value`` against ``p0``), in the
registered ``direction``, corrected over the block's hypotheses (``holm``,
``bonferroni`` or ``none``; a hypothesis whose p is undefined counts in the family with
p = 1).  The effect estimate is the median (wilcoxon), the share (binomial) or the
Hodges-Lehmann shift (mannwhitney: the median of all pairwise A - B differences), with
a 95 % percentile bootstrap CI (``scipy.stats.bootstrap``, :data:`N_RESAMPLES`
resamples, ``numpy.random.default_rng(bootstrap_seed)``, the seed stored in
``study.json``).  With ``r`` the reference point (``value``; binomial: ``p0``):

- **supported**: corrected p < alpha and the estimate lies in the predicted direction
  (greater: > r; less: < r; two-sided: != r);
- **not supported**: otherwise, when the CI excludes every effect at least ``sesoi``
  in the predicted direction (greater: CI upper < r + sesoi; less: CI lower > r -
  sesoi; two-sided: the CI inside (r - sesoi, r + sesoi));
- **inconclusive**: anything else, including too few defined values (fewer than
  :data:`MIN_N` in a sample: NaN and missing values are dropped and counted).

A study whose runs are not all analysed gets verdicts on the runs there are, each
marked ``"complete": false``.
"""
from __future__ import annotations

import csv
import hashlib
import json
import math
import pathlib
import warnings
from typing import Optional

import numpy as np

from neuroevo.errors import UserError

from neuroevo.study import stats as st
from neuroevo.study.columns import column_values
from neuroevo.study.schema import PredictionsConfig

__all__ = ["verdicts", "adjust", "hodges_lehmann", "bootstrap_ci", "verdict_of",
           "MIN_N", "N_RESAMPLES", "SUPPORTED", "NOT_SUPPORTED", "INCONCLUSIVE"]

#: fewer defined values than this in a sample: inconclusive
MIN_N = 2
#: bootstrap resamples of the estimates' CIs
N_RESAMPLES = st.N_RESAMPLES
SUPPORTED, NOT_SUPPORTED, INCONCLUSIVE = "supported", "not supported", "inconclusive"


def adjust(pvalues: list, method: str) -> list:
    """Corrected p values over the whole family (same order): ``holm`` (Holm's step-down,
    ``stats.holm``), ``bonferroni`` (``min(1, m p)``) or ``none``; ``m`` counts every
    hypothesis, an undefined p (None) as 1 (it stays None in the output)."""
    filled = [1.0 if p is None else float(p) for p in pvalues]
    m = len(filled)
    if method == "holm":
        out = st.holm(filled)
    elif method == "bonferroni":
        out = [min(1.0, m * p) for p in filled]
    elif method == "none":
        out = list(filled)
    else:
        raise ValueError(f"correction: expected holm, bonferroni or none, got {method!r}")
    return [None if p is None else q for p, q in zip(pvalues, out)]


def hodges_lehmann(a, b, axis: int = -1) -> np.ndarray:
    """The Hodges-Lehmann shift of ``a`` against ``b``: the median of all pairwise
    differences ``a_i - b_j`` (vectorised over leading axes, samples along ``axis``)."""
    a = np.moveaxis(np.asarray(a, dtype=np.float64), axis, -1)
    b = np.moveaxis(np.asarray(b, dtype=np.float64), axis, -1)
    d = a[..., :, None] - b[..., None, :]
    return np.median(d.reshape(d.shape[:-2] + (-1,)), axis=-1)


def _share_above(value: float):
    def stat(x, axis=-1):
        return np.mean(np.asarray(x) > value, axis=axis)
    return stat


def bootstrap_ci(samples: tuple, statistic, seed: int) -> list:
    """The 95 % percentile bootstrap CI ``[lo, hi]`` of ``statistic`` over ``samples``
    (one or two independent samples): ``scipy.stats.bootstrap`` itself; a sample
    without spread gives ``[x, x]`` of the statistic (nothing to resample)."""
    from scipy.stats import bootstrap
    est = float(statistic(*samples, axis=-1))
    if all(np.all(s == s[0]) for s in samples):
        return [est, est]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = bootstrap(samples, statistic, confidence_level=0.95, n_resamples=N_RESAMPLES,
                        method="percentile", vectorized=True, paired=False,
                        rng=np.random.default_rng(int(seed)))
    lo, hi = float(res.confidence_interval.low), float(res.confidence_interval.high)
    return [None if math.isnan(lo) else lo, None if math.isnan(hi) else hi]


def _test_p(h, x: np.ndarray, y: Optional[np.ndarray]) -> Optional[float]:
    """The test's own p (``h.direction``), None where undefined."""
    from scipy.stats import binomtest, mannwhitneyu, wilcoxon
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            if h.test == "wilcoxon":
                d = x - float(h.value)
                if not np.any(d != 0.0):
                    return None
                p = wilcoxon(d, alternative=h.direction).pvalue
            elif h.test == "mannwhitney":
                xs = x - float(h.value)
                if np.all(np.concatenate((xs, y)) == xs[0]):
                    return 1.0
                p = mannwhitneyu(xs, y, alternative=h.direction, method="auto").pvalue
            else:
                k = int(np.sum(x > float(h.value)))
                p = binomtest(k, int(x.size), float(h.p0), alternative=h.direction).pvalue
        except ValueError:
            return None
    p = float(p)
    return None if math.isnan(p) else p


def verdict_of(p_corr: Optional[float], alpha: float, estimate: Optional[float],
               ci: list, ref: float, sesoi: float, direction: str) -> str:
    """The verdict rule (module docstring) on computed figures."""
    if estimate is None or ci[0] is None or ci[1] is None:
        return INCONCLUSIVE
    in_dir = {"greater": estimate > ref, "less": estimate < ref,
              "two-sided": estimate != ref}[direction]
    if p_corr is not None and p_corr < alpha and in_dir:
        return SUPPORTED
    lo, hi = ci
    excluded = {"greater": hi < ref + sesoi, "less": lo > ref - sesoi,
                "two-sided": ref - sesoi < lo and hi < ref + sesoi}[direction]
    return NOT_SUPPORTED if excluded else INCONCLUSIVE


def _one(h, by: dict, seed: int, values=column_values) -> dict:
    conds = list(h.conditions) if h.test == "mannwhitney" else [h.condition]
    raw = [values(by.get(c, []), h.statistic) for c in conds]
    samples = [st.clean(v) for v in raw]
    n = [int(s.size) for s in samples]
    dropped = [len(v) - k for v, k in zip(raw, n)]
    ref = float(h.p0) if h.test == "binomial" else float(h.value)
    out = {"id": h.id, "theory": h.theory, "statement": h.statement, "statistic": h.statistic,
           "test": h.test, "conditions": conds, "value": float(h.value),
           "p0": None if h.p0 is None else float(h.p0), "direction": h.direction,
           "sesoi": float(h.sesoi), "reference_point": ref,
           "n": n if len(n) > 1 else n[0], "n_dropped": dropped if len(n) > 1 else dropped[0],
           "estimator": {"wilcoxon": "median", "mannwhitney": "Hodges-Lehmann shift A - B",
                         "binomial": f"share of runs with {h.statistic} > {float(h.value):g}"
                         }[h.test],
           "estimate": None, "ci95": [None, None], "p": None}
    if min(n) < MIN_N:
        out["note"] = (f"too few defined values (n = {n if len(n) > 1 else n[0]}, "
                       f"{sum(dropped)} dropped as undefined; at least {MIN_N} needed)")
        return out
    x = samples[0]
    y = samples[1] if len(samples) > 1 else None
    if h.test == "wilcoxon":
        out["estimate"] = float(np.median(x))
        out["ci95"] = bootstrap_ci((x,), np.median, seed)
    elif h.test == "mannwhitney":
        out["estimate"] = float(hodges_lehmann(x, y))
        out["ci95"] = bootstrap_ci((x, y), hodges_lehmann, seed)
    else:
        stat = _share_above(float(h.value))
        out["estimate"] = float(stat(x))
        out["ci95"] = bootstrap_ci((x,), stat, seed)
        out["k"] = int(np.sum(x > float(h.value)))
    out["p"] = _test_p(h, x, y)
    return out


def registered_sha256(pred) -> str:
    """sha256 of the registered block as the study file states it (canonical JSON)."""
    d = pred.model_dump(mode="json")
    return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()


def verdicts(pred, rows: list, conditions: list, missing: list, values=column_values) -> dict:
    """The ``predictions`` section of ``study.json``: the block's settings and, per
    hypothesis (in the block's order), ``id``, ``theory``, ``statement``,
    ``statistic``, ``test``, ``conditions``, ``n``, ``n_dropped``, ``estimate``,
    ``ci95``, ``p`` (raw), ``p_corrected``, ``verdict`` and ``complete``.

    ``values(rows, column)``: the values of a column over rows (default: the analysed runs
    of a study folder, :func:`neuroevo.study.columns.column_values`; :func:`table_values`
    for the rows of a committed ``study.csv``)."""
    by = {c: [r for r in rows if r["condition"] == c] for c in conditions}
    seed = int(pred.bootstrap_seed)
    hyps = [_one(h, by, seed, values) for h in pred.hypotheses]
    corr = adjust([h["p"] for h in hyps], pred.correction)
    complete = not missing
    for h, q, hc in zip(hyps, corr, pred.hypotheses):
        h["p_corrected"] = q
        h["verdict"] = verdict_of(q, float(pred.alpha), h["estimate"], h["ci95"],
                                  h["reference_point"], float(hc.sesoi), hc.direction)
        h["complete"] = complete
    return {"alpha": float(pred.alpha), "correction": pred.correction,
            "seeds_registered": int(pred.seeds), "bootstrap_seed": seed,
            "bootstrap_resamples": N_RESAMPLES, "confidence": 0.95, "min_n": MIN_N,
            "registered_sha256": registered_sha256(pred), "complete": complete,
            "missing": list(missing), "hypotheses": hyps}


def _fmt(x, nd: int = 3) -> str:
    if x is None:
        return "-"
    if abs(x) != 0 and (abs(x) < 10 ** (-nd) or abs(x) >= 1e4):
        return f"{x:.2e}"
    return f"{x:.{nd}f}"


def _n(x) -> str:
    return " + ".join(str(v) for v in x) if isinstance(x, list) else str(x)


def _p(x) -> str:
    return "-" if x is None else f"{x:.3g}"


def markdown(sec: dict) -> list[str]:
    """The lines of ``study.md``'s "Registered hypotheses" section."""
    L = ["## Registered hypotheses (verdicts)", "",
         f"alpha {sec['alpha']:g}, correction {sec['correction']} over the "
         f"{len(sec['hypotheses'])} hypotheses; estimates with 95 % percentile bootstrap CIs "
         f"(seed {sec['bootstrap_seed']}, {sec['bootstrap_resamples']} resamples); registered "
         f"block sha256 {sec['registered_sha256'][:16]}..."]
    if not sec["complete"]:
        L += ["", f"**Incomplete**: {len(sec['missing'])} runs not analysed yet "
                  f"({', '.join(sec['missing'][:6])}{' ...' if len(sec['missing']) > 6 else ''}); "
                  "the verdicts below are on the runs there are."]
    L += ["", "| id | theory | statistic | test | conditions | n (dropped) | estimate [95 % CI] "
              "| p | p corrected | verdict |", "|---|---|---|---|---|---|---|---|---|---|"]
    for h in sec["hypotheses"]:
        lo, hi = h["ci95"]
        side = {"greater": ">", "less": "<", "two-sided": "!="}[h["direction"]]
        what = (f"{h['test']} ({side} {h['reference_point']:g}, sesoi {h['sesoi']:g})")
        theory = h["theory"].replace("|", "\\|")
        L.append(f"| {h['id']} | {theory} | {h['statistic']} | {what} "
                 f"| {' - '.join(h['conditions'])} | {_n(h['n'])} ({_n(h['n_dropped'])}) "
                 f"| {_fmt(h['estimate'])} [{_fmt(lo)}, {_fmt(hi)}] "
                 f"| {_p(h['p'])} | {_p(h['p_corrected'])} "
                 f"| {h['verdict']}{'' if h['complete'] else ' (incomplete)'} |")
    notes = [f"- {h['id']}: {h['note']}" for h in sec["hypotheses"] if h.get("note")]
    if notes:
        L += [""] + notes
    L.append("")
    return L


def summary_lines(sec: dict) -> list[str]:
    """One line per hypothesis, for the terminal."""
    out = []
    for h in sec["hypotheses"]:
        lo, hi = h["ci95"]
        out.append(f"{h['id']} ({h['theory']}): {h['statistic']} {h['test']} in "
                   f"{'/'.join(h['conditions'])}: n {h['n']} (dropped {h['n_dropped']}), estimate "
                   f"{_fmt(h['estimate'])} [{_fmt(lo)}, {_fmt(hi)}], p {_fmt(h['p'])}, corrected "
                   f"{_fmt(h['p_corrected'])}: {h['verdict'].upper()}"
                   + ("" if h["complete"] else " (incomplete)"))
    return out


def table_values(rows: list, column: str) -> list:
    """The values of ``column`` over rows of a ``study.csv`` read as strings (``csv.DictReader``):
    floats, ``None`` where empty or absent."""
    out = []
    for r in rows:
        v = r.get(column)
        out.append(None if v in (None, "", "None", "nan") else float(v))
    return out


def predictions_of_section(sec: dict):
    """The registered block (:class:`neuroevo.study.schema.PredictionsConfig`) rebuilt from a
    ``study.json`` ``predictions`` section; its ``registered_sha256`` must match, else
    ``UserError`` (the section was not written from the block it names)."""
    keys = ("id", "theory", "statement", "statistic", "test", "value", "p0", "direction", "sesoi")
    hyps = []
    for h in sec["hypotheses"]:
        d = {k: h[k] for k in keys if h.get(k) is not None}
        if h["test"] == "mannwhitney":
            d["conditions"] = list(h["conditions"])
        else:
            d["condition"] = h["conditions"][0]
        hyps.append(d)
    pred = PredictionsConfig.model_validate({
        "seeds": sec["seeds_registered"], "alpha": sec["alpha"], "correction": sec["correction"],
        "bootstrap_seed": sec["bootstrap_seed"], "hypotheses": hyps})
    if registered_sha256(pred) != sec["registered_sha256"]:
        raise UserError("study.json: predictions: the section does not rebuild the block it was "
                        f"registered as (sha256 {sec['registered_sha256'][:16]}...)")
    return pred


def verdicts_of_results(results_dir) -> dict:
    """The ``predictions`` section recomputed from a committed results folder alone
    (``study.json``'s registered block and the rows of ``study.csv``; no run folders)."""
    d = pathlib.Path(results_dir)
    try:
        rep = json.loads((d / "study.json").read_text(encoding="utf-8"))
        with open(d / "study.csv", newline="", encoding="utf-8") as fh:
            rows = list(csv.DictReader(fh))
    except (OSError, ValueError) as exc:
        raise UserError(f"{d}: not a study results folder (study.json and study.csv): {exc}") from None
    sec = rep.get("predictions")
    if not sec:
        raise UserError(f"{d}/study.json: no registered predictions to give verdicts for")
    pred = predictions_of_section(sec)
    conditions = list(rep.get("conditions") or sorted({r["condition"] for r in rows}))
    return verdicts(pred, rows, conditions, list(rep.get("missing") or []), values=table_values)
