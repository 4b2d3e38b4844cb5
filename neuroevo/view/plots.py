"""Paper plots of a run and of one replayed episode (matplotlib): into your Axes, or PNG files.

``make_plots(trace, run_log_records, out_dir) -> list[Path]`` writes, into
``out_dir`` (created if missing):

- ``fitness_terms.png``: per generation, each fitness term's population mean
  with its min..max band, and the best individual's fitness (from the run log's
  ``read_generations`` records; skipped if there are none);
- ``angle.png``: joint angle against the target [deg] over the episode(s);
- ``muscle_forces.png``: both muscles' forces [N];
- ``spike_raster.png``: motoneuron spikes, one row per motor unit, sorted by
  muscle then type (S, FR, FF), coloured by type;
- ``c0.png``: each unit's C0 (end-plate desensitization) as a fraction of its
  start value, per muscle, coloured by type;
- ``recruitment.png``: for each unit, the muscle force at which each of its
  bursts starts (a first spike after at least ``burst_gap_s`` of silence),
  units ordered by type: with orderly recruitment (Henneman's size principle)
  S units start at lower forces than FR, FR lower than FF; the title gives
  each muscle's rho and concordance (``neuroevo.metrics.recruitment``);
- ``recruitment_rho.png`` and ``pulse_shares.png`` (from the run log's
  ``/generation/recruitment`` records, skipped if there are none): per
  generation, the best individual's rho per muscle (task and probe) against
  the 97.5th percentile of its permutation null, and its share of pulses per
  fibre type.

``trace`` is a normalised episode trace (``neuroevo.sim.episode_trace.episode_trace``)
or anything it accepts (then pass ``params=`` or a ``dt_s`` in the trace), or a
list of them (one per episode): ``angle.png`` then has a panel per episode (up
to 6) and the other plots show the first episode.
Each plot has two functions: ``draw_<name>(data, ax=None, ...)`` draws into ``ax``
(a new figure when None; a multi-panel plot given one Axes divides that Axes'
place among its panels, or takes a sequence of Axes) and returns its Axes (a
list for a multi-panel plot), after scikit-learn's ``Display.plot(ax=)``; and
``plot_<name>(data, path, ...)`` writes the PNG (a ``matplotlib.figure.Figure``
of its own, no pyplot: the backend is never touched, so importing this module
changes nothing process-wide). ``neuroevo.plot`` exposes the ``draw_`` functions
as ``neuroevo.plot.<name>``.  ``trace`` may also be a ``neuroevo.runs.episode.Episode``
(its ``.trace`` is used) and ``records`` a ``neuroevo.api.Run`` (its ``.records``).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from neuroevo.sim.episode_trace import TYPE_NAMES, episode_trace

TYPE_COLORS = {"S": "#1f77b4", "FR": "#2ca02c", "FF": "#d62728"}
DPI = 110


def _save(fig: Figure, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    return path


def _new_axes(figsize, rows: int = 1, cols: int = 1, **kw) -> list:
    """A new pyplot figure's Axes (shown in a notebook); pyplot is imported here only."""
    import matplotlib.pyplot as plt

    _fig, axes = plt.subplots(rows, cols, figsize=figsize, squeeze=False, **kw)
    return list(axes.ravel())


