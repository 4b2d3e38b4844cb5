"""The study report: statistics over seeds per condition, files and plots.

:func:`build_report` reads a study folder (``neuroevo.study.run``) and returns
the contents of ``DIR/study.json``::

    {"study": NAME, "study_hash": hex, "probe": NAME, "reference": NAME,
     "seeds": [...], "complete": bool, "missing": ["cond/seed_s", ...],
     "conditions": {NAME: {
        "n": int,                                   # runs analysed
        "cost": {"median", "ci95": [lo, hi], "p_vs_reference"},
        "muscle1": {
           "rho":         {"median", "ci95", "wilcoxon_p", "p_vs_reference"},
           "concordance": {"median", "ci95", "wilcoxon_p", "p_vs_reference"},
           "ordered_share": {"value", "ci95", "k", "n"},
           METRIC: {"median", "ci95", "p_vs_reference"}, ...},
        "muscle2": {...},
        "gen0": {"muscle1": {"rho": {"median", "ci95", "wilcoxon_p", "n"}}, "muscle2": {...}}}},
     "baselines": {NAME: {"cost": x, "muscle1": {"rho", "rho_null_975", "concordance", ...},
                          "muscle2": {...}}},
     "checks": {"gen0_rho": {"muscle1": {"median", "ci95", "n", "wilcoxon_p", "centred"},
                             "muscle2": {...}}}}

With ``permutations: K`` in the study file (Dideriksen et al.'s test, off by
default) the report also has ``"permutations": K`` at the top and, per
condition, ``"permutations": {"k", "n", "p": {"median", "ci95"}, "beats":
{"value", "ci95", "k", "n"}, "random_delta": {"median", "ci95"},
"size_order_delta": {"median", "ci95"}, "size_order_better": {"value", "ci95",
"k", "n"}}``: over the condition's runs, the median of each run's one-sided
permutation p (``neuroevo.study.run.permutation_summary``: (1 + the number of
random reassignments costing no more than the evolved assignment) / (K + 1)),
the share of runs whose evolved assignment beats the random ones (p <= 0.05)
with a Wilson 95 % interval, the median of each run's median (random cost -
evolved cost) and of (size-ordered cost - evolved cost) on the run's task, and
the share of runs where the size-ordered reassignment costs less than the
evolved one.  Without it these keys are absent (study.json, .csv and .md are
then as before).

Definitions (``neuroevo.study.stats``): medians with a 95 % percentile-
bootstrap CI over seeds (fixed seed); ``wilcoxon_p``: two-sided one-sample
Wilcoxon signed-rank test against 0 (rho) or 0.5 (concordance: the
expectation of a random order); ``p_vs_reference``: two-sided Mann-Whitney U
of the condition's seeds against the reference's, Holm-adjusted over the
non-reference conditions, one family per metric and muscle (None for the
reference itself); ``ordered_share``: the share of seeds whose rho exceeds
its permutation null's 97.5th percentile (``rho_null_975``), an undefined rho
counting as not ordered, with a Wilson 95 % interval.  ``cost`` is the run's
final best weighted cost (the hall of fame's best; lower is better).
Recruitment figures are those of the run's best genome on the probe; ``gen0``
the same for generation 0's best genome, the guard that order is not built in
(``checks.gen0_rho``: all runs pooled, each distinct generation-0 genome once;
``centred``: the CI of that median contains 0).
Every figure that cannot be computed (too few seeds, undefined metrics) is
``null``.

With a ``predictions`` block in the study file the report also has
``"predictions"``: the block's verdicts (``neuroevo.study.predictions.verdicts``),
first in ``study.md``.  ``study.csv``'s columns are ``neuroevo.study.columns``'.

Files: ``study.json``; ``study.csv`` (one row per run); ``study.md`` (the
tables); the plots (:mod:`neuroevo.study.plots`): ``plots/rho_by_condition.png``,
``plots/cost_by_condition.png``, ``plots/rho_over_generations.png`` (median over
seeds of the per-generation best's rho, where the run log carries it).
"""
from __future__ import annotations

import csv
import io
import json
import math
import pathlib
from typing import Any, Optional

from neuroevo.study import stats as st
from neuroevo.study.folder import (EXTRA_METRICS, MUSCLES, TYPES, baseline_rows, collect_runs,
                                   get_metric, is_ordered)

__all__ = ["build_report", "write_report", "collect_runs", "EXTRA_METRICS",
           "format_markdown"]

