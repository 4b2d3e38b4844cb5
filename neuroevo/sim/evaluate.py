"""``neuroevo.sim.evaluate``: score a population of genomes on a task, in one kernel call.

::

    import numpy as np, genomes, neuroevo
    from plant import PlantParams
    from neuroevo.sim.tasks import HoldTask

    enc = genomes.make_encoding("direct")
    genes = enc.random_genomes(np.random.default_rng(0), 8)      # (8, enc.n_genes)
    m = neuroevo.evaluate(genes, enc, HoldTask(episodes=2, duration_s=2.0), PlantParams(),
                          seed=1, generation=0)
    m.error_rms            # (8, 2) [rad]

The episodes come from ``task.make_episodes(seed, generation, plant_params.dt_s,
plant=params)`` (the same for every individual; ``params`` is the plant they run
on, which loads given as a fraction of the limb's strength need); the task's plant
overrides (withdraw: the obstacle) are applied first, with
``PlantParams.from_dict({**p.to_dict(), **overrides})``.
Genomes are decoded by ``encoding.decode`` and run by the fused kernel of
:mod:`neuroevo.sim.closed_loop`, whose docstring defines every metric.

Determinism: the only per-individual random stream is the optional encoder
noise (``noise_sigma``), keyed by ``(seed, generation, index_offset + row,
episode)`` (:func:`genomes.encoders.draw_encoder_noise`); so a population
split into batches, each evaluated with its ``index_offset``, gives the same
bits as one call, on any thread count.  The motoneuron noise of the encoding's
``mn_noise_sigma_mV`` / ``common_noise_sigma_mV`` (:mod:`genomes.mn_noise`) is keyed by
``(seed, generation)`` only and evaluated in the kernel from (episode, sub-step,
motoneuron): every individual of a generation meets the same noise on an episode.
"""

from __future__ import annotations

import contextlib
import os
from dataclasses import dataclass, field
from typing import Any, Iterator, Sequence

import numpy as np

from neuroevo.errors import UserError
from neuroevo.sim.tasks import Episodes, TaskBase, make_task

__all__ = ["Metrics", "evaluate", "numba_threads", "METRIC_FIELDS", "KERNELS", "kernel_function"]

#: The arrays of :class:`Metrics`, in order (all with leading axes ``(n_pop, n_episodes)``).
METRIC_FIELDS = ("error_rms", "overshoot", "spikes_per_mu", "desens", "pain", "effort",
                 "contact", "withdrawal", "limit", "force_cv", "effort_energy",
                 "effort_metabolic", "diverged")


@dataclass(frozen=True, eq=False)
class Metrics:
    """Per individual and episode scores of one evaluation (see :mod:`neuroevo.sim.closed_loop`).

    - ``error_rms``: ``(n_pop, n_ep)`` float64, angle-error RMS after the settling window [rad].
    - ``overshoot``: ``(n_pop, n_ep)`` float64 [rad].
    - ``spikes_per_mu``: ``(n_pop, n_ep, n_mu)`` int64 motoneuron spikes per unit.
    - ``desens``: ``(n_pop, n_ep)`` float64, mean of 1 - C0/C0_nominal over units and steps [-].
    - ``pain``: ``(n_pop, n_ep)`` float64, mean nociceptor drive / rate_max (clipped at 1) [-].
    - ``effort``: ``(n_pop, n_ep)`` float64, mean pulses per unit-step [-].
    - ``contact``: ``(n_pop, n_ep)`` float64, time in obstacle contact [s].
    - ``withdrawal``: ``(n_pop, n_ep)`` float64, mean distance from the obstacle after
      first contact, positive on its free side [rad].
    - ``limit``: ``(n_pop, n_ep)`` float64, fraction of steps on the hard range limit [-].
    - ``force_cv``: ``(n_pop, n_ep)`` float64, steadiness: ``(sd_1 + sd_2) / (mean_1 + mean_2)``
      of the two muscle forces after the settling window (Senn et al. 1997) [-].
    - ``effort_energy``: ``(n_pop, n_ep)`` float64, pulses weighted by their unit's nominal C0,
      ``sum p C0_nom / (n_steps sum C0_nom)`` [-] (1: every unit pulsing every step).
    - ``effort_metabolic``: ``(n_pop, n_ep)`` float64, pulses weighted by their unit's
      metabolic cost C0_nom x its type's heat rate (``PMU_COST``),
      ``sum p w / (n_steps sum w)`` [-] (1: every unit pulsing every step).
    - ``diverged``: ``(n_pop, n_ep)`` bool; such episodes carry the worst scores.
    - ``trace``: ``None`` or ``{row: {name: array}}`` for the rows asked for with
      ``trace_individuals`` (keys: :func:`trace_dict`).

    ``as_dict()`` gives the arrays (no trace); ``from_dict`` inverts it; ``equal(other)``
    compares every array bit for bit (``==`` is identity: arrays have no single truth value).
    """

    error_rms: np.ndarray
    overshoot: np.ndarray
    spikes_per_mu: np.ndarray
    desens: np.ndarray
    pain: np.ndarray
    effort: np.ndarray
    contact: np.ndarray
    withdrawal: np.ndarray
    limit: np.ndarray
    force_cv: np.ndarray
    effort_energy: np.ndarray
    effort_metabolic: np.ndarray
    diverged: np.ndarray
    trace: dict | None = field(default=None, compare=False)

    @property
    def n_pop(self) -> int:
        return int(self.error_rms.shape[0])

    @property
    def n_episodes(self) -> int:
        return int(self.error_rms.shape[1])

    def as_dict(self) -> dict[str, np.ndarray]:
        """The named metric arrays (leading axis: individuals), without the trace."""
        return {f: getattr(self, f) for f in METRIC_FIELDS}

    @classmethod
    def from_dict(cls, d: dict[str, np.ndarray]) -> "Metrics":
        """Inverse of :meth:`as_dict` (e.g. after batches were concatenated)."""
        missing = [f for f in METRIC_FIELDS if f not in d]
        if missing:
            raise ValueError(f"metrics dict lacks {missing}")
        return cls(**{f: np.asarray(d[f]) for f in METRIC_FIELDS})

    def equal(self, other: "Metrics") -> bool:
        """Bit-for-bit equality of every metric array (trace not compared)."""
        return all(np.array_equal(getattr(self, f), getattr(other, f)) for f in METRIC_FIELDS)


