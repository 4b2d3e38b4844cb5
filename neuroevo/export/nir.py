"""Evolved controllers as NIR graphs (the Neuromorphic Intermediate Representation, ``nir`` 1.0).

:func:`controller_to_nir` turns one decoded network (:class:`genomes.network.NetworkArrays`)
into a :class:`nir.NIRGraph`; :func:`genome_to_nir` decodes a genome first;
:func:`write_nir` writes the graph (HDF5, atomically).  ``docs/export.md``
has the mapping table, the derivation of every gain and what importers accept.

Graph (names of the nodes; ``s`` is ``exc`` or ``inh``, ``d`` a delay in sub-steps)::

    input ──> w_s_input_d{d} ──┐                     ┌─> gain_s_inter ──> inter ─┐
                               ├─> delay_s_d{d} ──> syn_s                        │
    inter ──> w_s_inter_d{d} ──┘                     └─> gain_s_motor ──> motor ─┴─> output (motor only)

- ``input``: ``nir.Input`` of the ``n_in`` encoder pulse trains (13 sensory
  channels, then the command population), 1 in a step with a pulse, else 0.
- ``inter``, ``motor``: ``nir.LIF`` (interneurons, motoneurons); ``tau`` =
  tau_m, ``r`` = 1, ``v_leak`` = the bias drive B [mV], ``v_reset``,
  ``v_threshold`` = the float64 just below theta (NIR fires at ``v >
  v_threshold``, the workbench at ``v >= theta``: the same test on doubles).
- ``w_s_src_d{d}``: ``nir.Linear`` ``(n_post, n_src)``, the signed weights [mV]
  of the synapses of type ``s`` (``exc``: w > 0, ``inh``: w < 0) with delay
  ``d``; empty ones are left out.
- ``delay_s_d{d}``: ``nir.Delay`` of ``d * dt`` seconds (every element).
- ``syn_s``: ``nir.LI`` ``(n_post,)``, the synaptic current R*I_s [mV]:
  ``tau`` = tau_s, ``v_leak`` = 0, ``r`` = 1 / (1 - exp(-dt/tau_s)), so one
  step of input ``u`` adds exactly ``u`` (a spike of weight w adds w).
- ``gain_s_inter``, ``gain_s_motor``: ``nir.Linear`` selecting the
  population's rows of ``syn_s`` times the ZOH gain ``g_s = P_s / (1 -
  exp(-dt/tau_m))`` (``P_s`` the exact synaptic propagator of
  :func:`genomes.neurons.lif_propagators`).

Reading (recorded in the metadata): every node advances once per step of
``dt`` with its input held over the step (zero-order hold, exact
exponential), nodes in graph order within a step; the only cycles pass
through Delay nodes of at least one step.  With ``t_ref = 0`` this reading
reproduces :func:`genomes.network.network_substep` up to float rounding
(the NumPy interpreter in ``tests/export/`` checks the spike raster
bit for bit).  An absolute refractory period cannot be expressed in NIR:
:func:`controller_to_nir` warns (:class:`NIRExportWarning`) and records it.

No genomes/ code is re-implemented here: the arrays come from the decoded
network, the gains from its own propagators (``prop_e``, ``decay_m``, ...).
"""

from __future__ import annotations

import json
import math
import os
import tempfile
import warnings
from pathlib import Path
from typing import Any, Mapping

import numpy as np

import nir

from neuroevo.errors import UserError

__all__ = [
    "FORMAT", "FORMAT_VERSION", "NIRExportWarning", "controller_to_nir", "genome_to_nir",
    "write_nir", "zoh_gains", "graph_summary",
]

FORMAT = "neuroevo-controller-nir"
FORMAT_VERSION = 1

SPIKE_CONVENTION = (
    "discrete: a spike is the value 1 in the one step of length dt in which it occurs, 0 in "
    "every other step (input pulses and LIF outputs alike); weights are the jump of the "
    "synaptic current R*I [mV] per spike")
INTEGRATION = "zoh"
INTEGRATION_DETAIL = (
    "every node advances once per step of dt with its input u held constant over the step: "
    "LI/LIF x <- x exp(-dt/tau) + (1 - exp(-dt/tau)) (v_leak + r u) (exact for held input); "
    "LIF then spikes where x > v_threshold and sets x = v_reset there; Linear y = W u; "
    "Delay of tau seconds outputs its input of tau/dt steps earlier; a node's input is the "
    "sum of its predecessors' outputs of the same step, nodes evaluated in graph order "
    "(every cycle passes through a Delay of at least one step)")