def _summ(values, mu: Optional[float] = None) -> dict:
    m = st.median_ci(values)
    out = {"median": m["median"], "ci95": m["ci95"]}
    if mu is not None:
        out["wilcoxon_p"] = st.wilcoxon_p(values, mu)
    return out


def build_report(out, collected: Optional[tuple] = None) -> dict:
    """The ``study.json`` dict of a study folder (module docstring); ``collected``: what
    :func:`collect_runs` returned for it, if already read."""
    rs, h, rows, missing = collected if collected is not None else collect_runs(out)
    conds = rs.conditions
    ref = rs.study.reference
    by = {c: [r for r in rows if r["condition"] == c] for c in conds}
    res: dict = {"study": rs.study.name, "study_hash": h, "probe": rs.study.probe,
                 "reference": ref, "seeds": list(rs.study.seeds), "complete": not missing,
                 "missing": missing, "conditions": {}}
    # the samples: (condition, part, muscle or None, metric) -> list over seeds; part
    # "probe": the final best on the probe, "task": on the run's own task episodes
    samples: dict = {}
    for c in conds:
        rr = by[c]
        samples[(c, None, None, "cost")] = [r["cost"] for r in rr]
        samples[(c, None, None, "probe_cost")] = [(r["final"] or {}).get("probe_cost") for r in rr]
        samples[(c, None, None, "error")] = [(r["terms"] or {}).get("error") for r in rr]
        for part in ("probe", "task"):
            for m in MUSCLES:
                src = [_part(r["final"], part) for r in rr]
                samples[(c, part, m, "rho")] = [get_metric(f, m, "rho") for f in src]
                samples[(c, part, m, "concordance")] = [get_metric(f, m, "concordance") for f in src]
                for name, key, sub in EXTRA_METRICS:
                    samples[(c, part, m, name)] = [get_metric(f, m, key, sub) for f in src]
    # Mann-Whitney vs the reference, Holm per (part, muscle, metric) family
    pref: dict = {}
    others = [c for c in conds if c != ref]
    metric_keys = {key[1:] for key in samples}
    for mk in metric_keys:
        raw = [st.mannwhitney_p(samples[(c, *mk)], samples[(ref, *mk)]) for c in others]
        for c, p in zip(others, st.holm(raw)):
            pref[(c, *mk)] = p

    def block(c, part, m, rr):
        mm: dict = {}
        mm["rho"] = {**_summ(samples[(c, part, m, "rho")], 0.0),
                     "p_vs_reference": pref.get((c, part, m, "rho"))}
        mm["concordance"] = {**_summ(samples[(c, part, m, "concordance")], 0.5),
                             "p_vs_reference": pref.get((c, part, m, "concordance"))}
        k = sum(1 for r in rr if is_ordered(_part(r["final"], part), m))
        mm["ordered_share"] = st.wilson(k, len(rr))
        for name, _, _ in EXTRA_METRICS:
            mm[name] = {**_summ(samples[(c, part, m, name)]),
                        "p_vs_reference": pref.get((c, part, m, name))}
        return mm

    for c in conds:
        rr = by[c]
        e: dict = {"n": len(rr)}
        e["cost"] = {**_summ(samples[(c, None, None, "cost")]),
                     "p_vs_reference": pref.get((c, None, None, "cost"))}
        e["error"] = {**_summ(samples[(c, None, None, "error")]),
                      "p_vs_reference": pref.get((c, None, None, "error"))}
        e["probe_cost"] = {**_summ(samples[(c, None, None, "probe_cost")]),
                           "p_vs_reference": pref.get((c, None, None, "probe_cost"))}
        for m in MUSCLES:
            e[m] = block(c, "probe", m, rr)
        e["task"] = {m: block(c, "task", m, rr) for m in MUSCLES}
        e["gen0"] = {}
        for m in MUSCLES:
            vals = [get_metric(r["gen0"], m, "rho") for r in rr]
            e["gen0"][m] = {"rho": {**_summ(vals, 0.0), "n": len(st.clean(vals))}}
        res["conditions"][c] = e
    # generation 0 pooled over every run: rho should centre on 0
    checks: dict = {"gen0_rho": {}}
    # runs of one seed under conditions that differ only in fitness share generation 0's
    # population, and often its best: each distinct generation-0 genome counts once
    seen, g0 = set(), []
    for r in rows:
        sha = ((r["gen0"] or {}).get("genome") or {}).get("genes_sha256")
        key = sha if sha is not None else (r["condition"], r["seed"])
        if key not in seen:
            seen.add(key)
            g0.append(r)
    for m in MUSCLES:
        vals = [get_metric(r["gen0"], m, "rho") for r in g0]
        s = st.median_ci(vals)
        lo, hi = s["ci95"]
        checks["gen0_rho"][m] = {"median": s["median"], "ci95": s["ci95"], "n": s["n"],
                                 "wilcoxon_p": st.wilcoxon_p(vals, 0.0),
                                 "centred": (None if lo is None else bool(lo <= 0.0 <= hi))}
    checks["random_rho"] = _random_check(pathlib.Path(out))
    res["checks"] = checks
    res["baselines"] = baseline_rows(pathlib.Path(out), rs)
    k = int(getattr(rs.study, "permutations", 0) or 0)
    if k:
        res["permutations"] = k
        for c in conds:
            res["conditions"][c]["permutations"] = _permutation_block(by[c])
    pred = getattr(rs.study, "predictions", None)
    if pred is not None:                # only with a registered block: files stay as they were
        from neuroevo.study.predictions import verdicts
        res["predictions"] = verdicts(pred, rows, conds, missing)
    return res


