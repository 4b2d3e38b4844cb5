"""Decoded spiking networks as struct-of-arrays, their njit sub-step, and a runner.

Neuron numbering (global index, the order of every per-neuron array):

    [ sensory (n_sens = 13) | command (n_cmd) | interneurons (n_inter) | motoneurons (n_mu) ]
      <------------ inputs: n_in ----------->
      <------------------- presynaptic: n_pre -------------------->
                                            <------ LIF, postsynaptic: n_post ------>

Inputs are pulse generators (:mod:`genomes.encoders`); interneurons and
motoneurons are LIF neurons (:mod:`genomes.neurons`).  Presynaptic index ``j``
is the global index ``j``; postsynaptic index ``i`` is global ``n_in + i``;
motoneuron ``m`` (motor unit ``m``, muscle 1 then 2, S, FR, FF) is post index
``n_inter + m``, global ``mn0 + m``.  Motoneurons do not project.

The closed-loop kernel holds one individual's network state in rows (see
:class:`NetworkState`) and per sub-step calls :func:`network_substep`, then
:func:`or_motor_pulses` to OR the motoneuron spikes into the plant step's
pulse vector.  :func:`run_network` runs networks alone (no plant) from given
input rates; it is the reference for tests and for the Brian2 benchmark.

See ``docs/controllers.md`` for the contract and the modelling choices.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit, prange

from plant import libm
from genomes.encoders import encoder_increments, encoder_step
from genomes.mn_noise import no_mn_noise, noise_bias, noise_start
from genomes.neurons import lif_propagators, lif_step

__all__ = [
    "NetworkArrays",
    "NetworkState",
    "NetworkRun",
    "build_network_arrays",
    "alloc_state",
    "network_reset",
    "network_substep",
    "or_motor_pulses",
    "run_network",
]


class NetworkArrays(NamedTuple):
    """A population of decoded networks (struct of C-contiguous arrays).

    Per individual (leading axis ``n_pop``):

    - ``w``: ``(n_pop, n_pre, n_post)`` float64, synaptic weight from pre ``j``
      to post ``i`` [mV]: the jump of R*I_syn per spike; > 0 adds to the
      excitatory current, < 0 to the inhibitory one, 0 = no connection.
    - ``delay``: ``(n_pop, n_pre, n_post)`` int32, delay [sub-steps], in
      ``1..ring_len - 1`` (any valid value where ``w`` is 0).
    - ``bias``: ``(n_pop, n_post)`` float64, bias drive R*I_bias [mV].
    - ``tau_m``: ``(n_pop, n_post)`` float64, membrane time constant [s].
    - ``theta``: ``(n_pop, n_post)`` float64, threshold [mV] above rest.
    - ``decay_m``: ``(n_pop, n_post)`` exp(-dt_n/tau_m) [-].
    - ``bias_term``: ``(n_pop, n_post)`` bias * (1 - decay_m) [mV].
    - ``prop_e``, ``prop_i``: ``(n_pop, n_post)`` synaptic current -> membrane
      propagators [-] (see :func:`genomes.neurons.lif_propagators`).

    Template (shared by the population): ``decay_e``, ``decay_i`` (floats,
    exp(-dt_n/tau_syn)), ``v_reset`` [mV], ``n_ref`` (absolute refractory
    period [sub-steps]), ``ring_len`` (= max_delay + 1), ``dt_n`` [s],
    ``substeps`` (sub-steps per plant step), sizes ``n_sens, n_cmd, n_inter,
    n_mu``, and the command code ``cmd_centers`` ``(n_cmd,)`` [rad],
    ``cmd_width`` [rad], ``cmd_rate_max``, ``cmd_rate_base`` [Hz].
    """

    w: np.ndarray
    delay: np.ndarray
    bias: np.ndarray
    tau_m: np.ndarray
    theta: np.ndarray
    decay_m: np.ndarray
    bias_term: np.ndarray
    prop_e: np.ndarray
    prop_i: np.ndarray
    decay_e: float
    decay_i: float
    v_reset: float
    n_ref: int
    ring_len: int
    dt_n: float
    substeps: int
    n_sens: int
    n_cmd: int
    n_inter: int
    n_mu: int
    cmd_centers: np.ndarray
    cmd_width: float
    cmd_rate_max: float
    cmd_rate_base: float

    @property
    def n_pop(self) -> int:
        return self.w.shape[0]

    @property
    def n_in(self) -> int:
        """Input neurons: sensory + command."""
        return self.n_sens + self.n_cmd

    @property
    def n_pre(self) -> int:
        """Presynaptic neurons: inputs + interneurons."""
        return self.n_in + self.n_inter

    @property
    def n_post(self) -> int:
        """LIF neurons: interneurons + motoneurons."""
        return self.n_inter + self.n_mu

    @property
    def n_neurons(self) -> int:
        return self.n_in + self.n_post

    @property
    def mn0(self) -> int:
        """Global index of the first motoneuron (= n_pre)."""
        return self.n_pre

    def select(self, idx) -> "NetworkArrays":
        """The networks of individuals ``idx`` (an index array or slice), contiguous copies."""
        per = {f: np.ascontiguousarray(getattr(self, f)[idx]) for f in _PER_INDIVIDUAL}
        return self._replace(**per)


_PER_INDIVIDUAL = ("w", "delay", "bias", "tau_m", "theta", "decay_m", "bias_term", "prop_e", "prop_i")


def build_network_arrays(w, delay, bias, tau_m, theta, *, n_sens, n_cmd, n_inter, n_mu,
                         tau_e, tau_i, t_ref, v_reset=0.0, dt_n=1e-3, substeps=10,
                         max_delay=5, cmd_centers=None, cmd_width=None,
                         cmd_rate_max=100.0, cmd_rate_base=0.0) -> NetworkArrays:
    """Assemble :class:`NetworkArrays` from weights, delays and neuron parameters.

    ``w`` ``(n_pop, n_pre, n_post)`` [mV]; ``delay`` ``(n_pop, n_pre, n_post)``
    integers in ``1..max_delay`` [sub-steps]; ``bias``, ``tau_m`` [s], ``theta``
    [mV]: ``(n_pop, n_post)``.  ``tau_e``, ``tau_i``, ``t_ref``, ``dt_n`` [s].
    ``cmd_centers`` default: ``n_cmd`` angles evenly spread over [0, pi];
    ``cmd_width`` default: their spacing (pi when n_cmd == 1).
    Used by the encodings' ``decode`` and for hand-wired networks in tests.
    """
    w = np.ascontiguousarray(w, dtype=np.float64)
    n_pop = w.shape[0]
    n_pre, n_post = n_sens + n_cmd + n_inter, n_inter + n_mu
    if w.shape != (n_pop, n_pre, n_post):
        raise ValueError(f"w has shape {w.shape}, expected {(n_pop, n_pre, n_post)}")
    delay = np.ascontiguousarray(delay, dtype=np.int32)
    if delay.shape != w.shape:
        raise ValueError(f"delay has shape {delay.shape}, expected {w.shape}")
    if delay.size and (delay.min() < 1 or delay.max() > max_delay):
        raise ValueError(f"delays must lie in 1..{max_delay} sub-steps")
    shp = (n_pop, n_post)
    bias = np.ascontiguousarray(np.broadcast_to(bias, shp), dtype=np.float64)
    tau_m = np.ascontiguousarray(np.broadcast_to(tau_m, shp), dtype=np.float64)
    theta = np.ascontiguousarray(np.broadcast_to(theta, shp), dtype=np.float64)
    if np.any(tau_m <= 0) or tau_e <= 0 or tau_i <= 0 or dt_n <= 0:
        raise ValueError("time constants and dt_n must be > 0")
    decay_m, prop_e, decay_e = lif_propagators(tau_m, tau_e, dt_n)
    _, prop_i, decay_i = lif_propagators(tau_m, tau_i, dt_n)
    bias_term = bias * (-libm.expm1(-dt_n / tau_m))
    if cmd_centers is None:
        cmd_centers = np.linspace(0.0, np.pi, n_cmd) if n_cmd > 1 else np.full(n_cmd, np.pi / 2)
    cmd_centers = np.ascontiguousarray(cmd_centers, dtype=np.float64)
    if cmd_width is None:
        cmd_width = np.pi / (n_cmd - 1) if n_cmd > 1 else np.pi
    return NetworkArrays(
        w=w, delay=delay, bias=bias, tau_m=tau_m, theta=theta,
        decay_m=np.ascontiguousarray(decay_m), bias_term=np.ascontiguousarray(bias_term),
        prop_e=np.ascontiguousarray(prop_e), prop_i=np.ascontiguousarray(prop_i),
        decay_e=decay_e, decay_i=decay_i, v_reset=float(v_reset),
        n_ref=int(round(t_ref / dt_n)), ring_len=int(max_delay) + 1, dt_n=float(dt_n),
        substeps=int(substeps), n_sens=int(n_sens), n_cmd=int(n_cmd), n_inter=int(n_inter),
        n_mu=int(n_mu), cmd_centers=cmd_centers, cmd_width=float(cmd_width),
        cmd_rate_max=float(cmd_rate_max), cmd_rate_base=float(cmd_rate_base),
    )


class NetworkState(NamedTuple):
    """Network state of ``n_batch`` simulations (rows for one are ``x[b]``).

    - ``phase``: ``(n_batch, n_in)`` float64 encoder phases [cycles].
    - ``v``: ``(n_batch, n_post)`` float64 membrane potentials [mV].
    - ``i_e``, ``i_i``: ``(n_batch, n_post)`` float64 synaptic currents R*I [mV].
    - ``refr``: ``(n_batch, n_post)`` int32 refractory sub-steps left.
    - ``ring_e``, ``ring_i``: ``(n_batch, n_post, ring_len)`` float64 delayed
      incoming current, column ``t % ring_len`` is delivered at sub-step t [mV].
    - ``spk``: ``(n_batch, n_neurons)`` uint8 spikes of the last sub-step.
    - ``inc``: ``(n_batch, n_in)`` float64 scratch: phase increments per sub-step.
    - ``cmd``: ``(n_batch, n_cmd)`` float64 scratch: command rates [Hz].
    """

    phase: np.ndarray
    v: np.ndarray
    i_e: np.ndarray
    i_i: np.ndarray
    refr: np.ndarray
    ring_e: np.ndarray
    ring_i: np.ndarray
    spk: np.ndarray
    inc: np.ndarray
    cmd: np.ndarray


def alloc_state(net: NetworkArrays, n_batch: int, *, slot_major: bool = False,
                input_stride: int | None = None) -> NetworkState:
    """Zeroed :class:`NetworkState` for ``n_batch`` simulations of ``net``'s template.

    ``slot_major``: rings ``(ring_len, n_batch, n_post)`` instead, the layout of
    :mod:`neuroevo.sim.lockstep` (a sub-step's slot of consecutive rows is one
    contiguous block).  ``input_stride`` (>= ``n_in``): rows of ``phase`` and ``inc``
    that long, the inputs first and silent padding after (zero increments never
    spike), as the lockstep kernel reads a lane's input spikes in whole 8-byte words.
    """
    np_, L = net.n_post, net.ring_len
    n_in = net.n_in if input_stride is None else int(input_stride)
    if n_in < net.n_in:
        raise ValueError(f"input_stride {n_in} < n_in {net.n_in}")
    ring = (L, n_batch, np_) if slot_major else (n_batch, np_, L)
    return NetworkState(
        phase=np.zeros((n_batch, n_in)), v=np.zeros((n_batch, np_)),
        i_e=np.zeros((n_batch, np_)), i_i=np.zeros((n_batch, np_)),
        refr=np.zeros((n_batch, np_), dtype=np.int32),
        ring_e=np.zeros(ring), ring_i=np.zeros(ring),
        spk=np.zeros((n_batch, net.n_neurons), dtype=np.uint8),
        inc=np.zeros((n_batch, n_in)), cmd=np.zeros((n_batch, net.n_cmd)),
    )


@njit(cache=True, error_model="numpy")
def network_reset(phase, v, i_e, i_i, refr, ring_e, ring_i, spk, v_reset):
    """Reset one individual's state rows to rest (episode start), in place.

    Phases 0, V = ``v_reset`` [mV], no current, not refractory, empty rings.
    """
    phase[:] = 0.0
    v[:] = v_reset
    i_e[:] = 0.0
    i_i[:] = 0.0
    refr[:] = 0
    ring_e[:, :] = 0.0
    ring_i[:, :] = 0.0
    spk[:] = 0


@njit(cache=True, error_model="numpy", inline="always")
def network_substep(t, inc, phase, v, i_e, i_i, refr, ring_e, ring_i, spk,
                    w, delay, decay_m, bias_term, prop_e, prop_i, theta,
                    decay_e, decay_i, v_reset, n_ref):
    """Advance one individual's network by one sub-step ``t``; return its spike count.

    ``t``: int, sub-step counter since the episode start (selects the ring
    column ``t % ring_len``; must increase by 1 per call).
    ``inc``: ``(n_in,)`` phase increments of the encoders for this sub-step
    (:func:`genomes.encoders.encoder_increments`).
    State rows (mutated): ``phase (n_in,)``, ``v, i_e, i_i (n_post,)``,
    ``refr (n_post,) int32``, ``ring_e, ring_i (n_post, ring_len)``,
    ``spk (n_neurons,) uint8`` (written: this sub-step's spikes).
    Network rows (one individual): ``w, delay (n_pre, n_post)``, ``decay_m,
    bias_term, prop_e, prop_i, theta (n_post,)``; template scalars
    ``decay_e, decay_i, v_reset, n_ref``.

    Order: encoders emit; each LIF neuron takes the current arriving now,
    integrates and fires (:func:`genomes.neurons.lif_step`); then the spikes
    of inputs and interneurons are scheduled into the rings at
    ``t + delay`` (delay >= 1, so nothing arrives within its own sub-step).
    Allocates nothing.
    """
    n_in = inc.shape[0]
    n_post = v.shape[0]
    n_pre = w.shape[0]
    L = ring_e.shape[1]
    slot = t % L
    count = 0
    for j in range(n_in):
        phase[j], f = encoder_step(phase[j], inc[j])
        spk[j] = f
        count += f
    for i in range(n_post):
        ie = i_e[i] + ring_e[i, slot]
        ii = i_i[i] + ring_i[i, slot]
        ring_e[i, slot] = 0.0
        ring_i[i, slot] = 0.0
        v[i], i_e[i], i_i[i], refr[i], f = lif_step(
            v[i], ie, ii, refr[i], decay_m[i], bias_term[i], prop_e[i], prop_i[i], theta[i],
            decay_e, decay_i, v_reset, n_ref)
        spk[n_in + i] = f
        count += f
    for j in range(n_pre):
        if spk[j] != 0:
            for i in range(n_post):
                wij = w[j, i]
                if wij != 0.0:
                    s = slot + delay[j, i]
                    if s >= L:
                        s -= L
                    if wij > 0.0:
                        ring_e[i, s] += wij
                    else:
                        ring_i[i, s] += wij
    return count


@njit(cache=True, error_model="numpy", inline="always")
def or_motor_pulses(spk, mn0, pulses):
    """OR this sub-step's motoneuron spikes ``spk[mn0:mn0 + n_mu]`` into ``pulses`` ``(n_mu,)`` uint8.

    Zero ``pulses`` at the start of each plant step; after the sub-steps,
    ``pulses[m] == 1`` iff motoneuron ``m`` fired at least once (seed IV.C).
    """
    for m in range(pulses.shape[0]):
        if spk[mn0 + m] != 0:
            pulses[m] = 1


class NetworkRun(NamedTuple):
    """Output of :func:`run_network`.

    - ``counts``: ``(n_pop, n_neurons)`` int64 spikes per neuron over the run.
    - ``pulses``: ``(n_pop, n_steps, n_mu)`` uint8 motor-unit pulses per plant step.
    - ``spikes``: ``(n_pop, n_steps * substeps, n_neurons)`` uint8 raster per
      sub-step, or ``None`` unless ``record_spikes``.
    """

    counts: np.ndarray
    pulses: np.ndarray
    spikes: np.ndarray | None


@njit(cache=True, error_model="numpy")
def _run_one(k, rates, noise, has_noise, record, substeps, dt_n,
             w, delay, decay_m, bias_term, prop_e, prop_i, theta,
             decay_e, decay_i, v_reset, n_ref, n_sens, mn0,
             phase, v, i_e, i_i, refr, ring_e, ring_i, spk, inc,
             counts, pulses, raster, nz):
    """Run individual ``k`` over all plant steps (rows of the state arrays).

    With motoneuron noise on (``nz``, :mod:`genomes.mn_noise`), individual ``k`` is pair
    ``k`` of episode 0: the same noise for every individual (common random numbers).
    """
    n_steps = rates.shape[1]
    n_in = rates.shape[2]
    n_mu = pulses.shape[2]
    nn = spk.shape[1]
    # row views hoisted out of the step loops (a view per call costs time)
    wk, dk = w[k], delay[k]
    dmk, btk, pek, pik, thk = decay_m[k], bias_term[k], prop_e[k], prop_i[k], theta[k]
    phk, vk, iek, iik, rfk = phase[k], v[k], i_e[k], i_i[k], refr[k]
    rek, rik, sk, inck = ring_e[k], ring_i[k], spk[k], inc[k]
    ck, pk = counts[k], pulses[k]
    network_reset(phk, vk, iek, iik, rfk, rek, rik, sk, v_reset)
    n_inter = vk.shape[0] - n_mu
    btx = nz.bte[k] if nz.on else btk
    if nz.on:
        btx[:] = btk
        noise_start(k, 0, nz)
    t = 0
    for step in range(n_steps):
        if has_noise:
            encoder_increments(rates[k, step, :n_sens], rates[k, step, n_sens:n_in], dt_n,
                               noise[k, step], inck)
        else:
            encoder_increments(rates[k, step, :n_sens], rates[k, step, n_sens:n_in], dt_n,
                               noise[0, 0], inck)
        pstep = pk[step]
        for m in range(n_mu):
            pstep[m] = 0
        for s in range(substeps):
            if nz.on:
                noise_bias(t, k, k, 0, nz, btk, n_inter, btx)
            network_substep(t, inck, phk, vk, iek, iik, rfk, rek, rik, sk,
                            wk, dk, dmk, btx, pek, pik, thk,
                            decay_e, decay_i, v_reset, n_ref)
            or_motor_pulses(sk, mn0, pstep)
            for q in range(nn):
                ck[q] += sk[q]
            if record:
                for q in range(nn):
                    raster[k, t, q] = sk[q]
            t += 1


@njit(cache=True, error_model="numpy", parallel=True)
def _run_kernel_par(rates, noise, has_noise, record, substeps, dt_n,
                    w, delay, decay_m, bias_term, prop_e, prop_i, theta,
                    decay_e, decay_i, v_reset, n_ref, n_sens, mn0,
                    phase, v, i_e, i_i, refr, ring_e, ring_i, spk, inc,
                    counts, pulses, raster, nz):
    for k in prange(rates.shape[0]):
        _run_one(k, rates, noise, has_noise, record, substeps, dt_n,
                 w, delay, decay_m, bias_term, prop_e, prop_i, theta,
                 decay_e, decay_i, v_reset, n_ref, n_sens, mn0,
                 phase, v, i_e, i_i, refr, ring_e, ring_i, spk, inc,
                 counts, pulses, raster, nz)


@njit(cache=True, error_model="numpy")
def _run_kernel_ser(rates, noise, has_noise, record, substeps, dt_n,
                    w, delay, decay_m, bias_term, prop_e, prop_i, theta,
                    decay_e, decay_i, v_reset, n_ref, n_sens, mn0,
                    phase, v, i_e, i_i, refr, ring_e, ring_i, spk, inc,
                    counts, pulses, raster, nz):
    for k in range(rates.shape[0]):
        _run_one(k, rates, noise, has_noise, record, substeps, dt_n,
                 w, delay, decay_m, bias_term, prop_e, prop_i, theta,
                 decay_e, decay_i, v_reset, n_ref, n_sens, mn0,
                 phase, v, i_e, i_i, refr, ring_e, ring_i, spk, inc,
                 counts, pulses, raster, nz)


def _mn_noise_or_off(mn_noise, net: NetworkArrays):
    if mn_noise is None or not mn_noise.on:
        return no_mn_noise(net.n_post)
    if mn_noise.bte.shape != (net.n_pop, net.n_post) or mn_noise.mn_gain.shape != (net.n_pop, net.n_mu):
        raise ValueError(f"mn_noise was built for other shapes (bte {mn_noise.bte.shape}); "
                         f"expected {(net.n_pop, net.n_post)}")
    return mn_noise


def run_network(net: NetworkArrays, input_rates, noise=None, *, record_spikes: bool = False,
                parallel: bool = True, mn_noise=None) -> NetworkRun:
    """Simulate each network of ``net`` alone (no plant) from given input rates.

    ``input_rates``: ``(n_pop, n_steps, n_in)`` float64 [Hz], held for each
    plant step of ``net.substeps`` sub-steps of ``net.dt_n`` seconds; columns
    are the sensory channels then the command neurons (global order).
    ``noise``: optional ``(n_pop, n_steps, n_in)`` relative rate perturbation
    (:func:`genomes.encoders.draw_encoder_noise` per individual).
    ``parallel``: ``prange`` over individuals (True) or the serial build;
    both give the same bits.  State starts at rest for every individual.
    ``mn_noise``: optional ``genomes.mn_noise.MnNoise`` built for ``n_pop`` pairs
    (individual ``k`` is pair ``k`` of episode 0); None: no motoneuron noise.
    """
    rates = np.ascontiguousarray(input_rates, dtype=np.float64)
    n_pop = net.n_pop
    if rates.ndim != 3 or rates.shape[0] != n_pop or rates.shape[2] != net.n_in:
        raise ValueError(f"input_rates has shape {rates.shape}, expected ({n_pop}, n_steps, {net.n_in})")
    n_steps = rates.shape[1]
    if noise is None:
        noise_a, has_noise = np.zeros((1, 1, net.n_in)), False
    else:
        noise_a = np.ascontiguousarray(noise, dtype=np.float64)
        if noise_a.shape != rates.shape:
            raise ValueError(f"noise has shape {noise_a.shape}, expected {rates.shape}")
        has_noise = True
    st = alloc_state(net, n_pop)
    counts = np.zeros((n_pop, net.n_neurons), dtype=np.int64)
    pulses = np.zeros((n_pop, n_steps, net.n_mu), dtype=np.uint8)
    if record_spikes:
        raster = np.zeros((n_pop, n_steps * net.substeps, net.n_neurons), dtype=np.uint8)
    else:
        raster = np.zeros((1, 1, net.n_neurons), dtype=np.uint8)
    kern = _run_kernel_par if parallel else _run_kernel_ser
    kern(rates, noise_a, has_noise, bool(record_spikes), net.substeps, net.dt_n,
         net.w, net.delay, net.decay_m, net.bias_term, net.prop_e, net.prop_i, net.theta,
         net.decay_e, net.decay_i, net.v_reset, net.n_ref, net.n_sens, net.mn0,
         st.phase, st.v, st.i_e, st.i_i, st.refr, st.ring_e, st.ring_i, st.spk, st.inc,
         counts, pulses, raster, _mn_noise_or_off(mn_noise, net))
    return NetworkRun(counts=counts, pulses=pulses, spikes=raster if record_spikes else None)