INITIAL_STATE = "LIF v = v_reset, LI v = 0, Delay buffers empty (zeros)"
THRESHOLD_RULE = (
    "the workbench fires at v >= theta; v_threshold = nextafter(theta, -inf) (the float64 "
    "just below theta), so NIR's v > v_threshold is the same test in float64; theta is kept "
    "in each LIF node's metadata")
MOTOR_PULSE_RULE = (
    "motor unit m receives a pulse in a plant step iff motoneuron m (output element m) "
    "fired in at least one of the step's sub-steps")


class NIRExportWarning(UserWarning):
    """Something of the controller that the NIR graph cannot hold (e.g. a refractory period)."""


def _arr(x) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(x, dtype=np.float64))


def _js(x: Any) -> str:
    return json.dumps(x, sort_keys=False, allow_nan=False)


def zoh_gains(net, index: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """ZOH gains ``(g_e, g_i)``, each ``(n_post,)`` [-], of individual ``index`` of ``net``.

    The workbench adds ``P_s * I_s`` to the membrane over a sub-step (the exact
    integral of the decaying current); a ZOH reading holds ``I_s`` over the
    step and adds ``(1 - exp(-dt/tau_m)) * g_s * I_s``, so ``g_s = P_s / (1 -
    exp(-dt/tau_m))``.  ``1 - exp(-dt/tau_m)`` is computed as ``-expm1(-dt/tau_m)``,
    the form the workbench's ``bias_term`` uses.
    """
    tau_m = _arr(net.tau_m[index])
    one_minus_d = -np.expm1(-net.dt_n / tau_m)
    return _arr(net.prop_e[index]) / one_minus_d, _arr(net.prop_i[index]) / one_minus_d


def _presynaptic_signs(net, index: int, encoding, genes) -> np.ndarray:
    """``(n_pre,)`` int8: +1 excitatory, -1 inhibitory, 0 mixed or no outgoing synapse.

    Dale's law of the direct encoding: inputs are excitatory, each
    interneuron's sign gene decides (even if all its weights are 0); without
    it the signs are read from the weights.
    """
    w = np.asarray(net.w[index])
    pos, neg = (w > 0).any(axis=1), (w < 0).any(axis=1)
    sign = np.where(pos & ~neg, 1, np.where(neg & ~pos, -1, 0)).astype(np.int8)
    p = getattr(encoding, "params", None)
    if genes is not None and p is not None and getattr(p, "dale", False) and "sign" in getattr(
            encoding, "slices", {}):
        g = np.asarray(genes, dtype=np.float64).reshape(-1)
        sign[: net.n_in] = 1
        sign[net.n_in:] = np.where(g[encoding.slices["sign"]] > 0.0, 1, -1)
    return sign


def _neuron_names(net) -> list[str]:
    from plant.layout import SENSOR_NAMES

    sens = list(SENSOR_NAMES)[: net.n_sens]
    sens += [f"sens{j}" for j in range(len(sens), net.n_sens)]
    return (sens + [f"cmd{c}" for c in range(net.n_cmd)]
            + [f"in{a}" for a in range(net.n_inter)] + [f"mn{m}" for m in range(net.n_mu)])


def _motor_units(net, plant_params) -> list[dict]:
    """One record per motoneuron: the motor unit it drives (name, muscle 1/2, type S/FR/FF)."""
    from neuroevo.sim.episode_trace import default_unit_names

    names = [f"mn{m}" for m in range(net.n_mu)]
    if plant_params is not None:
        types_idx = np.asarray(plant_params.mu_type).tolist()
        muscle = (np.asarray(plant_params.mu_muscle, dtype=np.int64) + 1).tolist()
    else:  # the default plant: 5 S + 2 FR + 1 FF per muscle
        if net.n_mu != 16:
            return [{"motoneuron": n, "output_index": m} for m, n in enumerate(names)]
        types_idx = ([0] * 5 + [1] * 2 + [2]) * 2
        muscle = [1] * 8 + [2] * 8
    type_names = ("S", "FR", "FF")
    types = [type_names[int(t)] for t in types_idx]
    units = default_unit_names(muscle, types)
    return [{"motoneuron": names[m], "output_index": m, "unit": units[m], "muscle": int(muscle[m]),
             "type": types[m]} for m in range(net.n_mu)]


def _encoders(net, task=None, plant_params=None) -> dict:
    from plant.layout import SENSOR_NAMES

    dt_plant = net.dt_n * net.substeps
    enc = {
        "rule": ("phase accumulator per input neuron: phase += rate * dt * (1 + noise); a pulse "
                 "(input value 1) when phase >= 1, then phase -= 1 and phase is capped at 1; "
                 "phase starts at 0; at most one pulse per step (rates saturate at 1/dt)"),
        "rate_update": (f"rates are held for a plant step of {net.substeps} steps "
                        f"({dt_plant!r} s); negative rates count as 0"),
        "sensory": {"channels": list(SENSOR_NAMES)[: net.n_sens],
                    "input_index": list(range(net.n_sens)),
                    "rate": ("the plant's afferent drive [Hz] after the previous plant step "
                             "(plant_init's at the first step), clipped by the plant at rate_max")},
        "command": {"channels": [f"cmd{c}" for c in range(net.n_cmd)],
                    "input_index": list(range(net.n_sens, net.n_in)),
                    "rate": ("rate_c = rate_base + rate_max exp(-(target - center_c)^2 / "
                             "(2 width^2)), target = the task's target angle [rad] of the plant step"),
                    "center_rad": _arr(net.cmd_centers).tolist(), "width_rad": float(net.cmd_width),
                    "rate_max_hz": float(net.cmd_rate_max), "rate_base_hz": float(net.cmd_rate_base)},
        "substeps_per_plant_step": int(net.substeps),
        "plant_dt_s": float(dt_plant),
    }
    if plant_params is not None and hasattr(plant_params, "rate_max_hz"):
        enc["sensory"]["rate_max_hz"] = float(plant_params.rate_max_hz)
    if task is not None:
        enc["noise_sigma"] = float(getattr(task, "encoder_noise_sigma", 0.0))
        enc["noise"] = ("relative rate perturbation sigma * N(0, 1), drawn per plant step and "
                        "input neuron (0: deterministic)")
    return enc


def controller_to_nir(net, *, index: int = 0, encoding=None, genes=None, plant_params=None,
                      task=None, metadata: Mapping[str, Any] | None = None) -> nir.NIRGraph:
    """The NIR graph of individual ``index`` of ``net`` (a :class:`genomes.network.NetworkArrays`).

    ``encoding``, ``genes`` (``(n_genes,)``): optional, for Dale's signs of
    silent interneurons and the encoding's parameters in the metadata;
    ``plant_params`` (``plant.PlantParams``): the motor-unit mapping (default:
    the standard 5 S + 2 FR + 1 FF per muscle); ``task``: for the encoder
    noise in the metadata; ``metadata``: extra JSON-ready entries, stored as
    one JSON string under ``source``.

    Warns :class:`NIRExportWarning` when the network has an absolute refractory
    period (``n_ref > 0``), which NIR cannot express; the graph then runs the
    neurons without it, and the metadata records ``t_ref``.
    """
    if not 0 <= index < net.n_pop:
        raise UserError(f"index {index}: the network population has {net.n_pop} individuals")
    dt = float(net.dt_n)
    n_in, n_inter, n_mu, n_pre, n_post = net.n_in, net.n_inter, net.n_mu, net.n_pre, net.n_post
    w = np.asarray(net.w[index], dtype=np.float64)
    delay = np.asarray(net.delay[index])
    tau_m = _arr(net.tau_m[index])
    bias = _arr(net.bias[index])
    theta = _arr(net.theta[index])
    tau_e = -dt / math.log(net.decay_e)
    tau_i = -dt / math.log(net.decay_i)
    if encoding is not None and hasattr(encoding, "params"):
        # the exact values the encoding decoded from (decay_e = exp(-dt/tau_e))
        tau_e = float(encoding.params.tau_e_ms) * 1e-3
        tau_i = float(encoding.params.tau_i_ms) * 1e-3
    g_e, g_i = zoh_gains(net, index)
    t_ref = net.n_ref * dt
    names = _neuron_names(net)
    inter_names, motor_names = names[n_in:n_in + n_inter], names[n_pre:]

    nodes: dict[str, nir.NIRNode] = {}
    edges: list[tuple[str, str]] = []
    nodes["input"] = nir.Input(input_type={"input": np.array([n_in])},
                               metadata={"names": _js(names[:n_in]),
                                         "meaning": "encoder pulses (1 in a step with a pulse)"})

    def lif(sl, pop_names, what):
        return nir.LIF(tau=tau_m[sl].copy(), r=np.ones(len(pop_names)), v_leak=bias[sl].copy(),
                       v_threshold=np.nextafter(theta[sl], -np.inf),
                       v_reset=np.full(len(pop_names), float(net.v_reset)),
                       metadata={"names": _js(pop_names), "theta": theta[sl].copy(),
                                 "meaning": f"{what}; v [mV] relative to rest, v_leak = bias drive"})

    if n_inter:
        nodes["inter"] = lif(slice(0, n_inter), inter_names, "interneurons")
    nodes["motor"] = lif(slice(n_inter, n_post), motor_names, "motoneurons")

    sources = [("input", slice(0, n_in))] + ([("inter", slice(n_in, n_pre))] if n_inter else [])
    kinds = (("exc", w > 0.0, tau_e, g_e), ("inh", w < 0.0, tau_i, g_i))
    delays_used = sorted(int(d) for d in np.unique(delay[w != 0.0]))
    for s, mask, tau_s, g_s in kinds:
        has_any = False
        for d in delays_used:
            dname = f"delay_{s}_d{d}"
            feeds = []
            for src, sl in sources:
                sel = mask[sl] & (delay[sl] == d)
                if not sel.any():
                    continue
                lname = f"w_{s}_{src}_d{d}"
                nodes[lname] = nir.Linear(
                    weight=np.ascontiguousarray(np.where(sel, w[sl], 0.0).T),
                    metadata={"meaning": f"{'excitatory' if s == 'exc' else 'inhibitory'} "
                                         f"weights [mV] from {src}, delay {d} steps",
                              "delay_steps": d, "n_synapses": int(sel.sum())})
                edges += [(src, lname), (lname, dname)]
                feeds.append(lname)
            if feeds:
                nodes[dname] = nir.Delay(delay=np.full(n_post, d * dt),
                                         metadata={"delay_steps": d})
                edges.append((dname, f"syn_{s}"))
                has_any = True
        if not has_any:
            continue
        decay = math.exp(-dt / tau_s)
        nodes[f"syn_{s}"] = nir.LI(
            tau=np.full(n_post, tau_s), r=np.full(n_post, 1.0 / (-math.expm1(-dt / tau_s))),
            v_leak=np.zeros(n_post),
            metadata={"meaning": f"{'excitatory' if s == 'exc' else 'inhibitory'} synaptic "
                                 "current R*I [mV] of every LIF neuron (interneurons, then "
                                 "motoneurons); r = 1/(1 - exp(-dt/tau)): a spike of weight w adds w",
                      "decay_per_step": decay})
        for pop, lo, n in (("inter", 0, n_inter), ("motor", n_inter, n_mu)):
            if n == 0:
                continue
            gw = np.zeros((n, n_post))
            gw[np.arange(n), lo + np.arange(n)] = g_s[lo:lo + n]
            gname = f"gain_{s}_{pop}"
            nodes[gname] = nir.Linear(
                weight=gw, metadata={"meaning": ("ZOH gain P_s / (1 - exp(-dt/tau_m)) of the "
                                                 f"{pop} rows of syn_{s}")})
            edges += [(f"syn_{s}", gname), (gname, pop)]

    for pop, n in (("inter", n_inter), ("motor", n_mu)):
        if n and not any(b == pop for _, b in edges):
            # a population without synapses: a zero Linear from the input keeps `input` the
            # graph's only root (nir.NIRGraph would otherwise add an Input node of its own)
            nodes[f"w_none_{pop}"] = nir.Linear(weight=np.zeros((n, n_in)),
                                                metadata={"meaning": "no synapses (all zero)"})
            edges += [("input", f"w_none_{pop}"), (f"w_none_{pop}", pop)]

    units = _motor_units(net, plant_params)
    nodes["output"] = nir.Output(
        output_type={"output": np.array([n_mu])},
        metadata={"names": _js(motor_names), "motor_units": _js(units),
                  "meaning": "motoneuron spikes; element m drives motor unit m"})
    edges.append(("motor", "output"))

    sign = _presynaptic_signs(net, index, encoding, genes)
    dale = bool(getattr(getattr(encoding, "params", None), "dale", False))
    noise = getattr(getattr(encoding, "params", None), "has_mn_noise", False)
    exact = net.n_ref == 0 and not noise
    t_ref_cfg = (float(encoding.params.t_ref_ms) * 1e-3
                 if encoding is not None and hasattr(encoding.params, "t_ref_ms") else t_ref)
    meta: dict[str, Any] = {
        "format": FORMAT, "format_version": FORMAT_VERSION,
        "dt": dt, "time_unit": "s", "potential_unit": "mV",
        "spike_convention": SPIKE_CONVENTION,
        "integration": INTEGRATION, "integration_detail": INTEGRATION_DETAIL,
        "initial_state": INITIAL_STATE, "threshold_rule": THRESHOLD_RULE,
        "t_ref": float(t_ref), "t_ref_configured": float(t_ref_cfg), "n_ref": int(net.n_ref),
        "refractory_in_graph": False, "exact": exact,
        "dale": dale, "presynaptic_sign": sign, "presynaptic_names": _js(names[:n_pre]),
        "tau_e": float(tau_e), "tau_i": float(tau_i),
        "encoders": _js(_encoders(net, task, plant_params)),
        "motor_units": _js(units), "motor_pulse_rule": MOTOR_PULSE_RULE,
        "delays_steps": np.asarray(delays_used, dtype=np.int64),
    }
    if encoding is not None and hasattr(encoding, "to_dict"):
        meta["encoding"] = _js({"name": encoding.name, "params": encoding.to_dict()})
    if metadata:
        meta["source"] = _js(dict(metadata))
    if encoding is not None and genes is not None and hasattr(encoding, "order_report"):
        # common_drive: the graph holds the equivalent weights w[j, mn_i] = sign_j g_i d_u[j];
        # the factors (gains, thresholds, beta) are recorded beside it
        meta["common_drive"] = _js(encoding.order_report(genes))
    if noise:
        p = encoding.params
        meta["mn_noise"] = _js({"mn_noise_sigma_mV": p.mn_noise_sigma_mV,
                                "common_noise_sigma_mV": p.common_noise_sigma_mV,
                                "common_noise_band_hz": list(p.common_noise_band_hz)})
        warnings.warn("motoneuron noise (encoding.params mn_noise_sigma_mV / common_noise_sigma_mV): "
                      "NIR has no noise source; the exported graph is the noise-free controller "
                      "(recorded as metadata mn_noise)", NIRExportWarning, stacklevel=2)
    if net.n_ref != 0:
        meta["refractory_note"] = (
            f"the workbench holds V at v_reset for n_ref = {net.n_ref} steps after a spike "
            f"(t_ref = {t_ref!r} s); NIR has no refractory period, so the graph omits it")
        warnings.warn(f"t_ref = {t_ref * 1e3:g} ms: NIR has no refractory period; the exported "
                      f"graph fires without it (recorded as metadata t_ref; evolve with "
                      f"encoding.params.t_ref_ms: 0 for an exact export)",
                      NIRExportWarning, stacklevel=2)
    return nir.NIRGraph(nodes=nodes, edges=edges, metadata=meta)


def genome_to_nir(encoding, genes, *, plant_params=None, task=None,
                  metadata: Mapping[str, Any] | None = None) -> nir.NIRGraph:
    """Decode ``genes`` ``(n_genes,)`` with ``encoding`` and export it (:func:`controller_to_nir`)."""
    g = np.asarray(genes, dtype=np.float64).reshape(-1)
    net = encoding.decode(g[None, :])
    return controller_to_nir(net, index=0, encoding=encoding, genes=g, plant_params=plant_params,
                             task=task, metadata=metadata)


def write_nir(path: str | os.PathLike, graph: nir.NIRGraph) -> Path:
    """Write ``graph`` to ``path`` (``nir.write``, HDF5) through a temp file in the same folder.

    A missing folder or an unwritable path raises :class:`UserError` (one line).
    """
    path = Path(path)
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise UserError(f"{path}: folder {parent} does not exist")
    if path.is_dir():
        raise UserError(f"{path}: is a folder, expected a file name")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=parent)
    os.close(fd)
    try:
        nir.write(tmp, graph)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)   # mkstemp's 0600 would make the export private
        os.replace(tmp, path)
    except OSError as exc:
        raise UserError(f"{path}: cannot write ({exc.strerror or exc})") from None
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def graph_summary(graph: nir.NIRGraph) -> str:
    """One line: node counts by type, edges, exactness."""
    counts: dict[str, int] = {}
    for node in graph.nodes.values():
        counts[type(node).__name__] = counts.get(type(node).__name__, 0) + 1
    kinds = ", ".join(f"{n} {k}" for k, n in sorted(counts.items()))
    m = graph.metadata
    ex = "exact" if bool(m.get("exact")) else f"approximate (t_ref {float(m.get('t_ref', 0)) * 1e3:g} ms omitted)"
    return f"{len(graph.nodes)} nodes ({kinds}), {len(graph.edges)} edges, {ex}"
