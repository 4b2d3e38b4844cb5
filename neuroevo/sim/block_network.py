"""The lockstep kernel's block-wide network loops (:mod:`neuroevo.sim.lockstep`).

One sub-step of a block of ``B`` lanes (pairs): every encoder (:func:`_encoders`), every
LIF neuron (:func:`_lif`), each as one flat branch-free loop over the block's
contiguous rows that LLVM vectorises; then spike delivery, event-driven and per lane
(:func:`_deliver`, with :func:`_list_spikes`); and the per-lane non-finite check of a
network (:func:`_net_bad`).  Each element gets exactly the operations of the per-pair
reference (``genomes.encoders.encoder_step``, ``genomes.neurons.lif_step``,
``genomes.network.network_substep``) in their order; see the lockstep module's
docstring and ``docs/architecture.md``.
"""

from __future__ import annotations

import math

import numpy as np

from plant.jit import law_inline, select  # first: the numba cache folder keyed by the code version
from neuroevo.sim.lanes import I_ALIVE, I_K

__all__ = []


@law_inline
def _encoders(inc, phase, spk):
    """Every encoder of a block, one sub-step: :func:`genomes.encoders.encoder_step` as selects.

    Flat ``(B * n_in,)`` views.
    """
    for j in range(inc.shape[0]):
        p = phase[j] + inc[j]
        f = p >= 1.0
        r = p - 1.0
        r = 1.0 if r > 1.0 else r
        phase[j] = r if f else p
        spk[j] = 1 if f else 0


@law_inline
def _lif(v, i_e, i_i, refr, re, ri, spk, n_step, decay_m, bias_term, prop_e, prop_i,
         theta, decay_e, decay_i, v_reset, n_ref):
    """Every LIF neuron of a block, one sub-step: :func:`genomes.neurons.lif_step` as selects.

    Flat ``(B * n_post,)`` views; ``re``, ``ri`` this sub-step's ring slot (delivered, cleared).
    ``spk`` gets this sub-step's spikes; ``n_step`` (uint16) counts them over the plant
    step: one narrow stream for both the motor pulse (a motoneuron fired in a sub-step of
    the step, seed IV.C, as ``genomes.network.or_motor_pulses``) and the episode's spike
    count, which the lane adds up once a step (:func:`neuroevo.sim.lane_step._lane_after_net`), for its
    motoneurons only.

    The branches of ``lif_step`` are :func:`plant.jit.select` here, not ternaries, and
    ``theta`` is read on every path: numba lowers a ternary (and ``and``/``or``) to
    branches, and LLVM vectorised this loop with masked loads and stores on those paths
    (``vmaskmovpd``: 8 of them per 8 neurons, slow on AMD cores; seen in the kernel's
    assembly), 15 % of a seed-pool generation (benchmarks/README.md, session 4).  The
    values are the same: each select yields exactly one of its two operands.
    """
    for i in range(v.shape[0]):
        ie = i_e[i] + re[i]
        ii = i_i[i] + ri[i]
        re[i] = 0.0
        ri[i] = 0.0
        r = refr[i]
        th = theta[i]
        vi = v[i] * decay_m[i] + bias_term[i] + ie * prop_e[i] + ii * prop_i[i]
        held = r > 0
        fire = (vi >= th) & (r <= 0)
        v[i] = select(held | fire, v_reset, vi)
        r1 = np.int64(r)
        refr[i] = select(held, r1 - 1, select(fire, n_ref, r1))
        i_e[i] = ie * decay_e
        i_i[i] = ii * decay_i
        f = 1 if fire else 0
        spk[i] = f
        n_step[i] += f