@contextlib.contextmanager
def numba_threads(n: int | None) -> Iterator[None]:
    """Run the block with ``numba.set_num_threads(n)``; restore the previous count after.

    ``None`` leaves the thread count alone.  ``n`` must lie in
    ``1..numba.config.NUMBA_NUM_THREADS``.
    """
    if n is None:
        yield
        return
    import numba

    top = int(numba.config.NUMBA_NUM_THREADS)
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 1 <= int(n) <= top:
        raise UserError(f"threads: expected an integer in 1..{top}, got {n!r}")
    prev = numba.get_num_threads()
    numba.set_num_threads(int(n))
    try:
        yield
    finally:
        numba.set_num_threads(prev)


def task_plant(task: TaskBase, plant_params):
    """``plant_params`` with ``task``'s plant overrides applied (the same object if none)."""
    ov = task.plant_overrides()
    if not ov:
        return plant_params
    return type(plant_params).from_dict({**plant_params.to_dict(), **ov})


def _noise(seed, generation, rows_global, n_ep, n_steps, n_in, sigma):
    """Pre-drawn encoder noise ``(len(rows_global) * n_ep, n_steps, n_in)``, or None for sigma 0."""
    if sigma == 0.0:
        return None
    from genomes.encoders import draw_encoder_noise

    out = np.empty((len(rows_global) * n_ep, n_steps, n_in))
    for r, gi in enumerate(rows_global):
        for e in range(n_ep):
            out[r * n_ep + e] = draw_encoder_noise(seed, generation, int(gi), e, n_steps, n_in, sigma)
    return out


def mn_noise_for(encoding, net, plant_params, seed: int, generation: int, n_ep: int):
    """The kernels' ``genomes.mn_noise.MnNoise`` of ``encoding``'s noise parameters for
    ``net`` (``n_pop`` networks) on ``n_ep`` episodes, or None when the encoding has none."""
    p = getattr(encoding, "params", None)
    if p is None or not getattr(p, "has_mn_noise", False):
        return None
    from genomes.mn_noise import make_mn_noise, noise_key

    return make_mn_noise(net, plant_params.mu_muscle, noise_key(seed, generation), net.n_pop * n_ep,
                         mn_sigma_mv=p.mn_noise_sigma_mV, common_sigma_mv=p.common_noise_sigma_mV,
                         band_hz=p.common_noise_band_hz)