def _perm(r: dict) -> Optional[dict]:
    """A run's ``permutation_summary`` (None: not measured)."""
    p = (r.get("final") or {}).get("permutations")
    return p if isinstance(p, dict) else None


def _permutation_block(rr: list) -> dict:
    """Dideriksen et al.'s test over a condition's runs (module docstring)."""
    perms = [p for p in (_perm(r) for r in rr) if p is not None]
    n = len(perms)
    return {"k": perms[0]["k"] if perms else None, "n": n,
            "p": _summ([p["p"] for p in perms]),
            "beats": st.wilson(sum(1 for p in perms if p["beats"]), n),
            "random_delta": _summ([p["random_delta_median"] for p in perms]),
            "size_order_delta": _summ([p["size_order_delta"] for p in perms]),
            "size_order_better": st.wilson(sum(1 for p in perms if p["size_order_cost"]
                                               < p["original_cost"]), n)}


def _part(final: Optional[dict], part: str) -> Optional[dict]:
    """The muscles of a trimmed analysis on the probe (its top level) or on the task."""
    if not final:
        return None
    return final if part == "probe" else final.get("task")


def _random_check(out: pathlib.Path) -> Optional[dict]:
    """rho of the random-genome sample (``neuroevo.study.run.random_job``), per muscle."""
    p = out / "analysis" / "random_sample.json"
    if not p.is_file():
        return None
    rec = json.loads(p.read_text(encoding="utf-8"))
    res: dict = {"k": rec["k"], "seed": rec["seed"]}
    for m in MUSCLES:
        vals = [get_metric(g, m, "rho") for g in rec["genomes"]]
        s = st.median_ci(vals)
        lo, hi = s["ci95"]
        k = sum(1 for g in rec["genomes"] if is_ordered(g, m))
        res[m] = {"median": s["median"], "ci95": s["ci95"], "n_defined": s["n"],
                  "wilcoxon_p": st.wilcoxon_p(vals, 0.0),
                  "centred": (None if lo is None else bool(lo <= 0.0 <= hi)),
                  "ordered_share": st.wilson(k, len(rec["genomes"])),
                  "concordance": st.median_ci([get_metric(g, m, "concordance") for g in rec["genomes"]])}
    return res


# ---------------------------------------------------------------------------
# baselines
# ---------------------------------------------------------------------------
# ---------------------------------------------------------------------------
# files
# ---------------------------------------------------------------------------
def _fmt(x, nd: int = 3) -> str:
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if abs(x) != 0 and (abs(x) < 10 ** (-nd) or abs(x) >= 1e4):
        return f"{x:.2e}"
    return f"{x:.{nd}f}"


def _mci(e: dict, nd: int = 3) -> str:
    lo, hi = e["ci95"]
    return f"{_fmt(e['median'], nd)} [{_fmt(lo, nd)}, {_fmt(hi, nd)}]"


def _p(x) -> str:
    return "-" if x is None else (f"{x:.3g}")