@law_inline
def _list_spikes(spk, words, w0, n_words, tail0, tail1, fired, n_f, j0):
    """Append ``j0 + i`` for each spiking byte ``i`` of a lane's spike row to ``fired``.

    The row's first ``8 * n_words`` bytes are read as the uint64 ``words[w0:w0 + n_words]``
    (a zero word, eight silent neurons, is skipped; a non-zero one is listed branch-free,
    byte by byte), bytes ``tail0 .. tail1 - 1`` of ``spk`` one by one.  Indices ascend.
    Returns the new length of the list.
    """
    for w in range(n_words):
        if words[w0 + w] != 0:
            base = 8 * w
            p0 = 8 * (w0 + w)
            for t in range(8):
                fired[n_f] = j0 + base + t
                n_f += spk[p0 + t]
    for p in range(tail0, tail1):
        fired[n_f] = j0 + 8 * n_words + p - tail0
        n_f += spk[p]
    return n_f


@law_inline
def _deliver(slot, q0, nb, n_in, alive, spk_in, spk_post, fired, w_exc, w_inh, row_delay, row_sign,
             w, delay, ring_e, ring_i):
    """Schedule the block's presynaptic spikes of this sub-step into the rings at ``slot + delay``.

    Lane ``b`` is pair ``q0 + b`` (individual ``alive[q, I_K]``); ``alive (n_pairs, NI)``
    (column ``I_ALIVE``); ``spk_in (nb * in_stride,)`` (a lane's ``n_in`` inputs padded to
    ``in_stride``, a multiple of 8, with silent bytes), ``spk_post (nb * n_post,)`` the
    block's spikes; ``fired (in_stride + n_pre - n_in,)`` scratch (a listing writes one entry
    past its last spike); per individual ``w_exc, w_inh, w, delay
    (n_pop, n_pre, n_post)``, ``row_delay, row_sign (n_pop, n_pre)``; ``ring_e, ring_i
    (ring_len, n_pairs, n_post)``.  The presynaptic neurons are the inputs, then the first
    ``n_pre - n_in`` LIF neurons (the interneurons).  Per lane, the same non-zero additions
    in the same order as :func:`genomes.network.network_substep`.
    """
    n_pre = w.shape[1]
    n_post = w.shape[2]
    n_proj = n_pre - n_in
    in_stride = spk_in.shape[0] // nb
    in_words = spk_in.view(np.uint64)  # in_stride % 8 == 0: a lane's inputs are whole words
    # a lane's LIF row starts on a word when n_post % 8 == 0; else it is read byte by byte
    post_aligned = n_post % 8 == 0
    post_words = spk_post[:8 * (spk_post.shape[0] // 8)].view(np.uint64)
    nw_proj = n_proj // 8 if post_aligned else 0
    L = ring_e.shape[0]
    for b in range(nb):
        q = q0 + b
        if alive[q, I_ALIVE] == 0:
            continue
        k = alive[q, I_K]
        n_f = _list_spikes(spk_in, in_words, b * (in_stride // 8), in_stride // 8, 0, 0,
                           fired, 0, 0)
        p0 = b * n_post + 8 * nw_proj
        n_f = _list_spikes(spk_post, post_words, (b * n_post) // 8, nw_proj, p0,
                           b * n_post + n_proj, fired, n_f, n_in)
        for a in range(n_f):
            j = fired[a]
            d = row_delay[k, j]
            if d > 0:  # one delay for the whole row: vector adds of precomputed rows
                s = slot + d
                if s >= L:
                    s -= L
                sg = row_sign[k, j]
                if sg & 1:
                    for i in range(n_post):
                        ring_e[s, q, i] += w_exc[k, j, i]
                if sg & 2:
                    for i in range(n_post):
                        ring_i[s, q, i] += w_inh[k, j, i]
            else:  # mixed delays: synapse by synapse, as genomes.network.network_substep
                for i in range(n_post):
                    wij = w[k, j, i]
                    if wij != 0.0:
                        s = slot + delay[k, j, i]
                        if s >= L:
                            s -= L
                        if wij > 0.0:
                            ring_e[s, q, i] += wij
                        else:
                            ring_i[s, q, i] += wij


@law_inline
def _net_bad(v, i_e, i_i):
    """True when any membrane potential or synaptic current of a pair is not finite."""
    bad = False
    for i in range(v.shape[0]):
        bad |= not (math.isfinite(v[i]) and math.isfinite(i_e[i]) and math.isfinite(i_i[i]))
    return bad