def _axes(ax, rows: int, cols: int, figsize, **kw) -> list:
    """``rows * cols`` Axes to draw into: new ones (``ax`` None), ``ax`` itself (one
    panel), ``ax``'s place divided into a grid (an Axes and several panels), or the
    first ``rows * cols`` of a sequence of Axes."""
    n = rows * cols
    if ax is None:
        return _new_axes(figsize, rows, cols, **kw)
    if isinstance(ax, Axes):
        if n == 1:
            return [ax]
        fig, spec = ax.figure, ax.get_subplotspec()
        if spec is None:
            raise ValueError("ax: an Axes of a subplot grid is needed to hold several panels")
        ax.remove()
        grid = spec.subgridspec(rows, cols)
        out = []
        for i in range(n):
            share = {k: out[0] for k, v in (("sharex", kw.get("sharex")), ("sharey", kw.get("sharey")))
                     if v and out}
            out.append(fig.add_subplot(grid[i // cols, i % cols], **share))
        return out
    axes = list(np.ravel(np.asarray(ax, dtype=object)))
    if len(axes) < n or not all(isinstance(a, Axes) for a in axes[:n]):
        raise ValueError(f"ax: expected an Axes or a sequence of {n} Axes, got {ax!r}")
    return axes[:n]


def _file_axes(figsize, rows: int = 1, cols: int = 1, **kw) -> tuple[Figure, list]:
    """A pyplot-free figure for a PNG file, and its Axes."""
    fig = Figure(figsize=figsize)
    axes = fig.subplots(rows, cols, squeeze=False, **kw)
    return fig, list(axes.ravel())


def _trace(x: Any) -> Any:
    """The normalised trace dict of an Episode (its ``.trace``), else ``x``."""
    return getattr(x, "trace", x)


def _records(x: Any) -> list:
    """Run-log records: a Run's ``.records``, else ``x`` as a list (None: [])."""
    x = getattr(x, "records", x)
    return list(x or [])


def unit_order(trace: dict) -> list[int]:
    """Unit indices sorted by muscle, then type S, FR, FF, then index."""
    rank = {t: i for i, t in enumerate(TYPE_NAMES)}
    return sorted(range(len(trace["unit_types"])),
                  key=lambda i: (int(trace["unit_muscle"][i]), rank.get(trace["unit_types"][i], 9), i))


def _fitness_terms_grid(records: Sequence[dict]) -> tuple[int, int, int]:
    n = len(records[0]["stats"].get("terms", {})) + 1
    cols = min(n, 3)
    return n, -(-n // cols), cols


def draw_best_fitness(records: Any, ax=None) -> Axes:
    """The best individual's fitness per generation (the first objective of a
    multi-objective run) from the run log's records."""
    records = _records(records)
    (ax,) = _axes(ax, 1, 1, (4.2, 3.0))
    gens = np.array([r["generation"] for r in records])
    fit = [r["best"]["fitness"] for r in records]
    fit = np.array([f if np.isscalar(f) else f[0] for f in fit], dtype=float)
    ax.plot(gens, fit, color="k", lw=1.5, marker="." if len(gens) < 40 else None)
    ax.set_title("best fitness (cost, lower is better)"
                 if records and np.ndim(records[0]["best"]["fitness"]) == 0 else "best: first objective")
    ax.set_xlabel("generation")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    return ax


def draw_fitness_terms(records: Any, ax=None) -> list:
    """Fitness terms per generation (mean line, min..max band), one panel per term, and
    the best fitness (:func:`draw_best_fitness`) in the last; empty records: no panels."""
    records = _records(records)
    if not records:
        return []
    n, rows, cols = _fitness_terms_grid(records)
    axes = _axes(ax, rows, cols, (4.2 * cols, 3.0 * rows))
    gens = np.array([r["generation"] for r in records])
    terms = list(records[0]["stats"].get("terms", {}))
    for ax, term in zip(axes, terms):
        vals = {k: np.array([r["stats"]["terms"].get(term, {}).get(k, np.nan) for r in records],
                            dtype=float) for k in ("min", "mean", "max")}
        ax.fill_between(gens, vals["min"], vals["max"], color="#9ecae1", alpha=0.6, label="min..max")
        ax.plot(gens, vals["mean"], color="#08519c", lw=1.5, label="mean")
        ax.set_title(term)
        ax.set_xlabel("generation")
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        finite = np.concatenate([v[np.isfinite(v)] for v in vals.values()])
        if finite.size and finite.min() > 0 and finite.max() / finite.min() > 100:
            ax.set_yscale("log")
        ax.legend(fontsize=7)
    draw_best_fitness(records, ax=axes[len(terms)])
    for ax in axes[n:]:
        ax.axis("off")
    return axes[:n]


def plot_fitness_terms(records: Sequence[dict], path: Path) -> Path | None:
    """PNG of :func:`draw_fitness_terms`; None without records."""
    records = _records(records)
    if not records:
        return None
    _n, rows, cols = _fitness_terms_grid(records)
    fig, axes = _file_axes((4.2 * cols, 3.0 * rows), rows, cols)
    draw_fitness_terms(records, ax=axes)
    return _save(fig, path)


def _episodes(trace: Any, max_episodes: int) -> list:
    if isinstance(trace, dict) or hasattr(trace, "trace"):
        return [_trace(trace)]
    return [_trace(t) for t in list(trace)[:max_episodes]]


def draw_angle(trace: Any, ax=None, max_episodes: int = 6) -> list:
    """Joint angle and target [deg] against episode time [s]; one panel per episode
    (up to ``max_episodes``) when given a list of episode traces."""
    traces = _episodes(trace, max_episodes)
    axes = _axes(ax, len(traces), 1, (7, 2.4 * len(traces) + 0.8), sharex=True)
    for e, (tr, ax) in enumerate(zip(traces, axes)):
        t = tr["time_s"]
        ax.plot(t, np.degrees(tr["theta"]), color="k", lw=1.4, label="angle")
        if np.isfinite(tr["target"]).any():
            ax.plot(t, np.degrees(tr["target"]), color="#d62728", lw=1.2, ls="--", label="target")
        if np.any(tr["contact"] > 0):
            ax.fill_between(t, 0, 180, where=tr["contact"] > 0, color="orange", alpha=0.2,
                            label="contact")
        ax.set_ylim(0, 180)
        ax.set_ylabel("angle [deg]")
        ax.legend(loc="best", fontsize=8)
        if len(traces) > 1:
            ax.set_title(f"episode {e}", fontsize=9)
    axes[-1].set_xlabel("time [s]")
    return axes


def plot_angle(trace: dict | Sequence[dict], path: Path, max_episodes: int = 6) -> Path:
    """PNG of :func:`draw_angle`, titled."""
    n = len(_episodes(trace, max_episodes))
    fig, axes = _file_axes((7, 2.4 * n + 0.8), n, 1, sharex=True)
    draw_angle(trace, ax=axes, max_episodes=max_episodes)
    fig.suptitle("joint angle against target")
    return _save(fig, path)


def draw_forces(trace: Any, ax=None) -> Axes:
    """Muscle 1 (flexor) and muscle 2 (extensor) forces [N] against time [s]."""
    trace = _trace(trace)
    (ax,) = _axes(ax, 1, 1, (7, 3.2))
    t = trace["time_s"]
    ax.plot(t, trace["force"][:, 0], color="#1f77b4", lw=1.2, label="muscle 1 (flexes to 0)")
    ax.plot(t, trace["force"][:, 1], color="#ff7f0e", lw=1.2, label="muscle 2 (extends to pi)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("force [N]")
    ax.legend(loc="best", fontsize=8)
    ax.set_title("muscle forces")
    return ax


def plot_forces(trace: dict, path: Path) -> Path:
    """PNG of :func:`draw_forces`."""
    fig, axes = _file_axes((7, 3.2))
    draw_forces(trace, ax=axes[0])
    return _save(fig, path)


def draw_raster(trace: Any, ax=None) -> Axes:
    """Motoneuron spike raster, rows sorted by muscle and type, coloured by type."""
    trace = _trace(trace)
    order = unit_order(trace)
    (ax,) = _axes(ax, 1, 1, (7, 0.25 * len(order) + 1.4))
    t = trace["time_s"]
    spikes = trace["mn_spikes"]
    for row, i in enumerate(order):
        k = np.nonzero(spikes[:, i] > 0)[0]
        ax.vlines(t[k], row + 0.1, row + 0.9, color=TYPE_COLORS.get(trace["unit_types"][i], "k"), lw=0.8)
    ax.set_yticks(np.arange(len(order)) + 0.5)
    ax.set_yticklabels([trace["unit_names"][i] for i in order], fontsize=7)
    ax.set_ylim(0, len(order))
    ax.invert_yaxis()
    ax.set_xlim(0, t[-1] if len(t) else 1)
    ax.set_xlabel("time [s]")
    ax.set_title("motoneuron spikes (S blue, FR green, FF red)")
    m = np.asarray(trace["unit_muscle"])[order]
    for row in np.nonzero(np.diff(m))[0]:
        ax.axhline(row + 1, color="grey", lw=0.8)
    return ax


def plot_raster(trace: dict, path: Path) -> Path:
    """PNG of :func:`draw_raster`."""
    fig, axes = _file_axes((7, 0.25 * len(_trace(trace)["unit_types"]) + 1.4))
    draw_raster(trace, ax=axes[0])
    return _save(fig, path)


def draw_c0(trace: Any, ax=None) -> list:
    """Each unit's C0 relative to its value at the first step, one panel per muscle."""
    trace = _trace(trace)
    axes = _axes(ax, 1, 2, (9, 3.2), sharey=True)
    t = trace["time_s"]
    c0 = trace["c0"]
    start = np.where(c0[0] > 0, c0[0], 1.0)
    rel = c0 / start
    for mi, ax in zip((1, 2), axes):
        seen = set()
        for i in unit_order(trace):
            if int(trace["unit_muscle"][i]) != mi:
                continue
            ty = trace["unit_types"][i]
            ax.plot(t, rel[:, i], color=TYPE_COLORS.get(ty, "k"), lw=1.0,
                    label=ty if ty not in seen else None)
            seen.add(ty)
        ax.set_title(f"muscle {mi}: C0 / C0(start)")
        ax.set_xlabel("time [s]")
        ax.legend(fontsize=8)
    axes[0].set_ylabel("relative C0 (desensitization)")
    lo = np.nanmin(rel) if np.isfinite(rel).any() else 0.0
    axes[0].set_ylim(min(0.0, lo) if lo < 0.5 else 0.5 * lo, 1.05)
    return axes


def plot_c0(trace: dict, path: Path) -> Path:
    """PNG of :func:`draw_c0`."""
    fig, axes = _file_axes((9, 3.2), 1, 2, sharey=True)
    draw_c0(trace, ax=axes)
    return _save(fig, path)


def recruitment_forces(trace: dict, burst_gap_s: float = 0.05) -> list[np.ndarray]:
    """Per unit: the force of its muscle [N] at the first spike of each burst
    (a spike after at least ``burst_gap_s`` of silence, or the unit's first)."""
    dt = trace["dt_s"]
    gap = max(1, int(round(burst_gap_s / dt)))
    out = []
    for i in range(trace["mn_spikes"].shape[1]):
        k = np.nonzero(trace["mn_spikes"][:, i] > 0)[0]
        starts = k[np.concatenate(([True], np.diff(k) > gap))] if k.size else k
        # the force just before the burst's first spike (what the other units made)
        prev = np.maximum(starts - 1, 0)
        out.append(trace["force"][prev, int(trace["unit_muscle"][i]) - 1])
    return out


def firing_vs_force(trace: dict, muscle: int, n_bins: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """``(bin centres [N] (n_bins,), firing probability per step (n_bins, n_mu))``: for
    the steps whose force of ``muscle`` (1 or 2) falls in each of ``n_bins`` equal
    force bins, the fraction in which each unit spiked (NaN for an empty bin)."""
    f = trace["force"][:, muscle - 1]
    ok = np.isfinite(f)
    lo, hi = (float(f[ok].min()), float(f[ok].max())) if ok.any() else (0.0, 1.0)
    hi = hi if hi > lo else lo + 1.0
    edges = np.linspace(lo, hi, n_bins + 1)
    idx = np.clip(np.digitize(f, edges) - 1, 0, n_bins - 1)
    fired = trace["mn_spikes"] > 0
    prob = np.full((n_bins, fired.shape[1]), np.nan)
    for b in range(n_bins):
        sel = ok & (idx == b)
        if sel.any():
            prob[b] = fired[sel].mean(axis=0)
    return 0.5 * (edges[:-1] + edges[1:]), prob


def recruitment_title(trace: dict, burst_gap_s: float = 0.05, metrics: dict | None = None) -> str:
    """``"muscle 1: rho 0.87, concordance 1.00 | muscle 2: ..."`` of a trace (or of
    ``metrics``, a ``recruitment_metrics`` dict).  Unit size: ``c0`` at its
    largest over the episode (C0 only falls from its nominal value)."""
    if metrics is None:
        from neuroevo.metrics.recruitment import recruitment_metrics
        c0 = np.asarray(trace["c0"], dtype=float)
        size = np.nanmax(c0, axis=0) if c0.size else np.ones(c0.shape[1])
        size = np.where(np.isfinite(size) & (size > 0), size, 1.0)
        metrics = recruitment_metrics(trace, c0_nominal=size, f_max_N=1.0, burst_gap_s=burst_gap_s)

    def f(x):
        return "n/a" if x is None else f"{x:.2f}"
    return " | ".join(f"muscle {m}: rho {f(metrics[f'muscle{m}']['rho'])}, concordance "
                      f"{f(metrics[f'muscle{m}']['concordance'])}" for m in (1, 2))


def _recruitment_axes(ax) -> list:
    """Three Axes: the onset strip on top (full width), the two muscles' panels below."""
    if ax is not None and not isinstance(ax, Axes):
        return _axes(ax, 1, 3, None)
    if ax is None:
        import matplotlib.pyplot as plt
        fig = plt.figure(figsize=(8.5, 6.4))
        grid = fig.add_gridspec(2, 2)
    else:
        fig, spec = ax.figure, ax.get_subplotspec()
        if spec is None:
            raise ValueError("ax: an Axes of a subplot grid is needed to hold the three panels")
        ax.remove()
        grid = spec.subgridspec(2, 2)
    return [fig.add_subplot(grid[0, :]), fig.add_subplot(grid[1, 0]), fig.add_subplot(grid[1, 1])]


def draw_recruitment(trace: Any, ax=None, burst_gap_s: float = 0.05,
                     metrics: dict | None = None) -> list:
    """Top: force at burst onset per unit, units ordered by muscle and type; the
    title gives rho and concordance per muscle (:func:`recruitment_title`).
    Bottom: each unit's firing probability per step against its muscle's force
    (size principle: S units fire from low forces on, FF units only at high forces).
    ``ax``: None, one Axes (its place divided), or three Axes (top, muscle 1, muscle 2)."""
    trace = _trace(trace)
    order = unit_order(trace)
    forces = recruitment_forces(trace, burst_gap_s)
    axes = _recruitment_axes(ax)
    ax = axes[0]
    for mi in (1, 2):
        axm = axes[mi]
        centres, prob = firing_vs_force(trace, mi)
        seen = set()
        for i in order:
            if int(trace["unit_muscle"][i]) != mi:
                continue
            ty = trace["unit_types"][i]
            axm.plot(centres, prob[:, i], color=TYPE_COLORS.get(ty, "k"), marker=".", lw=1.0,
                     label=ty if ty not in seen else None)
            seen.add(ty)
        axm.set_title(f"muscle {mi}: which units fire as force rises", fontsize=10)
        axm.set_xlabel(f"muscle {mi} force [N]")
        axm.set_ylabel("P(spike) per step")
        axm.set_ylim(-0.03, 1.03)
        axm.legend(fontsize=7)
    for x, i in enumerate(order):
        f = forces[i]
        col = TYPE_COLORS.get(trace["unit_types"][i], "k")
        if f.size:
            jitter = (np.arange(f.size) % 7 - 3) * 0.04
            ax.scatter(x + jitter, f, s=8, color=col, alpha=0.6)
            ax.hlines(np.median(f), x - 0.35, x + 0.35, color=col, lw=2)
    ax.set_xticks(np.arange(len(order)))
    ax.set_xticklabels([trace["unit_names"][i] for i in order], rotation=60, fontsize=7)
    m = np.asarray(trace["unit_muscle"])[order]
    for x in np.nonzero(np.diff(m))[0]:
        ax.axvline(x + 0.5, color="grey", lw=0.8)
    ax.set_ylabel("force at burst onset [N]")
    ax.set_title("recruitment: force when each unit starts a burst (bar: median)\n"
                 + recruitment_title(trace, burst_gap_s, metrics), fontsize=10)
    return axes


def plot_recruitment(trace: dict, path: Path, burst_gap_s: float = 0.05,
                     metrics: dict | None = None) -> Path:
    """PNG of :func:`draw_recruitment`."""
    fig = Figure(figsize=(8.5, 6.4))
    grid = fig.add_gridspec(2, 2)
    axes = [fig.add_subplot(grid[0, :]), fig.add_subplot(grid[1, 0]), fig.add_subplot(grid[1, 1])]
    draw_recruitment(trace, ax=axes, burst_gap_s=burst_gap_s, metrics=metrics)
    return _save(fig, path)


def _recruitment_records(records: Sequence[dict]) -> list[dict]:
    return [r for r in records if r.get("recruitment")]


def _num(x) -> float:
    return np.nan if x is None else float(x)


def draw_recruitment_rho(records: Any, ax=None) -> list:
    """Per muscle: the generation's best individual's rho on the task and on the
    probe, over generations, with the 97.5th percentile of rho's permutation null
    (dashed: above it, a random order is unlikely).  No recruitment records: no panels."""
    recs = _recruitment_records(_records(records))
    if not recs:
        return []
    axes = _axes(ax, 1, 2, (9.5, 3.4))
    gens = np.array([r["generation"] for r in recs])
    for ax, m in zip(axes, ("muscle1", "muscle2")):
        for part, col in (("task", "#08519c"), ("probe", "#d62728")):
            vals = [r["recruitment"].get(part) for r in recs]
            if not any(vals):
                continue
            rho = np.array([_num(v[m]["rho"]) if v else np.nan for v in vals])
            name = next((v.get("name") for v in vals if v and v.get("name")), part)
            ax.plot(gens, rho, color=col, marker="." if len(gens) < 40 else None, lw=1.2,
                    label=f"{part} ({name})" if part == "probe" else part)
            null = np.array([_num(v[m]["rho_null_975"]) if v else np.nan for v in vals])
            ax.plot(gens, null, color=col, ls="--", lw=0.8, alpha=0.7)
        ax.axhline(0.0, color="grey", lw=0.6)
        ax.set_ylim(-1.05, 1.05)
        ax.set_title(f"{m}: rho(size, threshold) of the best (dashed: null 97.5 %)", fontsize=9)
        ax.set_xlabel("generation")
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.legend(fontsize=7)
    return axes


def plot_recruitment_rho(records: Sequence[dict], path: Path) -> Path | None:
    """PNG of :func:`draw_recruitment_rho`; None without recruitment records."""
    if not _recruitment_records(_records(records)):
        return None
    fig, axes = _file_axes((9.5, 3.4), 1, 2)
    draw_recruitment_rho(records, ax=axes)
    return _save(fig, path)


def draw_pulse_shares(records: Any, ax=None) -> list:
    """Per muscle: the generation's best individual's share of pulses per fibre
    type (S, FR, FF) over generations, on the run's task (solid) and the probe
    (dotted).  No recruitment records: no panels."""
    recs = _recruitment_records(_records(records))
    if not recs:
        return []
    axes = _axes(ax, 1, 2, (9.5, 3.4))
    gens = np.array([r["generation"] for r in recs])
    for ax, m in zip(axes, ("muscle1", "muscle2")):
        for part, ls in (("task", "-"), ("probe", ":")):
            vals = [r["recruitment"].get(part) for r in recs]
            if not any(vals):
                continue
            for t in TYPE_NAMES:
                y = np.array([_num(v[m]["pulse_share"].get(t)) if v else np.nan for v in vals])
                ax.plot(gens, y, color=TYPE_COLORS[t], ls=ls, lw=1.2, label=f"{t} ({part})")
        ax.set_ylim(-0.03, 1.03)
        ax.set_title(f"{m}: share of pulses by fibre type (best individual)", fontsize=9)
        ax.set_xlabel("generation")
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.legend(fontsize=7, ncol=2)
    return axes


def plot_pulse_shares(records: Sequence[dict], path: Path) -> Path | None:
    """PNG of :func:`draw_pulse_shares`; None without recruitment records."""
    if not _recruitment_records(_records(records)):
        return None
    fig, axes = _file_axes((9.5, 3.4), 1, 2)
    draw_pulse_shares(records, ax=axes)
    return _save(fig, path)


def make_plots(trace: Any, run_log_records: Sequence[dict] | None, out_dir: str | os.PathLike,
               *, params: Any = None, burst_gap_s: float = 0.05) -> list[Path]:
    """Write every plot (module docstring) into ``out_dir``; returns the files written
    (pyplot-free figures: the matplotlib backend is not touched).
    ``trace`` may be None (only the fitness plot), ``run_log_records`` None or empty
    (no fitness plot)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    p = plot_fitness_terms(list(run_log_records or []), out / "fitness_terms.png")
    if p is not None:
        written.append(p)
    for fn, name in ((plot_recruitment_rho, "recruitment_rho.png"),
                     (plot_pulse_shares, "pulse_shares.png")):
        p = fn(list(run_log_records or []), out / name)
        if p is not None:
            written.append(p)
    if trace is not None:
        episodes = list(trace) if isinstance(trace, (list, tuple)) else [trace]
        episodes = [_trace(t) for t in episodes]
        episodes = [t if isinstance(t, dict) and "unit_types" in t and "time_s" in t
                    else episode_trace(t, params=params) for t in episodes]
        tr = episodes[0]
        written.append(plot_angle(episodes, out / "angle.png"))
        written.append(plot_forces(tr, out / "muscle_forces.png"))
        written.append(plot_raster(tr, out / "spike_raster.png"))
        written.append(plot_c0(tr, out / "c0.png"))
        written.append(plot_recruitment(tr, out / "recruitment.png", burst_gap_s))
    return written
