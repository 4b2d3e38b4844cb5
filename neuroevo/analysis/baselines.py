"""Hand-wired reference controllers: ``BASELINES = {"size-principle": fn}``.

``BASELINES[name](cfg) -> (n_genes,) genes`` of the experiment's encoding
(``neuroevo baseline NAME EXPERIMENT.yaml --out FILE`` writes them as a genome
file, ``genomes.io``).

``size-principle`` (Henneman 1957; the pool model of Fuglevand, Winter & Patla
1993): one common drive per muscle reaches every motoneuron of that muscle
with the same weight; the motoneurons differ only in their bias, so their
recruitment thresholds rise with the size of the unit they drive (ranked by
nominal C0, ties by index, i.e. S, then FR, then FF), spread exponentially
over the drive range as in Fuglevand et al.; above threshold a unit's rate
rises with the drive (the LIF's rate coding).  The wiring, for the direct
encoding (``genomes/encodings.py``: weights [mV], bias [mV], tau_m [ms],
Dale signs, masks, delays):

- drive of muscle 1 (the flexor, which carries gravity and the ramp's load):
  the stretch afferents of muscle 1, ``II_1`` (length: the limb sagging
  under the load stretches muscle 1) and ``Ia_1`` (length and lengthening
  velocity, for damping), plus a tonic part from the command neurons tuned
  near the target (a feed-forward share for the weight).  A stretch reflex:
  the drive, so the force, grows with the sag, i.e. with the load.
- drive of muscle 2 (the extensor): the same stretch afferents of muscle 1
  at the same weights, and higher biases: a co-contraction that grows with
  the load, so that the ramp recruits muscle 2's units too, in size order,
  over the upper part of the load range (without it muscle 2 would hardly
  fire on a ramp that loads only the flexor).
- every other weight 0 (masks off where there are masks); interneurons get
  the lowest bias and stay silent.

The knobs (``size_principle_genes`` keyword arguments) were tuned by hand on
the ``ramp`` probe (``docs/recruitment.md``, "Reference controller").
"""

from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np

from plant import libm
from neuroevo.errors import UserError

__all__ = ["BASELINES", "DEFAULT_KNOBS", "size_principle", "size_principle_genes", "make_baseline"]


def _neuron_index(encoding) -> dict[str, int]:
    return {n: i for i, n in enumerate(encoding.neuron_names())}


#: default knobs of :func:`size_principle_genes` (tuned on the ramp probe)
DEFAULT_KNOBS: dict = {
    "drive1": {"II_1": 50.0, "Ia_1": 50.0, "Ib_1": 20.0, "cmd": 30.0},
    "drive2": {"II_1": 20.0},
    "tau_m_ms": 20.0,
    "bias_first_mv": (15.0, 10.0),
    "span_mv": (25.0, 20.0),
    "drive_range": 8.0,
    "cmd_profile": "near90",
}