def trace_dict(trace_rows: np.ndarray, n_mu: int, n_sens: int, n_in: int, dt: float,
               individual: int) -> dict[str, Any]:
    """Named per-step arrays of one individual from its kernel trace rows ``(n_ep, n_steps, n_cols)``.

    Keys (leading axes ``(n_ep, n_steps)``): ``theta``, ``omega``, ``target`` [rad, rad/s],
    ``contact_force`` [N], ``ext_torque`` [N m], ``limit`` [0/1]; ``length``, ``velocity``,
    ``force`` ``(.., 2)`` [m, m/s, N]; ``q_c``, ``c0``, ``t_sec`` ``(.., n_mu)`` [gf];
    ``pulses`` ``(.., n_mu)`` uint8; ``mn_spikes`` ``(.., n_mu)`` int64 per step;
    ``sensory_spikes`` ``(.., n_sens)``, ``command_spikes`` ``(.., n_cmd)`` int64 per step;
    ``afferents`` ``(.., N_SENS)`` [Hz].  Also ``dt_s``, ``time_s`` ``(n_steps,)`` (end
    of each step [s]) and ``individual`` (global index).
    """
    from neuroevo.sim.closed_loop import TRACE_SCALARS, trace_columns

    cols = trace_columns(n_mu, n_in)
    out: dict[str, Any] = {}
    for name, sl in cols.items():
        a = trace_rows[:, :, sl]
        if name in TRACE_SCALARS:
            a = a[:, :, 0]
        out[name] = np.ascontiguousarray(a)
    out["limit"] = out["limit"].astype(np.uint8)
    out["pulses"] = out["pulses"].astype(np.uint8)
    out["mn_spikes"] = out["mn_spikes"].astype(np.int64)
    ins = out.pop("in_spikes").astype(np.int64)
    out["sensory_spikes"] = np.ascontiguousarray(ins[:, :, :n_sens])
    out["command_spikes"] = np.ascontiguousarray(ins[:, :, n_sens:])
    n_steps = trace_rows.shape[1]
    out["dt_s"] = float(dt)
    out["time_s"] = np.arange(1, n_steps + 1) * float(dt)
    out["individual"] = int(individual)
    return out


#: The closed-loop kernels :func:`evaluate` can run; both give the same bits.  ``lockstep``
#: (the default): :mod:`neuroevo.sim.lockstep`, blocks of pairs stepped together; ``pair``:
#: :mod:`neuroevo.sim.closed_loop`, one pair at a time (the reference; benchmarks time both).
KERNELS = ("lockstep", "pair")


def kernel_function(name: str | None = None):
    """The ``run_closed_loop``-compatible function of kernel ``name`` (one of :data:`KERNELS`);
    None: the environment variable ``NEUROEVO_KERNEL`` if set, else ``"lockstep"``."""
    if name is None:
        name = os.environ.get("NEUROEVO_KERNEL", "lockstep")
    if name == "lockstep":
        from neuroevo.sim.lockstep import run_lockstep

        return run_lockstep
    if name == "pair":
        from neuroevo.sim.closed_loop import run_closed_loop

        return run_closed_loop
    raise UserError(f"kernel: expected one of {', '.join(KERNELS)}, got {name!r}")


