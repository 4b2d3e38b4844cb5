"""The typed bundles the lockstep kernel (:mod:`neuroevo.sim.lockstep`) takes, and their builders.

A reader of the kernel sees what flows in and out: :class:`LaneParams` (the network
laid out per lane), :class:`EpisodeArrays` (the episodes every individual runs),
:class:`PairState` (the state rows of every pair, allocated once per call) and
:class:`KernelOutputs` (what the kernel writes); plus the column indices the
kernel uses: trace columns (``TC_*``, from ``closed_loop.trace_columns``, one
definition of the layout) and per-lane metric accumulators (``F_*`` floats,
``I_*`` integers).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

import plant.jit  # noqa: F401  (first: the numba cache folder keyed by the code version)
from genomes.encoders import command_rates
from genomes.network import NetworkArrays
from neuroevo.sim.closed_loop import METRIC_NAMES, N_METRICS, trace_columns

__all__ = ["LaneParams", "EpisodeArrays", "PairState", "KernelOutputs", "lane_params",
           "command_table"]

_KNOWN_METRICS = ("error_rms", "overshoot", "desens", "pain", "effort", "contact", "withdrawal",
                  "limit", "force_cv", "effort_energy", "effort_metabolic")
assert set(METRIC_NAMES) <= set(_KNOWN_METRICS) and N_METRICS == len(METRIC_NAMES), \
    "closed_loop's metrics changed: compute the new ones in lane_step._lane_after_net / _lane_outputs too"

# trace column starts, by name, in the order of trace_columns (one definition of the layout)
_TRACE_NAMES = tuple(trace_columns(1, 1))
(TC_THETA, TC_OMEGA, TC_TARGET, TC_CONTACT_F, TC_EXT_TORQUE, TC_LIMIT, TC_LENGTH, TC_VELOCITY,
 TC_FORCE, TC_QC, TC_C0, TC_TSEC, TC_PULSES, TC_MN_SPIKES, TC_IN_SPIKES, TC_AFFERENTS) = (
    _TRACE_NAMES.index(n) for n in (
        "theta", "omega", "target", "contact_force", "ext_torque", "limit", "length", "velocity",
        "force", "q_c", "c0", "t_sec", "pulses", "mn_spikes", "in_spikes", "afferents"))
assert len(_TRACE_NAMES) == 16, "trace_columns changed: name its new columns here"

# per-lane metric accumulators: floats (facc) and integers (iacc), one row per lane
(F_ERR2, F_OVER, F_SEG_OVER, F_SEG_DIR, F_DESENS, F_PAIN, F_WITHDRAW, F_PREV_TGT,
 F_MU1, F_M21, F_MU2, F_M22, F_ENERGY, F_C0_TOTAL, F_METAB, F_COST_TOTAL, F_FERR2) = range(17)
NF = 17  # F_FERR2 / I_FERR: a force task's relative force error (closed_loop's force_ref)
(I_ERR, I_PULSES, I_CONTACT, I_LIMIT, I_TOUCHED, I_WITHDRAW, I_ALIVE, I_BAD, I_K, I_FERR) = range(10)
NI = 10  # I_K: the pair's individual (q // n_ep), so that no step divides


class LaneParams(NamedTuple):
    """Network arrays laid out for lanes.

    Per pair (row ``q``; the individual's row of ``NetworkArrays`` repeated for each of
    its episodes, so that a block's rows are contiguous): ``decay_m``, ``bias_term``,
    ``prop_e``, ``prop_i``, ``theta`` ``(n_pairs, n_post)`` float64.
    Per individual: ``w_exc`` ``(n_pop, n_pre, n_post)`` float64, ``w`` where ``w > 0``,
    else ``+0.0`` [mV]; ``w_inh`` the same, ``w`` where ``w < 0`` or NaN, else ``-0.0``;
    ``row_delay`` ``(n_pop, n_pre)`` int32, the delay [sub-steps] shared by every synapse
    of presynaptic neuron ``j``, or 0 when its delays differ (then delivery walks
    ``w``/``delay`` synapse by synapse); ``row_sign`` ``(n_pop, n_pre)`` int32, bit 0 set
    when row ``j`` of ``w_exc`` holds a non-zero entry, bit 1 when ``w_inh`` does (an
    all-zero row adds nothing and is skipped: under Dale's law every row has one sign).
    """

    decay_m: np.ndarray
    bias_term: np.ndarray
    prop_e: np.ndarray
    prop_i: np.ndarray
    theta: np.ndarray
    w_exc: np.ndarray
    w_inh: np.ndarray
    row_delay: np.ndarray
    row_sign: np.ndarray


class EpisodeArrays(NamedTuple):
    """The episodes every individual runs (shared by the population).

    ``theta0``, ``omega0`` ``(n_ep,)`` [rad, rad/s]; ``target``, ``ext`` ``(n_ep, n_steps)``
    [rad, N m]; ``settle`` first step of the error window; ``noise``
    ``(n_pairs, n_steps, n_in)`` relative encoder noise (``(1, 1, n_in)`` zeros when
    ``has_noise`` is False); ``cmd`` ``(n_ep, n_steps, n_cmd)`` the command neurons' rates
    [Hz] of every step (:func:`command_table`: the same for every individual, so computed
    once per episode, not once per pair: 6 libm exps a pair-step saved).
    ``fref`` ``(n_ep, 2, n_steps)`` a force task's muscle-1 force reference [N] (plane 0)
    and its relative error's normaliser [N] (plane 1) (``(1, 2, 1)`` zeros when
    ``has_fref`` is False; :func:`neuroevo.sim.closed_loop.force_ref_array`).
    """

    theta0: np.ndarray
    omega0: np.ndarray
    target: np.ndarray
    ext: np.ndarray
    settle: int
    noise: np.ndarray
    has_noise: bool
    cmd: np.ndarray
    fref: np.ndarray
    has_fref: bool


class PairState(NamedTuple):
    """State rows of every pair (row ``q``), allocated once per call.

    Plant (``plant.layout``): ``js (n_pairs, NJS)``, ``ms (n_pairs, NMS, n_mu)``,
    ``mo (n_pairs, 2, NMO)``, ``sens (n_pairs, N_SENS)``, ``pulses (n_pairs, n_mu)`` uint8.
    Network (the arrays of :func:`genomes.network.alloc_state`): ``phase, inc
    (n_pairs, in_stride)``, ``cmd (n_pairs, n_cmd)``, ``v, i_e, i_i (n_pairs, n_post)``,
    ``refr (n_pairs, n_post)`` int32; the rings slot-major ``ring_e, ring_i
    (ring_len, n_pairs, n_post)``; this sub-step's spikes ``spk_in (n_pairs, in_stride)``
    (``in_stride``: ``n_in`` rounded up to a multiple of 8, the padding silent) and
    ``spk_post (n_pairs, n_post)`` uint8; ``n_step (n_pairs, n_post)`` uint16, the
    neuron's spikes in the sub-steps of the current plant step; ``count (n_pairs, n_mu)``
    int64 each motoneuron's spikes since the episode start.  Scratch: ``fired (n_pairs, in_stride + n_pre - n_in)``
    int32 (the spiking presynaptic neurons of a sub-step; a word's listing also writes, and
    then overwrites, one entry past the last spike, so the padding of the inputs is counted), ``facc (n_pairs, NF)`` / ``iacc (n_pairs,
    NI)`` the metric accumulators.
    """

    js: np.ndarray
    ms: np.ndarray
    mo: np.ndarray
    sens: np.ndarray
    pulses: np.ndarray
    phase: np.ndarray
    inc: np.ndarray
    cmd: np.ndarray
    v: np.ndarray
    i_e: np.ndarray
    i_i: np.ndarray
    refr: np.ndarray
    ring_e: np.ndarray
    ring_i: np.ndarray
    spk_in: np.ndarray
    spk_post: np.ndarray
    n_step: np.ndarray
    count: np.ndarray
    fired: np.ndarray
    facc: np.ndarray
    iacc: np.ndarray


class KernelOutputs(NamedTuple):
    """What the kernel writes: ``scal (n_pop, n_ep, N_METRICS)`` (columns ``METRIC_NAMES``),
    ``spikes_mu (n_pop, n_ep, n_mu)`` int64, ``diverged (n_pop, n_ep)`` bool, and with
    ``record`` the trace ``(n_pairs, n_steps, n_cols)`` (columns ``trace_columns``;
    ``(1, 1, n_cols)`` unused otherwise); ``tcol`` the column starts of the trace fields
    in ``trace_columns`` order (int64)."""

    scal: np.ndarray
    spikes_mu: np.ndarray
    diverged: np.ndarray
    record: bool
    trace: np.ndarray
    tcol: np.ndarray


def lane_params(net: NetworkArrays, n_ep: int) -> LaneParams:
    """The :class:`LaneParams` of ``net`` for ``n_ep`` episodes each (copies and selects, no rounding)."""
    rep = {f: np.ascontiguousarray(np.repeat(np.asarray(getattr(net, f), dtype=np.float64), n_ep, axis=0))
           for f in ("decay_m", "bias_term", "prop_e", "prop_i", "theta")}
    w = np.ascontiguousarray(net.w, dtype=np.float64)
    d = np.ascontiguousarray(net.delay, dtype=np.int32)
    w_exc, w_inh = np.empty_like(w), np.empty_like(w)
    row_delay = np.empty(w.shape[:2], dtype=np.int32)
    row_sign = np.empty(w.shape[:2], dtype=np.int32)
    _delivery_rows(w, d, w_exc, w_inh, row_delay, row_sign)
    return LaneParams(**rep, w_exc=w_exc, w_inh=w_inh, row_delay=row_delay, row_sign=row_sign)


@njit(cache=True, error_model="numpy")
def _delivery_rows(w, d, w_exc, w_inh, row_delay, row_sign):
    """Fill the delivery rows of :class:`LaneParams` from ``w (n_pop, n_pre, n_post)`` and
    ``d`` (same shape, or ``n_post = 0``), in one pass (0.1 ms for the demo's population,
    against 1.4 ms for the NumPy expressions it replaces, which the tests keep as its
    reference): ``w_exc = w if w > 0 else +0.0``; ``w_inh = w if w != 0 and not w > 0
    (NaN included) else -0.0``; ``row_delay`` the delay every synapse of a row shares,
    else 0 (1 when ``d`` has no synapses); ``row_sign`` bit 0 if a row of ``w_exc`` holds a
    non-zero entry, bit 1 if one of ``w_inh`` does."""
    n_pop, n_pre, n_post = w.shape
    for k in range(n_pop):
        for j in range(n_pre):
            sign = 0
            for i in range(n_post):
                x = w[k, j, i]
                e = x if x > 0.0 else 0.0
                h = x if (x != 0.0 and not x > 0.0) else -0.0
                w_exc[k, j, i] = e
                w_inh[k, j, i] = h
                if e != 0.0:
                    sign |= 1
                if h != 0.0:
                    sign |= 2
            row_sign[k, j] = sign
            if d.shape[2] == 0:
                row_delay[k, j] = 1
            else:
                d0 = d[k, j, 0]
                same = True
                for i in range(1, d.shape[2]):
                    if d[k, j, i] != d0:
                        same = False
                row_delay[k, j] = d0 if same else 0


@njit(cache=True, error_model="numpy")
def command_table(target, centers, width, rate_max, rate_base):
    """Command rates ``(n_ep, n_steps, n_cmd)`` [Hz] of every target ``(n_ep, n_steps)`` [rad].

    :func:`genomes.encoders.command_rates` itself, compiled here, so the bits are the ones
    the per-pair kernel computes for each pair.
    """
    n_ep, n_steps = target.shape
    out = np.empty((n_ep, n_steps, centers.shape[0]))
    for e in range(n_ep):
        for k in range(n_steps):
            command_rates(target[e, k], centers, width, rate_max, rate_base, out[e, k])
    return out
