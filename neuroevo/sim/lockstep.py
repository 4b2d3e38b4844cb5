"""The lockstep closed-loop kernel (issue 12): blocks of pairs stepped together, same bits, less time.

It computes exactly what :mod:`neuroevo.sim.closed_loop` computes (the per-pair
kernel, kept as the reference): every metric, spike count, divergence flag and
trace column is bit-identical, for every encoding option and task (tested), and
:func:`run_lockstep` takes the same arguments as ``run_closed_loop``.

Layout.  The (individual, episode) pairs ``q = individual * n_ep + episode``
are cut into blocks of :data:`BLOCK` consecutive pairs; a pool of Python threads runs
ranges of whole blocks, each block one call of the compiled ``nogil`` kernel
:func:`_run_block` (see "Threads" below), and a block steps its lanes (pairs) together:

- **Network sub-steps run over the whole block at once.**  The per-pair state
  rows of a block are contiguous (``v[q0:q0 + B]`` is ``(B, n_post)``), and so
  are the LIF factors, repeated per pair (:class:`LaneParams`); the encoder
  and LIF updates are single branch-free loops over ``B * n_in`` and
  ``B * n_post`` elements that LLVM vectorises.  Each element gets exactly the
  operations of :func:`genomes.encoders.encoder_step` /
  :func:`genomes.neurons.lif_step`, in their order: the branches became
  selects, and the membrane update of a refractory neuron is computed and
  thrown away.  (numba emits no fast-math and LLVM contracts nothing into
  FMAs without it: the generated code has no ``vfmadd``; checked.)  One loop
  per block instead of one per pair is the point: the runtime aliasing checks
  and loop set-up LLVM emits for every vectorised loop (a few dozen pointer
  comparisons for the dozen arrays of the LIF loop) are paid once per block.
- **The delay rings are slot-major**, ``(ring_len, n_pairs, n_post)``: the
  sub-step's slot of a whole block is one contiguous ``(B, n_post)`` row for
  the LIF loop to read and clear, and one pair's slot row is contiguous for
  delivery.
- **Spike delivery is event-driven, per lane** (about 1.5 presynaptic spikes
  per pair and sub-step in a random network).  A spike whose synapses share
  one delay (every synapse of the default encoding; any presynaptic neuron
  when delays are not evolved) adds a whole precomputed row to one ring slot,
  ``ring_e[s] += w_exc[j]``, ``ring_i[s] += w_inh[j]``, with
  ``w_exc = w if w > 0 else +0.0`` and ``w_inh = w if w < 0 (or NaN) else -0.0``.
  Adding ``+0.0`` to an excitatory cell (which only ever holds +0.0 or sums of
  positive weights, never -0.0) and ``-0.0`` to any double leaves it unchanged
  to the bit, so every cell receives the same non-zero additions in the same
  order (presynaptic index ascending) as the per-pair kernel's branchy loop.
  A presynaptic neuron with mixed delays takes that loop, unchanged.  The
  spiking neurons are listed by a branch-free scan.
- **The plant and the metrics stay per lane**: :func:`plant.step.plant_step`
  unchanged (its unit loop is already SIMD across units; its fixed part calls
  libm's sin, cos, expm1 and sqrt, whose bits a vector version would not
  reproduce), then the per-pair kernel's metric updates, in its order.
- **Per-lane masks**: a lane that diverges stops (its outputs are final, as in
  the per-pair kernel), and its network is parked at rest with zero input so
  that it costs little and spikes never; the block ends when every lane has.
  All lanes of a block share ``n_steps``.

The block-wide network loops (encoders, LIF neurons, delivery) are in
:mod:`neuroevo.sim.block_network`, the per-lane parts of a step in
:mod:`neuroevo.sim.lane_step`; this module holds the block kernel and its driver.

Nothing couples lanes, so results do not depend on :data:`BLOCK`, the thread
count or the batch split (tested with several block sizes).

Arguments travel as typed bundles (NamedTuples): :class:`plant.PlantArrays`,
:class:`genomes.NetworkArrays`, and :class:`LaneParams`, :class:`EpisodeArrays`,
:class:`PairState`, :class:`KernelOutputs` (defined, with their builders, in
:mod:`neuroevo.sim.lanes`).

Threads.  :func:`_run_block` is the kernel's one compiled entry (``plant.jit.law_nogil``),
a range of whole blocks a call: :func:`run_lockstep` calls it on
:data:`TASKS_PER_THREAD` ranges per thread from a ``concurrent.futures`` pool of
``numba.get_num_threads()`` threads (the count ``neuroevo.evaluate(threads=...)`` and
the config set, which the ``prange`` of a ``parallel=True`` wrapper used before), or on
all pairs in the calling thread (``parallel=False``, or one thread); :class:`TraceChunks`
calls it on one pair and a step range.  It replaced that ``prange`` wrapper over the
blocks: numba links a callee's code into its caller and optimises and compiles it again
there, and the parfor lowering adds its own work, so the wrapper cost as much to compile
as the block kernel itself, about half of a fresh cache's first evaluation
(benchmarks/README.md, "Cold start").  A call from Python costs about 13 us (typing
the bundles), a few calls a generation.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor

import numba
import numpy as np

from plant.jit import law_inline, law_nogil  # first: the numba cache folder keyed by the code version
from genomes.mn_noise import noise_bias, noise_start
from genomes.network import NetworkArrays, alloc_state
from neuroevo.sim.closed_loop import (
    METRIC_NAMES, N_METRICS, _check_mn_noise, force_ref_array, trace_columns,
)
from neuroevo.sim.block_network import _deliver, _encoders, _lif
from neuroevo.sim.lane_step import _lane_after_net, _lane_before_net, _lane_outputs, _park
from neuroevo.sim.lanes import (  # the bundles, their builders and the column indices
    EpisodeArrays, KernelOutputs, LaneParams, PairState, command_table, lane_params, _TRACE_NAMES,
    NF, NI, F_C0_TOTAL, F_COST_TOTAL, I_ALIVE, I_K, TC_MN_SPIKES, TC_IN_SPIKES,
)
from plant.layout import N_SENS, NJS, NMO, NMS, PJ_DT, PMU_C0_NOM, PMU_COST
from plant.params import PlantArrays
from plant.step import plant_init

__all__ = ["BLOCK", "LaneParams", "EpisodeArrays", "PairState", "KernelOutputs", "lane_params",
           "command_table", "run_lockstep", "TraceChunks"]

#: Pairs per lockstep block.  The default network has 32 LIF neurons, so a block's LIF
#: loop is 8 x 32 = 256 doubles: 32 AVX-512 registers of 8 doubles (LLVM emits 4-wide
#: vectors here, interleaved 2), long enough that the per-loop set-up and aliasing checks
#: cost little.  Measured (CPU us a pair-step, random genomes, serial, 2026-12-15):
#: block 1: 2.49, 2: 1.44, 4: 1.33, 8: 1.33, 16: 1.34, 32: 1.35; larger blocks gain
#: nothing and leave the ragged last block of a small batch idler.
BLOCK = 8

# ---------------------------------------------------------------- one block

@law_inline
def _start_block(q0, q1, plant, ep, st, n_ep, v_reset, L, phase, v, i_e, i_i, refr, spk_in,
                 spk_post):
    """Pairs ``q0 .. q1 - 1`` at the start of their episodes: plant, accumulators, and the
    network at rest (``genomes.network.network_reset``, block-wide, on the block's flat views)."""
    pj, pmu, pm = plant.pj, plant.pmu, plant.pm
    n_mu = pmu.shape[1]
    for q in range(q0, q1):
        e = q % n_ep
        plant_init(pj, pmu, pm, ep.theta0[e], ep.omega0[e], st.js[q], st.ms[q], st.mo[q], st.sens[q])
        st.facc[q][:] = 0.0
        st.iacc[q][:] = 0
        st.iacc[q, I_ALIVE] = 1
        st.iacc[q, I_K] = q // n_ep
        c0_total = 0.0
        for u in range(n_mu):
            c0_total += pmu[PMU_C0_NOM, u]
        st.facc[q, F_C0_TOTAL] = c0_total
        cost_total = 0.0
        for u in range(n_mu):
            cost_total += pmu[PMU_COST, u]
        st.facc[q, F_COST_TOTAL] = cost_total
    phase[:] = 0.0
    v[:] = v_reset
    i_e[:] = 0.0
    i_i[:] = 0.0
    refr[:] = 0
    spk_in[:] = 0
    spk_post[:] = 0
    st.count[q0:q1] = 0
    for s in range(L):
        st.ring_e[s, q0:q1] = 0.0
        st.ring_i[s, q0:q1] = 0.0


@law_nogil
def _run_block(qa, qb, block, s0, s1, plant, net, lp, ep, st, out, nz):
    """Simulate pairs ``qa .. qb - 1`` over steps ``s0 .. s1 - 1`` of their episodes, in
    blocks of ``block`` consecutive pairs (the last one shorter), one block after the
    other; the pairs ``q0 .. q1 - 1`` of a block in lockstep.

    ``s0 == 0`` starts the pairs (plant, network and accumulators at their initial
    state); ``s0 > 0`` continues them from the state rows ``st`` (and ``nz.state``) a
    call that ended at step ``s0`` left, so that consecutive ranges ``[0, a), [a, b),
    ... [., n_steps)`` compute exactly the operations of one call over ``[0, n_steps)``
    (the same bits).  The trace rows of step ``step`` are ``out.trace[q][step - s0]``;
    the metrics and spike counts are written at the end of every call (final after the
    range that ends at ``n_steps``).

    ``nz``: ``genomes.mn_noise.MnNoise``; when on, the LIF loop reads the block's rows of
    ``nz.bte`` (bias_term plus the sub-step's motoneuron noise, filled per live lane by
    :func:`genomes.mn_noise.noise_bias`, as the per-pair kernel does) instead of
    ``bias_term``.
    """
    for q0 in range(qa, qb, block):
        q1 = min(q0 + block, qb)
        pj, pmu, pm = plant.pj, plant.pmu, plant.pm
        n_ep = ep.target.shape[0]
        n_steps = ep.target.shape[1]
        n_mu = pmu.shape[1]
        n_in = net.n_sens + net.n_cmd
        in_stride = st.inc.shape[1]  # n_in padded to whole words (see run_lockstep)
        n_post = st.v.shape[1]
        nb = q1 - q0
        substeps = net.substeps
        decay_e, decay_i, v_reset, n_ref = net.decay_e, net.decay_i, net.v_reset, net.n_ref
        n_inter = n_post - n_mu
        dt = pj[PJ_DT]
        record = out.record
        tcol = out.tcol
        L = st.ring_e.shape[0]
        # the block's rows as flat views (contiguous: consecutive pairs)
        phase = st.phase[q0:q1].reshape(nb * in_stride)
        inc = st.inc[q0:q1].reshape(nb * in_stride)
        spk_in = st.spk_in[q0:q1].reshape(nb * in_stride)
        v = st.v[q0:q1].reshape(nb * n_post)
        i_e = st.i_e[q0:q1].reshape(nb * n_post)
        i_i = st.i_i[q0:q1].reshape(nb * n_post)
        refr = st.refr[q0:q1].reshape(nb * n_post)
        spk_post = st.spk_post[q0:q1].reshape(nb * n_post)
        n_step = st.n_step[q0:q1].reshape(nb * n_post)
        dm = lp.decay_m[q0:q1].reshape(nb * n_post)
        bt = lp.bias_term[q0:q1].reshape(nb * n_post)
        pe = lp.prop_e[q0:q1].reshape(nb * n_post)
        pi = lp.prop_i[q0:q1].reshape(nb * n_post)
        th = lp.theta[q0:q1].reshape(nb * n_post)
        fired = st.fired[q0]  # the block's delivery scratch (in_stride + n_pre - n_in,)
        btx = nz.bte[q0:q1].reshape(nb * n_post) if nz.on else bt
        if nz.on and s0 == 0:
            for q in range(q0, q1):
                bq, btq = nz.bte[q], lp.bias_term[q]
                for i in range(n_post):
                    bq[i] = btq[i]
                noise_start(q, q % n_ep, nz)
        if s0 == 0:
            _start_block(q0, q1, plant, ep, st, n_ep, v_reset, L, phase, v, i_e, i_i, refr, spk_in,
                         spk_post)
        n_alive = 0
        for q in range(q0, q1):
            if st.iacc[q, I_ALIVE] != 0:
                n_alive += 1
        t_sub = s0 * substeps
        for step in range(s0, s1):
            if n_alive == 0:
                break
            ts = step - s0
            for q in range(q0, q1):
                if st.iacc[q, I_ALIVE] != 0:
                    e = q % n_ep
                    tr = out.trace[q] if record else out.trace[0]
                    _lane_before_net(step, ts, ep.target[e, step], q, net, ep, st, out, tr)
            n_step[:] = 0
            for s in range(substeps):
                slot = t_sub % L
                if nz.on:
                    for q in range(q0, q1):
                        if st.iacc[q, I_ALIVE] != 0:
                            noise_bias(t_sub, q, q // n_ep, q % n_ep, nz, lp.bias_term[q], n_inter,
                                       nz.bte[q])
                _encoders(inc, phase, spk_in)
                _lif(v, i_e, i_i, refr, st.ring_e[slot, q0:q1].reshape(nb * n_post),
                     st.ring_i[slot, q0:q1].reshape(nb * n_post), spk_post, n_step,
                     dm, btx, pe, pi, th, decay_e, decay_i, v_reset, n_ref)
                _deliver(slot, q0, nb, n_in, st.iacc, spk_in, spk_post, fired, lp.w_exc, lp.w_inh,
                         lp.row_delay, lp.row_sign, net.w, net.delay, st.ring_e, st.ring_i)
                if record:
                    for q in range(q0, q1):
                        if st.iacc[q, I_ALIVE] == 0:
                            continue
                        tr = out.trace[q]
                        sin_q = st.spk_in[q]
                        spost_q = st.spk_post[q]
                        for m in range(n_mu):
                            tr[ts, tcol[TC_MN_SPIKES] + m] += spost_q[n_inter + m]
                        for j in range(n_in):
                            tr[ts, tcol[TC_IN_SPIKES] + j] += sin_q[j]
                t_sub += 1
            for q in range(q0, q1):
                if st.iacc[q, I_ALIVE] == 0:
                    continue
                e = q % n_ep
                tr = out.trace[q] if record else out.trace[0]
                fr = ep.fref[e, 0, step] if ep.has_fref else 0.0
                if not _lane_after_net(step, ts, ep.target[e, step], ep.ext[e, step], fr, q, plant, ep,
                                       st, out, tr):
                    _park(q, v_reset, st)
                    n_alive -= 1
            if n_alive == 0:
                break
        for q in range(q0, q1):
            _lane_outputs(q, n_ep, n_steps, n_mu, dt, ep, st, out)
            smu = out.spikes_mu[q // n_ep, q % n_ep]
            cq = st.count[q]
            for m in range(n_mu):
                smu[m] = cq[m]


def _run_blocks(q0, q1, block, s0, s1, args) -> None:
    """Pairs ``q0 .. q1 - 1`` over steps ``s0 .. s1 - 1`` in blocks of ``block``: one
    :func:`_run_block` call (compiled, ``nogil``); ``args = (plant, net, lp, ep, st, out, nz)``."""
    _run_block(q0, q1, block, s0, s1, *args)


#: Thread-pool tasks per thread of a parallel call: ranges of whole blocks, handed out
#: as the threads free up (a block whose lanes diverge early ends early).
TASKS_PER_THREAD = 4

_POOL: dict = {}


def _pool(n: int) -> ThreadPoolExecutor:
    """This process's pool of ``n`` threads (made again after a fork: threads do not survive it)."""
    key = (os.getpid(), n)
    pool = _POOL.get(key)
    if pool is None:
        for k in [k for k in _POOL if k[0] != key[0]]:
            del _POOL[k]  # a forked child's copies of its parent's pools: no threads behind them
        pool = _POOL[key] = ThreadPoolExecutor(max_workers=n, thread_name_prefix="lockstep")
    return pool


def _block_ranges(n_pairs: int, block: int, n_tasks: int) -> list[tuple[int, int]]:
    """``n_pairs`` pairs cut into at most ``n_tasks`` ranges ``(q0, q1)`` of whole blocks
    of ``block`` pairs (the last range ends at ``n_pairs``), as even as whole blocks allow."""
    n_blocks = (n_pairs + block - 1) // block
    n_tasks = max(1, min(n_tasks, n_blocks))
    cuts = [(t * n_blocks) // n_tasks * block for t in range(n_tasks)] + [n_pairs]
    return [(cuts[t], min(cuts[t + 1], n_pairs)) for t in range(n_tasks)]


def _run_all(args, block: int, n_steps: int, threads: int) -> None:
    """Every pair of the prepared ``args = (plant, net, lp, ep, st, out, nz)`` over the whole
    episode: in this thread (``threads == 1``), or on a pool of ``threads`` threads,
    :data:`TASKS_PER_THREAD` ranges of whole blocks each.  Pairs never interact and a
    block's bits do not depend on its neighbours, so neither the ranges nor the threads
    that run them change a bit."""
    n_pairs = int(args[4].js.shape[0])
    if threads <= 1 or n_pairs <= block:
        _run_blocks(0, n_pairs, block, 0, n_steps, args)
        return
    pool = _pool(threads)
    futures = [pool.submit(_run_blocks, q0, q1, block, 0, n_steps, args)
               for q0, q1 in _block_ranges(n_pairs, block, threads * TASKS_PER_THREAD)]
    for f in futures:
        f.result()


def _c(a, dtype):
    return np.ascontiguousarray(a, dtype=dtype)


_NET_ARRAYS = {"w": np.float64, "delay": np.int32, "bias": np.float64, "tau_m": np.float64,
               "theta": np.float64, "decay_m": np.float64, "bias_term": np.float64,
               "prop_e": np.float64, "prop_i": np.float64, "cmd_centers": np.float64}
_NET_INTS = ("n_ref", "ring_len", "substeps", "n_sens", "n_cmd", "n_inter", "n_mu")
_NET_FLOATS = ("decay_e", "decay_i", "v_reset", "dt_n", "cmd_width", "cmd_rate_max", "cmd_rate_base")


def _kernel_net(net: NetworkArrays) -> NetworkArrays:
    """``net`` with C-contiguous arrays of fixed dtypes and plain int/float scalars (one numba type)."""
    return net._replace(**{f: _c(getattr(net, f), t) for f, t in _NET_ARRAYS.items()},
                        **{f: int(getattr(net, f)) for f in _NET_INTS},
                        **{f: float(getattr(net, f)) for f in _NET_FLOATS})


def _prepare(net, pj, pmu, pm, theta0, omega0, target, ext_torque, settle_steps, noise, record,
             trace_steps, block, force_ref, mn_noise, force_norm=None):
    """Checked kernel arguments ``(plant, knet, lp, ep, st, out, nz)`` of :func:`run_lockstep`;
    ``out.trace`` holds ``trace_steps`` rows per pair when ``record``."""
    plant = PlantArrays(_c(pj, np.float64), _c(pmu, np.float64), _c(pm, np.float64))
    theta0, omega0 = _c(theta0, np.float64), _c(omega0, np.float64)
    target, ext = _c(target, np.float64), _c(ext_torque, np.float64)
    n_ep, n_steps = target.shape
    if theta0.shape != (n_ep,) or omega0.shape != (n_ep,) or ext.shape != target.shape:
        raise ValueError("theta0, omega0 must be (n_ep,) and ext_torque (n_ep, n_steps) like target")
    n_pop, n_mu, n_in = net.n_pop, plant.pmu.shape[1], net.n_in
    if net.n_mu != n_mu:
        raise ValueError(f"network has {net.n_mu} motoneurons but the plant has {n_mu} motor units")
    if net.n_sens != N_SENS:
        raise ValueError(f"network has {net.n_sens} sensory neurons, the plant gives {N_SENS}")
    if not (isinstance(block, (int, np.integer)) and block >= 1):
        raise ValueError(f"block: expected an integer >= 1, got {block!r}")
    n_pairs = n_pop * n_ep
    if noise is None:
        noise_a, has_noise = np.zeros((1, 1, n_in)), False
    else:
        noise_a = _c(noise, np.float64)
        if noise_a.shape != (n_pairs, n_steps, n_in):
            raise ValueError(f"noise has shape {noise_a.shape}, expected {(n_pairs, n_steps, n_in)}")
        has_noise = True
    knet = _kernel_net(net)
    cmd = command_table(target, knet.cmd_centers, knet.cmd_width, knet.cmd_rate_max, knet.cmd_rate_base)
    fref_a, has_fref = force_ref_array(force_ref, n_ep, n_steps, force_norm)
    ep = EpisodeArrays(theta0, omega0, target, ext, int(settle_steps), noise_a, bool(has_noise), cmd,
                       fref_a, bool(has_fref))
    in_stride = 8 * ((n_in + 7) // 8)  # a lane's input spikes in whole uint64 words (_deliver)
    ns = alloc_state(knet, n_pairs, slot_major=True, input_stride=in_stride)
    L, n_post = knet.ring_len, net.n_post
    st = PairState(np.zeros((n_pairs, NJS)), np.zeros((n_pairs, NMS, n_mu)),
                   np.zeros((n_pairs, 2, NMO)), np.zeros((n_pairs, N_SENS)),
                   np.zeros((n_pairs, n_mu), dtype=np.uint8),
                   ns.phase, ns.inc, ns.cmd, ns.v, ns.i_e, ns.i_i, ns.refr,
                   ns.ring_e, ns.ring_i,
                   np.zeros((n_pairs, in_stride), dtype=np.uint8), np.ascontiguousarray(ns.spk[:, n_in:]),
                   np.zeros((n_pairs, n_post), dtype=np.uint16), np.zeros((n_pairs, n_mu), dtype=np.int64),
                   np.zeros((n_pairs, in_stride + knet.w.shape[1] - n_in), dtype=np.int32),
                   np.zeros((n_pairs, NF)), np.zeros((n_pairs, NI), dtype=np.int64))
    assert st.ring_e.shape == (L, n_pairs, n_post)
    cols = trace_columns(n_mu, n_in)
    n_cols = cols["afferents"].stop
    tcol = np.array([cols[name].start for name in _TRACE_NAMES], dtype=np.int64)
    out = KernelOutputs(np.zeros((n_pop, n_ep, N_METRICS)), np.zeros((n_pop, n_ep, n_mu), dtype=np.int64),
                        np.zeros((n_pop, n_ep), dtype=np.bool_), bool(record),
                        np.zeros((n_pairs if record else 1, trace_steps if record else 1, n_cols)), tcol)
    nz = _check_mn_noise(mn_noise, net, n_pairs)
    return plant, knet, lane_params(knet, n_ep), ep, st, out, nz


def _scalars(out) -> dict:
    return {name: np.ascontiguousarray(out.scal[:, :, i]) for i, name in enumerate(METRIC_NAMES)}


def run_lockstep(net, pj, pmu, pm, theta0, omega0, target, ext_torque, settle_steps,
                 noise=None, *, record=False, parallel=True, block=BLOCK, return_state=False,
                 force_ref=None, mn_noise=None, force_norm=None):
    """Same contract as :func:`neuroevo.sim.closed_loop.run_closed_loop`, same bits, faster.

    ``net``: ``genomes.NetworkArrays`` (``n_pop`` networks); ``pj, pmu, pm``: plant
    kernel arrays; ``theta0, omega0 (n_ep,)``; ``target, ext_torque (n_ep, n_steps)``;
    ``noise``: optional ``(n_pop * n_ep, n_steps, n_in)``; ``force_ref``: optional
    ``(n_ep, n_steps)`` muscle-1 force reference [N] of a force task, ``force_norm`` its
    relative error's optional normaliser (as ``run_closed_loop``); ``block``: pairs per lockstep
    block (results do not depend on it); ``mn_noise``: optional ``genomes.mn_noise.MnNoise``
    (as ``run_closed_loop``).  Returns ``(scalars, spikes_per_mu, diverged,
    trace)`` as ``run_closed_loop`` does, and with ``return_state`` the final
    :class:`PairState` fifth (for tests: the state of a pair that diverged is parked at rest).
    """
    n_steps = np.shape(target)[-1]
    plant, knet, lp, ep, st, out, nz = _prepare(net, pj, pmu, pm, theta0, omega0, target, ext_torque,
                                                settle_steps, noise, record, n_steps, block,
                                                force_ref, mn_noise, force_norm)
    threads = numba.get_num_threads() if parallel else 1
    _run_all((plant, knet, lp, ep, st, out, nz), int(block), n_steps, threads)
    res = (_scalars(out), out.spikes_mu, out.diverged, (out.trace if record else None))
    return res + (st,) if return_state else res


class TraceChunks:
    """The per-step trace of every pair, computed and handed out ``chunk_steps`` steps at a time.

    ``TraceChunks(net, pj, pmu, pm, theta0, omega0, target, ext_torque, settle_steps,
    noise=None, *, chunk_steps, force_ref=None, mn_noise=None, force_norm=None)`` takes the
    arguments of
    :func:`run_lockstep`.  Iterating yields ``(q, s0, rows)`` for pair ``q = individual *
    n_ep + episode`` (ascending) and step ranges ``s0 .. s0 + len(rows) - 1`` (ascending,
    ``chunk_steps`` long, the last one shorter): ``rows`` ``(len, n_cols)`` the trace rows
    of those steps (columns: ``closed_loop.trace_columns``), a view that the next chunk
    overwrites.  Each chunk runs :func:`_run_block` on the one pair over its step range,
    carrying the pair's state rows from the previous range, so the rows are the bits of
    ``run_lockstep(..., record=True)`` (tested, with a chunk that does not divide the
    episode); memory is ``O(n_pairs * chunk_steps)`` for the trace instead of
    ``O(n_pairs * n_steps)``.  After the iteration, :meth:`outputs` gives
    ``(scalars, spikes_per_mu, diverged)`` as ``run_lockstep`` returns them.
    """

    def __init__(self, net, pj, pmu, pm, theta0, omega0, target, ext_torque, settle_steps,
                 noise=None, *, chunk_steps: int, force_ref=None, mn_noise=None, force_norm=None):
        if isinstance(chunk_steps, bool) or not isinstance(chunk_steps, (int, np.integer)) \
                or chunk_steps < 1:
            raise ValueError(f"chunk_steps: expected an integer >= 1, got {chunk_steps!r}")
        self.n_steps = int(np.shape(target)[-1])
        self.chunk_steps = min(int(chunk_steps), max(self.n_steps, 1))
        self._args = _prepare(net, pj, pmu, pm, theta0, omega0, target, ext_torque, settle_steps,
                              noise, True, self.chunk_steps, 1, force_ref, mn_noise, force_norm)
        self.n_pairs = int(self._args[4].js.shape[0])
        self._done = False

    def __iter__(self):
        plant, knet, lp, ep, st, out, nz = self._args
        for q in range(self.n_pairs):
            for s0 in range(0, self.n_steps, self.chunk_steps):
                s1 = min(s0 + self.chunk_steps, self.n_steps)
                out.trace[q] = 0.0  # rows after a divergence stay 0, as in one call
                _run_block(q, q + 1, 1, s0, s1, plant, knet, lp, ep, st, out, nz)
                yield q, s0, out.trace[q, :s1 - s0]
        self._done = True

    def outputs(self):
        """``(scalars, spikes_per_mu, diverged)`` once every chunk was handed out."""
        if not self._done:
            raise RuntimeError("TraceChunks.outputs: iterate over every chunk first")
        out = self._args[5]
        return _scalars(out), out.spikes_mu, out.diverged