def evaluate(genomes, encoding, task, plant_params, seed: int, generation: int, *,
             index_offset: int = 0, trace_individuals: Sequence[int] | None = None,
             threads: int | None = None, noise_sigma: float | None = None,
             kernel: str | None = None) -> Metrics:
    """Score ``genomes`` ``(n_pop, n_genes)`` float64 on ``task``'s episodes of ``generation``.

    Parameters
    ----------
    genomes : ``(n_pop, n_genes)`` gene vectors (``(n_genes,)`` is one individual).
    encoding : an encoding object (``genomes.make_encoding``): ``n_genes``, ``decode``.
    task : a task model (:mod:`neuroevo.sim.tasks`) or its dict.
    plant_params : ``plant.PlantParams``.
    seed, generation : keys of every random stream (episodes, encoder noise).
    index_offset : global index of row 0 (for batches of a split population).
    trace_individuals : rows (local, ``0..n_pop-1``) whose per-step trace to return in
        ``Metrics.trace`` (re-run with recording on; the metrics are bit-identical).
    threads : numba threads for this call (restored after); None: leave as is.
    noise_sigma : relative encoder-rate noise s.d. (0: deterministic encoders);
        None (the default) takes the task's ``encoder_noise_sigma``.
    kernel : ``"lockstep"`` or ``"pair"`` (:data:`KERNELS`), the same bits; None (the
        default): the environment variable ``NEUROEVO_KERNEL`` if set (how ``neuroevo bench
        --kernel`` times whole runs with either), else ``"lockstep"``.

    Returns
    -------
    :class:`Metrics` with arrays ``(n_pop, n_episodes)`` (``spikes_per_mu``: ``(.., n_mu)``).
    Bad input raises :class:`neuroevo.errors.UserError`; diverging controllers never raise.
    """
    run_closed_loop = kernel_function(kernel)
    task = make_task(task)
    if noise_sigma is None:
        noise_sigma = task.encoder_noise_sigma
    g = np.asarray(genomes, dtype=np.float64)
    if g.ndim == 1:
        g = g[None, :]
    n_genes = int(getattr(encoding, "n_genes"))
    if g.ndim != 2 or g.shape[1] != n_genes:
        raise UserError(f"genomes: shape {np.shape(genomes)}, expected (n_pop, {n_genes}) for "
                        f"encoding {getattr(encoding, 'name', type(encoding).__name__)!r}")
    if not np.all(np.isfinite(g)):
        rows = np.nonzero(~np.isfinite(g).all(axis=1))[0]
        raise UserError(f"genomes: rows {rows[:5].tolist()} contain NaN or inf genes")
    if not (isinstance(index_offset, (int, np.integer)) and index_offset >= 0):
        raise UserError(f"index_offset: expected an integer >= 0, got {index_offset!r}")
    if not (np.isfinite(noise_sigma) and noise_sigma >= 0.0):
        raise UserError(f"noise_sigma: expected a finite value >= 0, got {noise_sigma!r}")
    n_pop = g.shape[0]
    params = task_plant(task, plant_params)
    ep: Episodes = task.make_episodes(seed, generation, float(params.dt_s), plant=params)
    pa = params.kernel_arrays()
    pj, pmu, pm = pa.pj, pa.pmu, pa.pm
    check = getattr(encoding, "check_plant", None)
    if callable(check):
        check(params)
    net = encoding.decode(g)
    if net.n_mu != pmu.shape[1]:
        raise UserError(f"encoding: n_mu = {net.n_mu} motoneurons, but the plant has "
                        f"{pmu.shape[1]} motor units")
    rows_global = index_offset + np.arange(n_pop)
    noise = _noise(seed, generation, rows_global, ep.n_episodes, ep.n_steps, net.n_in, float(noise_sigma))
    mn_noise = mn_noise_for(encoding, net, params, seed, generation, ep.n_episodes)
    with numba_threads(threads):
        scal, spk, div, _ = run_closed_loop(net, pj, pmu, pm, ep.theta0, ep.omega0, ep.target,
                                            ep.ext_torque, ep.settle_steps, noise,
                                            force_ref=ep.force_ref, force_norm=ep.force_norm,
                                            mn_noise=mn_noise)
        trace = None
        if trace_individuals is not None:
            sel = np.asarray(list(trace_individuals), dtype=np.int64)
            if sel.size and (sel.min() < 0 or sel.max() >= n_pop):
                raise UserError(f"trace_individuals: rows must lie in 0..{n_pop - 1}, got {sel.tolist()}")
            trace = {}
            if sel.size:
                sub_noise = None
                if noise is not None:
                    idx = (sel[:, None] * ep.n_episodes + np.arange(ep.n_episodes)).ravel()
                    sub_noise = noise[idx]
                sub_net = net.select(sel)
                s_scal, s_spk, s_div, tr = run_closed_loop(
                    sub_net, pj, pmu, pm, ep.theta0, ep.omega0, ep.target, ep.ext_torque,
                    ep.settle_steps, sub_noise, record=True, force_ref=ep.force_ref,
                    force_norm=ep.force_norm,
                    mn_noise=mn_noise_for(encoding, sub_net, params, seed, generation, ep.n_episodes))
                for r, row in enumerate(sel.tolist()):
                    same = (all(np.array_equal(s_scal[k][r], scal[k][row]) for k in scal)
                            and np.array_equal(s_spk[r], spk[row]) and np.array_equal(s_div[r], div[row]))
                    if not same:  # pragma: no cover - would be a kernel bug
                        raise RuntimeError(f"traced re-run of row {row} differs from the batch run")
                    rows = tr[r * ep.n_episodes:(r + 1) * ep.n_episodes]
                    trace[row] = trace_dict(rows, pmu.shape[1], net.n_sens, net.n_in, ep.dt,
                                            int(rows_global[row]))
    return Metrics(spikes_per_mu=spk, diverged=div, trace=trace, **scal)


#: the public name of the pre-drawn encoder noise (``runs.recruitment_log`` draws the same)
encoder_noise = _noise