def _order_table(rep: dict, m: str, part: str) -> list[str]:
    L = ["| condition | n | final best cost | U p | its error [rad] | U p | probe cost | rho | W p "
         "| U p | concordance | W p | U p | ordered | gen-0 rho |",
         "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for c, e in rep["conditions"].items():
        mm = e[m] if part == "probe" else e["task"][m]
        r, k, o, g = mm["rho"], mm["concordance"], mm["ordered_share"], e["gen0"][m]["rho"]
        L.append(f"| {c} | {e['n']} | {_mci(e['cost'], 4)} | {_p(e['cost']['p_vs_reference'])} "
                 f"| {_mci(e['error'], 4)} | {_p(e['error']['p_vs_reference'])} "
                 f"| {_mci(e['probe_cost'], 3)} "
                 f"| {_mci(r)} | {_p(r['wilcoxon_p'])} | {_p(r['p_vs_reference'])} "
                 f"| {_mci(k)} | {_p(k['wilcoxon_p'])} | {_p(k['p_vs_reference'])} "
                 f"| {o['k']}/{o['n']} [{_fmt(o['ci95'][0], 2)}, {_fmt(o['ci95'][1], 2)}] "
                 f"| {_mci(g)} |")
    return L


def _type_table(rep: dict, m: str, part: str) -> list[str]:
    names = ("pulse_share_S", "pulse_share_FR", "pulse_share_FF", "rate_Hz_S", "rate_Hz_FR",
             "rate_Hz_FF", "min_c0_ratio_S", "min_c0_ratio_FR", "min_c0_ratio_FF", "force_cv",
             "switches_per_s", "substitutions_per_s")
    L = ["| condition | pulse share S | FR | FF | rate [Hz] S | FR | FF | min C0 ratio S | FR "
         "| FF | force CV | switches/s | substitutions/s |",
         "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for c, e in rep["conditions"].items():
        mm = e[m] if part == "probe" else e["task"][m]
        L.append("| " + " | ".join([c] + [_mci(mm[n], 2) + _star(mm[n]) for n in names]) + " |")
    return L


def _permutation_table(rep: dict) -> list[str]:
    L = [f"## Does the evolved assignment matter? (Dideriksen et al.'s test, K = "
         f"{rep['permutations']})", "",
         "Each run's best re-evaluated on its own task with its motoneurons reassigned to the "
         "units within each muscle: K times at random and once in size order. p: one-sided "
         "permutation p of the evolved assignment against the random ones, (1 + random "
         "costing <= evolved) / (K + 1); beats: runs with p <= 0.05 (Wilson 95 %); deltas: "
         "cost - evolved cost (positive: worse than the evolved assignment).", "",
         "| condition | n | median p | beats | median random delta | size-order delta "
         "| size order better |", "|---|---|---|---|---|---|---|"]
    for c, e in rep["conditions"].items():
        pm = e.get("permutations") or {}
        if not pm:
            continue
        b, so = pm["beats"], pm["size_order_better"]

        def share(w):
            return f"{w['k']}/{w['n']} [{_fmt(w['ci95'][0], 2)}, {_fmt(w['ci95'][1], 2)}]"

        L.append(f"| {c} | {pm['n']} | {_mci(pm['p'])} | {share(b)} "
                 f"| {_mci(pm['random_delta'], 4)} | {_mci(pm['size_order_delta'], 4)} "
                 f"| {share(so)} |")
    return L + [""]


def _star(e: dict) -> str:
    """`` *`` when the Holm-corrected Mann-Whitney p against the reference is < 0.05."""
    p = e.get("p_vs_reference")
    return " *" if p is not None and p < 0.05 else ""


def format_markdown(rep: dict) -> str:
    """``study.md``: the tables of a report dict."""
    L = [f"# Study {rep['study']}", "",
         f"Probe `{rep['probe']}`; reference condition `{rep['reference']}`; seeds "
         f"{rep['seeds']}; study hash `{rep['study_hash'][:12]}`."
         + ("" if rep["complete"] else f" **Incomplete**: missing {', '.join(rep['missing'])}."),
         ""]
    if rep.get("predictions"):
        from neuroevo.study.predictions import markdown
        L += markdown(rep["predictions"])
    L += [
         "Medians over seeds with 95 % bootstrap CIs. Final best cost: the run's weighted cost "
         "on its own task (each condition's own weights); probe cost: the same genome's cost "
         "on the probe (the condition's weights). W p: one-sample Wilcoxon (rho against 0, "
         "concordance against 0.5); U p: Mann-Whitney U against the reference, Holm-corrected "
         "(* in the type tables: U p < 0.05); ordered: seeds with rho above its permutation "
         "null's 97.5th percentile, Wilson 95 % interval.", ""]
    for m in MUSCLES:
        L += [f"## {m}: order on the probe", ""] + _order_table(rep, m, "probe") + [""]
        L += [f"### {m}: fibre types, desensitization, steadiness, rotation on the probe", ""]
        L += _type_table(rep, m, "probe") + [""]
    for m in MUSCLES:
        L += [f"## {m}: on each run's own task episodes", ""]
        L += _order_table(rep, m, "task") + [""] + _type_table(rep, m, "task") + [""]
    if rep.get("baselines"):
        L += ["## Baselines (same probe)", "",
              "| baseline | cost on the reference task | m1 rho | m1 rho null 97.5 % "
              "| m1 concordance | m2 rho | m2 concordance |", "|---|---|---|---|---|---|---|"]
        for n, b in rep["baselines"].items():
            if b is None:
                L.append(f"| {n} | (not analysed) | | | | | |")
                continue
            L.append(f"| {n} | {_fmt(b['cost'], 4)} | {_fmt(b['muscle1']['rho'])} "
                     f"| {_fmt(b['muscle1']['rho_null_975'])} | {_fmt(b['muscle1']['concordance'])} "
                     f"| {_fmt(b['muscle2']['rho'])} | {_fmt(b['muscle2']['concordance'])} |")
        L.append("")
    if rep.get("permutations"):
        L += _permutation_table(rep)
    L += ["## Check: generation 0's rho centres on 0", ""]
    for m, g in rep["checks"]["gen0_rho"].items():
        L.append(f"- {m}, generation 0's bests: median {_fmt(g['median'])} [{_fmt(g['ci95'][0])}, "
                 f"{_fmt(g['ci95'][1])}] over {g['n']} distinct genomes, Wilcoxon p "
                 f"{_p(g['wilcoxon_p'])}; CI contains 0: "
                 f"{_fmt(g['centred']) if g['centred'] is not None else '-'}")
    rc = rep["checks"].get("random_rho")
    if rc:
        for m in MUSCLES:
            g = rc[m]
            o = g["ordered_share"]
            L.append(f"- {m}, {rc['k']} random genomes (unselected, seed {rc['seed']}): median rho "
                     f"{_fmt(g['median'])} [{_fmt(g['ci95'][0])}, {_fmt(g['ci95'][1])}] over "
                     f"{g['n_defined']} with rho defined, Wilcoxon p {_p(g['wilcoxon_p'])}; "
                     f"CI contains 0: {_fmt(g['centred']) if g['centred'] is not None else '-'}; "
                     f"above the null's 97.5 %: {o['k']}/{o['n']}")
    L.append("")
    return "\n".join(L)


def _csv_text(rows: list[dict], columns: list[str]) -> str:
    """One row per run, the columns ``columns`` (``neuroevo.study.columns.study_columns``
    of the study: cost and terms, per part (probe, task) and muscle the figures, with
    ``permutations`` K > 0 each run's Dideriksen test (``perm_*``), then the order
    figures, the common drive's beta and the levels task's per-level figures)."""
    from neuroevo.study.columns import run_values
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)

    def cell(v):
        if v is None:
            return ""
        if isinstance(v, (bool, int, str)):
            return int(v) if isinstance(v, bool) else v
        return repr(float(v))

    for r in rows:
        vals = run_values(r)
        w.writerow([cell(vals.get(c)) for c in columns])
    return buf.getvalue()


def write_report(out, plots: bool = True) -> dict:
    """Build the report of the study folder ``out`` and write study.json/.csv/.md, the
    champions and condition configs (``neuroevo.study.results``) and plots."""
    from neuroevo.runs.checkpoint import atomic_write_bytes
    out = pathlib.Path(out)
    collected = collect_runs(out)               # every analysis file read once
    rep = build_report(out, collected)
    rs, _, rows, _ = collected
    atomic_write_bytes(out / "study.json",
                       (json.dumps(rep, indent=1, allow_nan=False) + "\n").encode())
    from neuroevo.study.columns import study_columns, union_columns
    cols = union_columns(study_columns(rs.experiments, int(getattr(rs.study, "permutations", 0)
                                                           or 0)))
    atomic_write_bytes(out / "study.csv", _csv_text(rows, cols).encode())
    atomic_write_bytes(out / "study.md", format_markdown(rep).encode())
    from neuroevo.study.results import write_results
    write_results(out, rs, rows)            # champions/, conditions/: replayable alone
    if plots and rows:
        from neuroevo.study.plots import draw_plots
        draw_plots(out, rep, rows, rs)
    return rep


def __getattr__(name):
    if name == "write_plots":       # the plots live in neuroevo.study.plots
        from neuroevo.study.plots import write_plots
        return write_plots
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