def size_principle_genes(encoding, plant_params, **knobs) -> np.ndarray:
    """``(n_genes,)`` genes of the size-principle pool for the direct encoding.

    Knobs (defaults :data:`DEFAULT_KNOBS`):
    drive1, drive2: the common drive of muscle 1 / muscle 2: weight [mV] from
    each input channel (``"II_1"``, ``"Ia_1"``, ``"Ib_1"``, ... any sensory
    name; ``"cmd"``: the two command neurons tuned nearest 90 deg) to every
    motoneuron of that muscle.
    tau_m_ms: motoneuron membrane time constant [ms].
    bias_first_mv: per muscle, the bias [mV] of the first-recruited (smallest)
    unit; span_mv: per muscle, how much more threshold drive [mV] the last
    (largest) unit needs; drive_range: shape of the spread, exponential in
    rank (Fuglevand et al. 1993: thresholds ``d0 * drive_range ** frac``
    rescaled to [d0, d0 + span]).
    cmd_profile: which command neurons the ``"cmd"`` weight reaches:
    ``"near90"`` (the two tuned nearest 90 deg, weight 1 each) or ``"sin"``
    (every one, weighted by the sine of its preferred angle, like the
    weight's torque; tried: better at 90 deg, not at 60 deg, order on the
    probe closer to the test's limits, so not the default).
    """
    k = {**DEFAULT_KNOBS, **knobs}
    unknown = set(knobs) - set(DEFAULT_KNOBS)
    if unknown:
        raise TypeError(f"size_principle_genes: unknown knobs {sorted(unknown)}")
    if getattr(encoding, "name", None) != "direct":
        raise UserError(f"baseline size-principle: written for the direct encoding, not "
                        f"{getattr(encoding, 'name', encoding)!r}")
    p = encoding.params
    if not p.input_to_motor:
        raise UserError("baseline size-principle: needs encoding.input_to_motor: true "
                        "(afferent -> motoneuron paths)")
    n_mu = encoding.n_mu
    c0 = np.asarray(plant_params.mu_c0_gf, dtype=np.float64)
    mus = np.asarray(plant_params.mu_muscle, dtype=np.int64)
    mus = mus + 1 if mus.min() == 0 else mus
    if c0.shape != (n_mu,):
        raise UserError(f"baseline size-principle: {n_mu} motoneurons but {c0.size} motor units")
    genes = np.zeros(encoding.n_genes)
    sl = encoding.slices
    names = _neuron_index(encoding)
    ni, n_in = encoding.n_inter, encoding.n_in
    # biases: interneurons silent; motoneurons by size rank within their muscle
    bias = np.full(encoding.n_post, p.bias_min_mv)
    theta = p.theta_mv
    dr = float(k["drive_range"])
    for m in (1, 2):
        idx = np.flatnonzero(mus == m)
        order = idx[np.lexsort((idx, c0[idx]))]
        frac = np.arange(order.size) / max(order.size - 1, 1)
        d0 = theta - k["bias_first_mv"][m - 1]
        shape = (libm.pow(dr, frac) - 1.0) / (dr - 1.0) if dr != 1.0 else frac
        bias[ni + order] = theta - (d0 + k["span_mv"][m - 1] * shape)
    genes[sl["bias"]] = np.clip(bias, p.bias_min_mv, p.bias_max_mv)
    tau = np.full(encoding.n_post, p.tau_m_max_ms)
    tau[ni:] = k["tau_m_ms"]
    genes[sl["tau_m"]] = np.clip(tau, p.tau_m_min_ms, p.tau_m_max_ms)
    if p.dale and "sign" in sl:
        genes[sl["sign"]] = 1.0
    # weights: (pre neuron, muscle) -> weight
    centers = np.linspace(0.0, np.pi, p.n_cmd) if p.n_cmd > 1 else np.full(1, np.pi / 2)
    if k["cmd_profile"] == "sin":       # each command neuron by sin(its preferred angle)
        cmd_w = {encoding.n_sens + c: math.sin(float(centers[c])) for c in range(p.n_cmd)}
    elif k["cmd_profile"] == "near90":  # the two tuned nearest 90 deg
        cmd_w = {encoding.n_sens + int(c): 1.0
                 for c in np.argsort(np.abs(centers - np.pi / 2), kind="stable")[:2]}
    else:
        raise ValueError(f"cmd_profile: 'near90' or 'sin', got {k['cmd_profile']!r}")
    src: dict[tuple[int, int], float] = {}
    for m, drive in ((1, k["drive1"]), (2, k["drive2"])):
        for ch, wv in drive.items():
            for pre, scale in (cmd_w.items() if ch == "cmd" else [(names[ch], 1.0)]):
                src[(pre, m)] = float(wv) * scale
    w = np.zeros(encoding.n_conn)
    for c in range(encoding.n_conn):
        post, pre = int(encoding.post_idx[c]), int(encoding.pre_idx[c])
        if post >= ni and pre < n_in:
            w[c] = src.get((pre, int(mus[post - ni])), 0.0)
    lo = 0.0 if p.dale else -p.w_max_mv
    genes[sl["w"]] = np.clip(w, lo, p.w_max_mv)
    if "mask" in sl:
        genes[sl["mask"]] = np.where(w != 0.0, 1.0, -1.0)
    if "delay" in sl:
        genes[sl["delay"]] = float(p.delay_substeps)
    return genes


def size_principle(cfg) -> np.ndarray:
    """The size-principle reference controller for experiment ``cfg`` (module docstring)."""
    from neuroevo.config import resolve_encoding, resolve_plant

    plant_params = resolve_plant(cfg)
    encoding = resolve_encoding(cfg, plant_params)
    return size_principle_genes(encoding, plant_params)


#: name -> ``fn(cfg) -> (n_genes,) genes``
BASELINES: dict[str, Callable[[Any], np.ndarray]] = {"size-principle": size_principle}


def make_baseline(name: str, cfg) -> np.ndarray:
    """``BASELINES[name](cfg)``; an unknown name raises :class:`UserError`."""
    if name not in BASELINES:
        raise UserError(f"unknown baseline {name!r} (known: {', '.join(sorted(BASELINES))})")
    return BASELINES[name](cfg)
