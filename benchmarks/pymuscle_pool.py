"""The graded pool against an independent Fuglevand-type pool: pymuscle (issue 21 section 4).

    python benchmarks/pymuscle_pool.py --pymuscle DIR [--units 120 40] [--out FIG.png]

``pymuscle`` (Ian Danforth, github.com/iandanforth/pymuscle, PyPI 0.1.2, "MIT + No Military
Use") implements Potvin & Fuglevand (2017, J Neurophysiol 117:1346), the fatigue extension
of Fuglevand, Winter & Patla (1993, J Neurophysiol 70:2470): recruitment thresholds
``RTE_i = exp(ln(RR) (i - 1) / (n - 1))`` of an excitation E, rates ``g (E - RTE_i) + minR``
capped at ``PFR_i`` (35 Hz for the first unit to 25 Hz for the last), twitch forces
``P_i = exp(ln(RP) (i - 1) / (n - 1))``, contraction times ``T_L P_i^(-ln RT / ln RP)``, and a
unit's steady force ``P_i * s(T_i r_i)``, the sigmoid of the normalised stimulus rate.  It is
never a dependency of neuroevo: install it in a separate environment and give its package
folder with ``--pymuscle`` (``pip install --no-deps --target DIR pymuscle``; it needs numpy
only), or have it importable.

Our pool (``plant.pool: graded``, muscle 1) has no excitation -> rate law of its own: its
motoneurons are LIF neurons driven by a network.  Two drives are compared, both with the
same excitation axis as pymuscle's (a fraction of the excitation at which the last unit
reaches its peak rate, pymuscle's ``max_excitation``):

- **rate drive**: every unit of our plant pulsed at pymuscle's rate for that excitation
  (pulse trains, one AP per plant step at most, each unit at its own fixed phase): the same
  thresholds and rates, so the force curves compare the muscles alone (Hill-type units
  against Fuglevand's twitch summation);
- **size-principle drive**: the reference controller's motoneurons
  (``neuroevo.analysis.baselines.size_principle_genes``, its biases and tau_m) under one
  common constant drive E [mV] (``genomes.run_network``, the kernels' LIF, with 0.5 mV of
  independent motoneuron noise, ISI CV 0.155), their rates (measured over the second half)
  pulsing the plant as desynchronised trains like the rate drive's: our pool's thresholds
  and rates.  Their own spikes are not used: identical noise-free-ish LIFs switched on
  together stay nearly in lockstep far above threshold, and the synchronous volleys make
  the plant's mean force jump from one level to the next (a property of this open-loop
  set-up, not of the pool).  Its maximal
  excitation is the drive at which the largest unit fires at pymuscle's last peak rate.

The limb rests on the ``levels`` task's support at 90 deg, pressed onto it by a constant
torque so that even every unit at full rate cannot lift it (isometric within the support's
indentation, printed); muscle 1's force is the mean over the last second of
``--seconds``, minus its passive force at zero drive, normalised by the value at full
excitation.  Prints the tables and one JSON line; ``--out`` writes the figure.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path[:] = [x for x in sys.path if Path(x or ".").resolve() != HERE]  # benchmarks/plant.py
sys.path.insert(0, str(HERE.parent))

#: pymuscle's defaults (Potvin & Fuglevand 2017), kept: RR, minR, PFR first/last, g, T_L
RR, MIN_R, PFR_FIRST, PFR_LAST, GAIN, T_L_MS = 50.0, 8.0, 35.0, 25.0, 1.0, 90.0
#: excitation fractions of the force curve, and those of the rate table
FRACTIONS = np.round(np.linspace(0.0, 1.0, 21), 3)
RATE_FRACTIONS = (0.1, 0.25, 0.5, 0.75, 1.0)
#: constant torque pressing the limb onto its support [N m]: with the weight (0.041 N m at 90 deg)
#: more than muscle 1's torque at the largest force measured here (0.27 F1_max, 0.042 N m)
PRESS_NM = 0.05
#: a stiffer support than the levels task's (5 N m/rad, 0.012 N m s/rad), so that the angle
#: stays within 10 mrad (20 N m/rad: omega dt = 1.55; damping at the plant's explicit limit 0.5)
SUPPORT = {"obstacle_stiffness_Nm_per_rad": 20.0, "obstacle_damping_Nms_per_rad": 0.04}
#: rates [Hz] of the single-unit force-rate table
UNIT_RATES = (8.0, 15.0, 25.0, 35.0, 50.0, 100.0)


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _import_pymuscle(path: str | None):
    if path:
        sys.path.append(str(Path(path).resolve()))   # appended: our numpy stays the one in use
    try:
        import pymuscle  # noqa: F401
        from pymuscle import PotvinFuglevand2017MotorNeuronPool as Pool
        from pymuscle import PotvinFuglevand2017MuscleFibers as Fibers
    except ImportError as e:
        raise SystemExit(f"--pymuscle: cannot import pymuscle ({e}); install it apart, e.g. "
                         f"pip install --no-deps --target DIR pymuscle, and pass DIR") from None
    return pymuscle.__version__, Pool, Fibers


def pymuscle_pool(Pool, Fibers, n: int, force_range: float, time_range: float):
    """pymuscle's pool and fibres for ``n`` units, RP = ``force_range``, RT = ``time_range``,
    fatigue off (steady state): ``(pool, fibers)``."""
    pool = Pool(n, max_recruitment_threshold=RR, firing_gain=GAIN, min_firing_rate=MIN_R,
                max_firing_rate_first_unit=PFR_FIRST, max_firing_rate_last_unit=PFR_LAST,
                apply_fatigue=False)
    fibers = Fibers(n, max_twitch_amplitude=force_range, max_contraction_time=T_L_MS,
                    contraction_time_range=time_range, max_recruitment_threshold=RR,
                    apply_fatigue=False)
    return pool, fibers


def pymuscle_rates(pool, e: float) -> np.ndarray:
    """``(n,)`` rates [Hz] at excitation ``e`` (its own units: thresholds 1 .. RR)."""
    return np.asarray(pool.step(np.full(pool.motor_unit_count, float(e)), 0.01), dtype=np.float64)


def pymuscle_force(pool, fibers, e: float) -> float:
    """Total steady force (pymuscle's arbitrary units: twitch forces 1 .. RP) at ``e``."""
    return float(fibers.step(pymuscle_rates(pool, e), 0.01))


def our_plant(units: int):
    """``(params, unit indices of muscle 1, the encoding's motoneuron params, F1_max [N])``:
    the levels experiment on a graded pool of ``units`` a muscle, its support on."""
    from neuroevo.config import load_experiment, resolve_encoding, resolve_plant
    from neuroevo.sim.evaluate import task_plant

    from plant import PlantParams

    cfg = load_experiment(HERE.parent / "experiments" / "levels.yaml",
                          {"plant.pool": "graded", "plant.pool_units": units})
    base = resolve_plant(cfg)
    params = task_plant(cfg.task, base)
    params = PlantParams.from_dict({**params.to_dict(), **SUPPORT})
    enc = resolve_encoding(cfg, base)
    m1 = np.flatnonzero(np.asarray(params.mu_muscle) == np.asarray(params.mu_muscle).min())
    return params, m1, enc, cfg.task.f1_max_n(params)


def size_principle_thresholds(enc, params, m1):
    """The reference controller's motoneurons of muscle 1: ``(bias (n,) [mV], tau_m [s],
    theta [mV], t_ref [s])``; unit i starts firing at a common drive ``E > theta - bias_i``."""
    from neuroevo.analysis.baselines import DEFAULT_KNOBS, size_principle_genes

    genes = size_principle_genes(enc, params)
    bias = genes[enc.slices["bias"]][enc.n_inter + m1]
    p = enc.params
    return bias, DEFAULT_KNOBS["tau_m_ms"] * 1e-3, float(p.theta_mv), float(p.t_ref_ms) * 1e-3


def lif_spikes(bias, tau_m, theta, t_ref, drives, n_steps, sigma_mv=0.5, substeps=10, dt_n=1e-3):
    """Spikes of unconnected LIF motoneurons (``genomes.run_network``, the kernels' neuron) under
    a constant common drive, with the independent motoneuron noise ``sigma_mv`` [mV] (0.5 mV at
    tau_m 20 ms: ISI CV 0.155, docs/controllers.md; without it identical noise-free neurons
    started together fire in lockstep and the plant sees synchronous volleys):
    ``(n_drives, n_steps, n)`` pulses (a spike in a plant step) and the rates over the second
    half ``(n_drives, n)`` [Hz]."""
    from genomes import build_network_arrays, run_network
    from genomes.mn_noise import make_mn_noise, noise_key

    n = bias.size
    n_pop = len(drives)
    b = bias[None, :] + np.asarray(drives, dtype=np.float64)[:, None]
    net = build_network_arrays(np.zeros((n_pop, 2, n)), np.ones((n_pop, 2, n), dtype=np.int32), b,
                               tau_m, theta, n_sens=1, n_cmd=1, n_inter=0, n_mu=n, tau_e=5e-3,
                               tau_i=10e-3, t_ref=t_ref, dt_n=dt_n, substeps=substeps, max_delay=1)
    nz = (make_mn_noise(net, np.zeros(n, dtype=np.int64), noise_key(0, 0), n_pop, mn_sigma_mv=sigma_mv)
          if sigma_mv > 0.0 else None)
    sp = run_network(net, np.zeros((n_pop, n_steps, net.n_in)), record_spikes=True, mn_noise=nz).spikes
    sp = sp[:, :, net.mn0:net.mn0 + n].reshape(n_pop, n_steps, substeps, n)
    per_step = sp.sum(axis=2)
    half = n_steps // 2
    rates = per_step[:, half:].sum(axis=1) / ((n_steps - half) * substeps * dt_n)
    return (per_step > 0).astype(np.uint8), rates


def rate_pulses(rates: np.ndarray, n_steps: int, dt: float) -> np.ndarray:
    """``(n_levels, n_steps, n)`` pulse trains at ``rates`` ``(n_levels, n)`` [Hz]: unit i pulses
    on step k when ``floor(r t + phi_i)`` steps up over it, ``phi_i = frac(i * golden)`` (fixed,
    desynchronised phases)."""
    n = rates.shape[1]
    phi = np.modf(np.arange(n) * 0.6180339887498949)[0]
    t = np.arange(n_steps + 1) * dt
    c = np.floor(rates[:, None, :] * t[None, :, None] + phi[None, None, :])
    return (np.diff(c, axis=1) > 0).astype(np.uint8)


def plant_force(params, m1, pulses_m1, seconds):
    """Muscle 1's mean force over the last second [N] for each level's pulses ``(L, steps, n)``,
    with muscle 2 silent, the limb on its support and pressed by :data:`PRESS_NM`; also the
    largest angle excursion from the support [rad]."""
    from plant import simulate_batch

    L, n_steps, _ = pulses_m1.shape
    pulses = np.zeros((L, n_steps, params.n_mu), dtype=np.uint8)
    pulses[:, :, m1] = pulses_m1
    th0 = float(params.obstacle_angle_rad)
    tr = simulate_batch(params, pulses, th0, 0.0, np.full(n_steps, PRESS_NM), record_units=False)
    last = int(round(1.0 / params.dt_s))
    f = tr.force[:, -last:, 0].mean(axis=1)
    return f, float(np.max(np.abs(tr.theta - th0)))


def _normalise(f):
    f = np.asarray(f, dtype=np.float64)
    return (f - f[0]) / (f[-1] - f[0])


def compare(n: int, Pool, Fibers, seconds: float) -> dict:
    params, m1, enc, f1max = our_plant(n)
    R, RT = float(params.pool_force_range), float(params.pool_time_range)
    pool, fibers = pymuscle_pool(Pool, Fibers, n, R, RT)
    dt = float(params.dt_s)
    n_steps = int(round(seconds / dt))
    # 1. sizes (twitch forces / nominal C0) and contraction times, normalised
    ours_c0 = np.asarray(params.mu_c0_gf)[m1]
    pm_p = np.asarray(fibers._peak_twitch_forces, dtype=np.float64)
    size_err = float(np.max(np.abs(ours_c0 / ours_c0[-1] - pm_p / pm_p[-1]) / (pm_p / pm_p[-1])))
    ours_tau = np.asarray(params.mu_tau_s)[m1]
    pm_t = np.asarray(fibers._contraction_times, dtype=np.float64)
    # 2. thresholds as fractions of the maximal excitation
    emax_pm = float(pool.max_excitation)
    rte_pm = np.asarray(pool._recruitment_thresholds, dtype=np.float64)
    bias, tau_m, theta, t_ref = size_principle_thresholds(enc, params, m1)
    thr_ours = theta - bias                                    # [mV of common drive]
    grid = np.arange(0.0, 80.0001, 0.25)
    _p, r_grid = lif_spikes(bias, tau_m, theta, t_ref, grid, n_steps)
    last = r_grid[:, -1]
    k = int(np.argmax(last >= PFR_LAST))
    if last[k] < PFR_LAST:
        raise SystemExit("the largest unit never reaches the peak rate on the drive grid")
    emax_ours = float(np.interp(PFR_LAST, [last[k - 1], last[k]], [grid[k - 1], grid[k]]))
    ranks = np.unique(np.round(np.linspace(0, n - 1, 5)).astype(int))
    # 3. rates and 4. force against excitation
    rates_pm = np.array([pymuscle_rates(pool, f * emax_pm) for f in FRACTIONS])
    force_pm = np.array([pymuscle_force(pool, fibers, f * emax_pm) for f in FRACTIONS])
    f_rate, exc_rate = plant_force(params, m1, rate_pulses(rates_pm, n_steps, dt), seconds)
    _pul, rates_lif = lif_spikes(bias, tau_m, theta, t_ref, FRACTIONS * emax_ours, n_steps)
    f_lif, exc_lif = plant_force(params, m1, rate_pulses(rates_lif, n_steps, dt), seconds)
    recruited = lambda r: (r > 0).sum(axis=1)                   # noqa: E731
    # 5. one unit alone at fixed rates: its force over its tetanic share of F1_max (ours) and
    # Fuglevand's normalised force s(T_i r / 1000) (pymuscle)
    share = f1max * ours_c0 / ours_c0.sum()
    single = np.zeros((len(ranks) * len(UNIT_RATES), n_steps, n))
    rr = np.zeros((single.shape[0], n))
    for a, i in enumerate(ranks):
        for b, hz in enumerate(UNIT_RATES):
            rr[a * len(UNIT_RATES) + b, i] = hz
    f_single, _exc = plant_force(params, m1, rate_pulses(rr, n_steps, dt), seconds)
    f_single = f_single - f_rate[0]
    unit_force = {"ours": [[float(f_single[a * len(UNIT_RATES) + b] / share[i]) for b in range(len(UNIT_RATES))]
                           for a, i in enumerate(ranks)],
                  "pymuscle": [[float(fibers._calc_normalized_forces(np.array([pm_t[i] * hz / 1000.0]))[0])
                                for hz in UNIT_RATES] for i in ranks]}
    out = {
        "units": n,
        "size_ladder_max_rel_diff": size_err,
        "size_range": {"ours": float(ours_c0[-1] / ours_c0[0]), "pymuscle": float(pm_p[-1] / pm_p[0])},
        "contraction_time_range": {"ours": float(ours_tau.max() / ours_tau.min()),
                                   "pymuscle": float(pm_t.max() / pm_t.min())},
        "contraction_time_ms": {"ours": [float(ours_tau[i] * 1e3) for i in ranks],
                                "pymuscle": [float(pm_t[i]) for i in ranks]},
        "ranks": [int(i) for i in ranks],
        "threshold_fraction": {"ours": [float(thr_ours[i] / emax_ours) for i in ranks],
                               "pymuscle": [float(rte_pm[i] / emax_pm) for i in ranks]},
        "recruitment_range": {"ours": float(thr_ours[-1] / thr_ours[0]), "pymuscle": float(rte_pm[-1] / rte_pm[0])},
        "max_excitation": {"ours_mV": emax_ours, "pymuscle": emax_pm},
        "fractions": FRACTIONS.tolist(),
        "recruited": {"ours": recruited(rates_lif).tolist(), "pymuscle": recruited(rates_pm).tolist()},
        "rates_hz": {f"{f:g}": {"ours": [float(rates_lif[list(FRACTIONS).index(f), i]) for i in ranks],
                                "pymuscle": [float(rates_pm[list(FRACTIONS).index(f), i]) for i in ranks]}
                     for f in RATE_FRACTIONS},
        "force_norm": {"pymuscle": _normalise(force_pm).tolist(),
                       "ours_rate_drive": _normalise(f_rate).tolist(),
                       "ours_size_principle": _normalise(f_lif).tolist()},
        "force_at_max_over_F1max": {"ours_rate_drive": float((f_rate[-1] - f_rate[0]) / f1max),
                                    "ours_size_principle": float((f_lif[-1] - f_lif[0]) / f1max)},
        "force_at_max_over_sum_P_pymuscle": float(force_pm[-1] / pm_p.sum()),
        "unit_rates_hz": list(UNIT_RATES),
        "unit_force_over_tetanic": unit_force,
        "passive_N": float(f_rate[0]),
        "max_angle_excursion_rad": max(exc_rate, exc_lif),
        "seconds": seconds,
        "_plot": {"c0": (ours_c0 / ours_c0[-1]).tolist(), "p": (pm_p / pm_p[-1]).tolist(),
                  "thr_ours": (thr_ours / emax_ours).tolist(), "thr_pm": (rte_pm / emax_pm).tolist()},
    }
    out["force_curve_max_abs_diff"] = {
        k: float(np.max(np.abs(np.asarray(out["force_norm"][k]) - np.asarray(out["force_norm"]["pymuscle"]))))
        for k in ("ours_rate_drive", "ours_size_principle")}
    return out


def _table(r: dict) -> str:
    n, ranks = r["units"], r["ranks"]
    lines = [f"== {n} units a muscle (muscle 1) ==",
             f"sizes: ours / pymuscle ladders normalised to the largest differ by at most "
             f"{r['size_ladder_max_rel_diff']:.2e} (relative); ranges {r['size_range']['ours']:.4g} / "
             f"{r['size_range']['pymuscle']:.4g}",
             f"contraction times [ms] at ranks {ranks}: ours {['%.1f' % x for x in r['contraction_time_ms']['ours']]}"
             f", pymuscle {['%.1f' % x for x in r['contraction_time_ms']['pymuscle']]}; ranges "
             f"{r['contraction_time_range']['ours']:.2f} / {r['contraction_time_range']['pymuscle']:.2f}",
             f"max excitation: ours {r['max_excitation']['ours_mV']:.2f} mV of common drive, pymuscle "
             f"{r['max_excitation']['pymuscle']:.1f}",
             f"{'rank':>6} {'thr/Emax ours':>14} {'pymuscle':>9}"]
    for j, i in enumerate(ranks):
        lines.append(f"{i:6d} {r['threshold_fraction']['ours'][j]:14.3f} {r['threshold_fraction']['pymuscle'][j]:9.3f}")
    lines.append(f"recruitment range (last / first threshold): ours {r['recruitment_range']['ours']:.2f}, "
                 f"pymuscle {r['recruitment_range']['pymuscle']:.2f}")
    lines.append(f"{'E/Emax':>6} {'units on: ours':>14} {'pymuscle':>9}   rates [Hz] at ranks {ranks}: ours | pymuscle")
    for f, rr in r["rates_hz"].items():
        j = r["fractions"].index(float(f))
        lines.append(f"{float(f):6.2f} {r['recruited']['ours'][j]:14d} {r['recruited']['pymuscle'][j]:9d}   "
                     f"{' '.join('%5.1f' % x for x in rr['ours'])} | {' '.join('%5.1f' % x for x in rr['pymuscle'])}")
    lines.append(f"{'E/Emax':>6} {'F/Fmax pymuscle':>16} {'ours rate drive':>16} {'ours size-principle':>20}")
    for j, f in enumerate(r["fractions"]):
        if j % 2 == 0:
            lines.append(f"{f:6.2f} {r['force_norm']['pymuscle'][j]:16.3f} {r['force_norm']['ours_rate_drive'][j]:16.3f} "
                         f"{r['force_norm']['ours_size_principle'][j]:20.3f}")
    lines.append(f"force curves, max |ours - pymuscle|: rate drive {r['force_curve_max_abs_diff']['ours_rate_drive']:.3f}, "
                 f"size-principle {r['force_curve_max_abs_diff']['ours_size_principle']:.3f}; at full excitation "
                 f"ours is {r['force_at_max_over_F1max']['ours_rate_drive']:.3f} (rate drive) / "
                 f"{r['force_at_max_over_F1max']['ours_size_principle']:.3f} (size-principle) of F1_max "
                 f"(every unit tetanised), pymuscle {r['force_at_max_over_sum_P_pymuscle']:.3f} of the sum "
                 f"of its twitch forces (every unit saturated); "
                 f"passive {r['passive_N']:.4f} N; angle within {r['max_angle_excursion_rad'] * 1e3:.1f} mrad of the support")
    lines.append(f"one unit alone, force / its tetanic force at rates {r['unit_rates_hz']} Hz: ours | pymuscle")
    for j, i in enumerate(ranks):
        lines.append(f"  rank {i:3d}: {' '.join('%.3f' % x for x in r['unit_force_over_tetanic']['ours'][j])} | "
                     f"{' '.join('%.3f' % x for x in r['unit_force_over_tetanic']['pymuscle'][j])}")
    return "\n".join(lines)


def _figure(results: list[dict], path: str) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(16, 3.6 * len(results)))
    axes = fig.subplots(len(results), 4, squeeze=False)
    for row, r in zip(axes, results):
        n, pl = r["units"], r["_plot"]
        x = np.asarray(r["fractions"])
        a = row[0]
        a.semilogy(np.arange(n), pl["c0"], "o", ms=3, label="ours (nominal C0)")
        a.semilogy(np.arange(n), pl["p"], "-", label="pymuscle (twitch P_i)")
        a.set_xlabel("unit rank"), a.set_ylabel("size / largest"), a.set_title(f"{n} units: sizes")
        a.legend(fontsize=8)
        a = row[1]
        a.plot(np.arange(n), pl["thr_ours"], "o", ms=3, label="ours (size-principle LIF)")
        a.plot(np.arange(n), pl["thr_pm"], "s", ms=3, label="pymuscle RTE / E_max")
        a.set_xlabel("unit rank"), a.set_ylabel("threshold / max excitation"), a.set_title("thresholds")
        a.legend(fontsize=8)
        a = row[2]
        a.plot(x, r["force_norm"]["pymuscle"], "k-", label="pymuscle (twitch summation)")
        a.plot(x, r["force_norm"]["ours_rate_drive"], "o-", ms=3, label="ours, pymuscle's rates")
        a.plot(x, r["force_norm"]["ours_size_principle"], "s-", ms=3, label="ours, size-principle LIF")
        a.set_xlabel("excitation / max"), a.set_ylabel("force / force at max"), a.set_title("pool force")
        a.legend(fontsize=8)
        a = row[3]
        hz = r["unit_rates_hz"]
        for j, i in enumerate(r["ranks"]):
            ln, = a.plot(hz, r["unit_force_over_tetanic"]["ours"][j], "o-", ms=3, label=f"ours, rank {i}")
            a.plot(hz, r["unit_force_over_tetanic"]["pymuscle"][j], "--", color=ln.get_color())
        a.set_xscale("log"), a.set_xlabel("rate [Hz]"), a.set_ylabel("unit force / tetanic")
        a.set_title("one unit: ours (solid), pymuscle (dashed)")
        a.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pymuscle", default=None, help="folder holding the pymuscle package")
    ap.add_argument("--units", type=int, nargs="+", default=[120, 40])
    ap.add_argument("--seconds", type=float, default=2.0, help="simulated time per level [s]")
    ap.add_argument("--out", default=None, help="figure path (.png)")
    args = ap.parse_args(argv)
    if not args.seconds >= 1.5:
        raise SystemExit("--seconds: expected >= 1.5 (the force is the last second's mean)")
    version, Pool, Fibers = _import_pymuscle(args.pymuscle)
    results = [compare(n, Pool, Fibers, args.seconds) for n in args.units]
    for r in results:
        print(_table(r))
        print()
    if args.out:
        _figure(results, args.out)
        print(f"figure: {args.out}")
    for r in results:
        r.pop("_plot")
    print(json.dumps({"pymuscle_version": version, "cpu": _cpu_model(), "results": results}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
