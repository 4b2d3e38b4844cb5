"""Genome encodings: gene vectors -> :class:`genomes.network.NetworkArrays`.

An encoding is a class registered in :data:`ENCODINGS` (name -> class) with

- ``name`` (class attribute) and ``Params`` (a pydantic model, extra keys
  forbidden, frozen) holding its parameters;
- ``params``, ``n_genes``, ``lower``, ``upper`` (``(n_genes,)`` float64 bounds);
- ``gene_names() -> list[str]`` (length ``n_genes``);
- ``decode(genes (n_pop, n_genes) float64) -> NetworkArrays`` (vectorised);
- ``random_genomes(rng, n) -> (n, n_genes)`` uniform within the bounds;
- ``to_dict()`` (JSON-ready parameters) and ``from_dict(d)``.

:func:`make_encoding` builds one by name; callers (evaluate, evolve, genome
files) never name a concrete class, so a topology-evolving encoding can be
added to the registry later without touching them.

The direct encoding (``"direct"``) is a fixed template (docs/controllers.md):

- connections: sensory + command -> interneurons; interneurons ->
  interneurons (recurrent, no autapses; ``recurrent``); sensory + command +
  interneurons -> motoneurons (``input_to_motor`` switches the direct reflex
  paths from the inputs).
- gene blocks, in this order: weights (one per template connection, ordered
  by postsynaptic neuron then presynaptic neuron) [mV]; bias per LIF neuron
  [mV]; membrane time constant per LIF neuron [ms]; with ``dale``: a sign per
  interneuron (> 0 excitatory; sensory and command neurons are always
  excitatory) and weights are magnitudes in [0, w_max]; with ``masks``: a
  mask per connection (> 0: the connection exists); with ``evolve_delays``:
  a delay per connection [sub-steps], rounded to an integer in 1..max_delay.
- genes outside ``[lower, upper]`` are clipped at decode (so any real vector
  is a valid genome, as mutation operators without bounds produce); NaN
  genes are refused (ValueError).
"""

from __future__ import annotations

import math
from typing import Any, ClassVar, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from genomes.mn_noise import NoiseParams
from genomes.network import NetworkArrays, build_network_arrays
from plant.errors import UserError
from plant.layout import N_SENS, SENSOR_NAMES
from plant.params import PlantParams

__all__ = ["DirectEncodingParams", "DirectEncoding", "CommonDriveParams", "CommonDriveEncoding",
           "ENCODINGS", "make_encoding", "encoding_from_dict", "seed_pool_units"]


class DirectEncodingParams(NoiseParams):
    """Parameters of the direct encoding (times in ms, potentials in mV, rates in Hz);
    the motoneuron-noise keys are :class:`genomes.mn_noise.NoiseParams`'s."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    n_cmd: int = Field(6, ge=1, le=64, description="command neurons (Gaussian tuning over [0, pi])")
    n_inter: int = Field(16, ge=0, le=1024, description="recurrent interneurons")
    n_mu: int = Field(16, ge=1, le=1024, description="motoneurons = motor units of the plant")
    dale: bool = Field(True, description="one sign per presynaptic neuron (Dale's law); weights are magnitudes")
    masks: bool = Field(False, description="connection-mask genes (> 0: the connection exists)")
    recurrent: bool = Field(True, description="interneuron -> interneuron connections")
    input_to_motor: bool = Field(True, description="direct sensory/command -> motoneuron paths (reflexes)")
    evolve_delays: bool = Field(False, description="one delay gene per connection")
    max_delay: int = Field(5, ge=1, le=100, description="largest synaptic delay [sub-steps]")
    delay_substeps: int = Field(1, ge=1, le=100, description="template delay when delays are not evolved [sub-steps]")
    substeps: int = Field(10, ge=1, le=1000, description="neural sub-steps per plant step")
    dt_n_ms: float = Field(1.0, gt=0.0, le=100.0, description="neural sub-step [ms]")
    tau_e_ms: float = Field(5.0, gt=0.0, description="excitatory synaptic time constant [ms]")
    tau_i_ms: float = Field(10.0, gt=0.0, description="inhibitory synaptic time constant [ms]")
    t_ref_ms: float = Field(2.0, ge=0.0, description="absolute refractory period [ms]; 0: none, "
                            "so that a NIR export (neuroevo export) is exact")
    theta_mv: float = Field(20.0, gt=0.0, description="threshold above rest [mV]")
    v_reset_mv: float = Field(0.0, description="reset potential [mV]")
    w_max_mv: float = Field(50.0, gt=0.0, description="largest weight magnitude [mV jump of R*I]")
    bias_min_mv: float = Field(-10.0, description="bias drive lower bound [mV]")
    bias_max_mv: float = Field(30.0, description="bias drive upper bound [mV]")
    tau_m_min_ms: float = Field(5.0, gt=0.0, description="membrane time constant lower bound [ms]")
    tau_m_max_ms: float = Field(50.0, gt=0.0, description="membrane time constant upper bound [ms]")
    cmd_rate_max_hz: float = Field(100.0, ge=0.0, description="command tuning-curve peak rate [Hz]")
    cmd_rate_base_hz: float = Field(0.0, ge=0.0, description="command baseline rate [Hz]")
    cmd_width_deg: float | None = Field(None, gt=0.0, description="tuning s.d. [deg]; default: centre spacing")

    @model_validator(mode="after")
    def _check(self):
        if self.bias_min_mv >= self.bias_max_mv:
            raise ValueError("bias_min_mv must be < bias_max_mv")
        if self.tau_m_min_ms >= self.tau_m_max_ms:
            raise ValueError("tau_m_min_ms must be < tau_m_max_ms")
        if self.delay_substeps > self.max_delay:
            raise ValueError("delay_substeps must be <= max_delay")
        if self.v_reset_mv >= self.theta_mv:
            raise ValueError("v_reset_mv must be < theta_mv")
        return self


def _resolve_params(model: type[BaseModel], params: BaseModel | None, overrides: dict) -> BaseModel:
    """``params`` with ``overrides`` applied; a new ``model(**overrides)`` when ``params`` is None."""
    if params is None:
        return model(**overrides)
    if overrides:
        return model(**{**params.model_dump(), **overrides})
    return params


def _set_layer_sizes(enc: Any, p: BaseModel) -> None:
    """The neuron counts of a network encoding: sensory, command, inter- and motoneurons,
    ``n_in`` (inputs), ``n_pre`` (inputs + interneurons), ``n_post`` (LIF neurons)."""
    enc.n_sens, enc.n_cmd, enc.n_inter, enc.n_mu = N_SENS, p.n_cmd, p.n_inter, p.n_mu
    enc.n_in = enc.n_sens + enc.n_cmd
    enc.n_pre = enc.n_in + enc.n_inter
    enc.n_post = enc.n_inter + enc.n_mu


def _set_gene_layout(enc: Any, blocks: list[tuple[str, int, float, float]]) -> None:
    """``enc.slices`` (gene block name -> slice), ``n_genes`` and the read-only ``(n_genes,)``
    bounds ``lower``/``upper`` of ``blocks`` ``(name, size, lower, upper)``, in order."""
    enc.slices = {}
    lo, hi, start = [], [], 0
    for name, size, a, b in blocks:
        enc.slices[name] = slice(start, start + size)
        lo.append(np.full(size, a))
        hi.append(np.full(size, b))
        start += size
    enc.n_genes = start
    enc.lower = np.concatenate(lo).astype(np.float64)
    enc.upper = np.concatenate(hi).astype(np.float64)
    enc.lower.flags.writeable = False
    enc.upper.flags.writeable = False


class DirectEncoding:
    """Fixed-topology direct encoding (see module docstring for the gene layout).

    ``DirectEncoding(params=None, **overrides)``; ``conn`` is the template,
    ``(n_pre, n_post)`` bool.
    """

    name: ClassVar[str] = "direct"
    Params: ClassVar[type[BaseModel]] = DirectEncodingParams

    def __init__(self, params: DirectEncodingParams | None = None, **overrides: Any):
        self.params = p = _resolve_params(DirectEncodingParams, params, overrides)
        _set_layer_sizes(self, p)
        conn = np.zeros((self.n_pre, self.n_post), dtype=bool)
        ni = self.n_inter
        conn[: self.n_in, :ni] = True
        if p.recurrent and ni:
            conn[self.n_in:, :ni] = ~np.eye(ni, dtype=bool)
        if p.input_to_motor:
            conn[: self.n_in, ni:] = True
        conn[self.n_in:, ni:] = True
        self.conn = conn
        # connection order: by post, then pre
        post_idx, pre_idx = np.nonzero(conn.T)
        self.pre_idx = pre_idx.astype(np.intp)
        self.post_idx = post_idx.astype(np.intp)
        n_conn = pre_idx.size
        self.n_conn = n_conn
        blocks = []  # (name, size, lower, upper)
        wlo = 0.0 if p.dale else -p.w_max_mv
        blocks.append(("w", n_conn, wlo, p.w_max_mv))
        blocks.append(("bias", self.n_post, p.bias_min_mv, p.bias_max_mv))
        blocks.append(("tau_m", self.n_post, p.tau_m_min_ms, p.tau_m_max_ms))
        if p.dale:
            blocks.append(("sign", ni, -1.0, 1.0))
        if p.masks:
            blocks.append(("mask", n_conn, -1.0, 1.0))
        if p.evolve_delays:
            blocks.append(("delay", n_conn, 0.5, p.max_delay + 0.5))
        _set_gene_layout(self, blocks)

    # ---- names -------------------------------------------------------------
    def neuron_names(self) -> list[str]:
        """Names of all neurons in global order."""
        return (list(SENSOR_NAMES) + [f"cmd{c}" for c in range(self.n_cmd)]
                + [f"in{a}" for a in range(self.n_inter)] + [f"mn{m}" for m in range(self.n_mu)])

    def gene_names(self) -> list[str]:
        """One name per gene, e.g. ``w[Ia_1->mn0]``, ``bias[in3]``, ``sign[in0]``."""
        nn = self.neuron_names()
        post_names = nn[self.n_in:]
        conns = [f"{nn[j]}->{post_names[i]}" for j, i in zip(self.pre_idx, self.post_idx)]
        out: list[str] = []
        for name in self.slices:
            if name in ("w", "mask", "delay"):
                out += [f"{name}[{c}]" for c in conns]
            elif name in ("bias", "tau_m"):
                out += [f"{name}[{n}]" for n in post_names]
            elif name == "sign":
                out += [f"sign[in{a}]" for a in range(self.n_inter)]
        return out

    def unit_gene_index(self) -> np.ndarray:
        """``(n_mu, k)`` int64: row ``u`` the gene indices of the motoneuron driving motor unit
        ``u`` (``mn{u}``), in one template order shared by every row: its incoming weights
        (and masks and delays when evolved), its bias, its membrane time constant.  A
        motoneuron has no outgoing synapse, so moving row ``u``'s genes to row ``v``'s slots
        moves that motoneuron to unit ``v`` and leaves the rest of the network as it was
        (``neuroevo.analysis.analyze``: the reassignment and shuffle tests)."""
        ni = self.n_inter
        cols = []
        for name, sl in self.slices.items():
            if name in ("w", "mask", "delay"):
                cols.append(np.stack([sl.start + np.flatnonzero(self.post_idx == ni + m)
                                      for m in range(self.n_mu)]))
            elif name in ("bias", "tau_m"):
                cols.append(sl.start + ni + np.arange(self.n_mu)[:, None])
        return np.ascontiguousarray(np.concatenate(cols, axis=1), dtype=np.int64)

    # ---- genomes -----------------------------------------------------------
    def random_genomes(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``(n, n_genes)`` float64 drawn uniformly within ``[lower, upper]``."""
        return self.lower + (self.upper - self.lower) * rng.random((int(n), self.n_genes))

    def clip(self, genes: np.ndarray) -> np.ndarray:
        """Genes clipped to the bounds (a new array, same shape)."""
        return np.clip(genes, self.lower, self.upper)

    def decode(self, genes) -> NetworkArrays:
        """Decode ``genes`` ``(n_pop, n_genes)`` (or ``(n_genes,)``) into networks.

        Vectorised over the population (no Python loop over individuals);
        genes are clipped to the bounds first; NaN genes raise ValueError.
        """
        g = np.asarray(genes, dtype=np.float64)
        if g.ndim == 1:
            g = g[None, :]
        if g.ndim != 2 or g.shape[1] != self.n_genes:
            raise ValueError(f"genes have shape {np.shape(genes)}, expected (n_pop, {self.n_genes})")
        if np.isnan(g).any():
            rows = np.nonzero(np.isnan(g).any(axis=1))[0]
            raise ValueError(f"genes contain NaN (rows {rows[:5].tolist()})")
        g = np.clip(g, self.lower, self.upper)
        p, n_pop, sl = self.params, g.shape[0], self.slices
        vals = g[:, sl["w"]]
        if p.masks:
            vals = vals * (g[:, sl["mask"]] > 0.0)
        if p.dale:
            sign_pre = np.ones((n_pop, self.n_pre))
            sign_pre[:, self.n_in:] = np.where(g[:, sl["sign"]] > 0.0, 1.0, -1.0)
            vals = vals * sign_pre[:, self.pre_idx]
        w = np.zeros((n_pop, self.n_pre, self.n_post))
        w[:, self.pre_idx, self.post_idx] = vals
        if p.evolve_delays:
            delay = np.ones((n_pop, self.n_pre, self.n_post), dtype=np.int32)
            d = np.clip(np.rint(g[:, sl["delay"]]), 1, p.max_delay).astype(np.int32)
            delay[:, self.pre_idx, self.post_idx] = d
        else:
            delay = np.full((n_pop, self.n_pre, self.n_post), p.delay_substeps, dtype=np.int32)
        width = None if p.cmd_width_deg is None else math.radians(p.cmd_width_deg)
        return build_network_arrays(
            w, delay, g[:, sl["bias"]], g[:, sl["tau_m"]] * 1e-3, p.theta_mv,
            n_sens=self.n_sens, n_cmd=self.n_cmd, n_inter=self.n_inter, n_mu=self.n_mu,
            tau_e=p.tau_e_ms * 1e-3, tau_i=p.tau_i_ms * 1e-3, t_ref=p.t_ref_ms * 1e-3,
            v_reset=p.v_reset_mv, dt_n=p.dt_n_ms * 1e-3, substeps=p.substeps,
            max_delay=p.max_delay, cmd_width=width,
            cmd_rate_max=p.cmd_rate_max_hz, cmd_rate_base=p.cmd_rate_base_hz,
        )

    # ---- parameters ----------------------------------------------------------
    def to_dict(self) -> dict:
        """JSON-ready parameters (every key, defaults included)."""
        return self.params.model_dump(mode="json")

    @classmethod
    def from_dict(cls, d: dict) -> "DirectEncoding":
        """Inverse of :meth:`to_dict`; unknown keys or bad values raise pydantic's ValidationError."""
        return cls(cls.Params.model_validate(d))

    def __eq__(self, other) -> bool:
        return type(self) is type(other) and self.params == other.params

    def __hash__(self) -> int:
        return hash((self.name, self.params))

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.params!r})"


def seed_pool_units() -> tuple[np.ndarray, np.ndarray]:
    """``(sizes, muscle)`` of the default plant's units: nominal C0 [gf] and muscle (0, 1), ``(n_mu,)``."""

    p = PlantParams()
    return (np.array(p.mu_c0_gf, dtype=np.float64), np.array(p.mu_muscle, dtype=np.int64))


class CommonDriveParams(DirectEncodingParams):
    """Parameters of the common-drive encoding: the direct encoding's (without ``masks``
    and ``evolve_delays``) and the motoneuron layer's (thresholds and gains in mV)."""

    order: Literal["free", "sized"] = Field(
        "free", description="free: a threshold gene per motoneuron; sized: threshold_i = "
                            "theta0 (P_i / P_min)^beta with theta0 and beta genes per muscle")
    gain_max: float = Field(1.0, gt=0.0, le=100.0, description="motoneuron gain genes lie in [0, gain_max]")
    threshold_min_mv: float = Field(-10.0, description="free: threshold gene lower bound [mV of drive]")
    threshold_max_mv: float = Field(30.0, description="free: threshold gene upper bound [mV of drive]")
    theta0_min_mv: float = Field(0.0, description="sized: theta0 gene lower bound [mV of drive]")
    theta0_max_mv: float = Field(30.0, description="sized: theta0 gene upper bound [mV of drive]")
    beta_min: float = Field(-1.0, ge=-10.0, le=10.0, description="sized: beta gene lower bound")
    beta_max: float = Field(1.0, ge=-10.0, le=10.0, description="sized: beta gene upper bound")
    unit_sizes: list[float] | None = Field(
        None, description="size P_i of each motor unit (nominal C0 [gf]), n_mu values > 0; "
                          "null: the default plant's (seed pool)")
    unit_muscle: list[int] | None = Field(
        None, description="muscle (1 or 2) of each motor unit, n_mu values; null: the default plant's")

    @model_validator(mode="after")
    def _check_cd(self):
        if self.masks:
            raise ValueError("masks: the common_drive encoding has no connection masks")
        if self.evolve_delays:
            raise ValueError("evolve_delays: the common_drive encoding does not evolve delays")
        if self.threshold_min_mv >= self.threshold_max_mv:
            raise ValueError("threshold_min_mv must be < threshold_max_mv")
        if self.theta0_min_mv >= self.theta0_max_mv:
            raise ValueError("theta0_min_mv must be < theta0_max_mv")
        if self.beta_min >= self.beta_max:
            raise ValueError("beta_min must be < beta_max")
        for key in ("unit_sizes", "unit_muscle"):
            v = getattr(self, key)
            if v is not None and len(v) != self.n_mu:
                raise ValueError(f"{key}: expected n_mu = {self.n_mu} values, got {len(v)}")
        if self.unit_sizes is not None and not all(math.isfinite(x) and x > 0 for x in self.unit_sizes):
            raise ValueError("unit_sizes: every size must be finite and > 0")
        if self.unit_muscle is not None and not set(self.unit_muscle) <= {1, 2}:
            raise ValueError("unit_muscle: every entry must be 1 or 2")
        return self


class CommonDriveEncoding(DirectEncoding):
    """The common-drive encoding (``"common_drive"``): one shared drive per muscle.

    The interneurons are wired as in the direct encoding (inputs -> interneurons,
    recurrent interneurons, the same ``w``, ``bias``, ``tau_m``, ``sign`` genes for
    them).  The motoneurons of muscle ``u`` share one input weight vector ``d_u``
    (the common drive, De Luca & Erim 1994) over the presynaptic neurons (inputs and
    interneurons with ``input_to_motor``, else the interneurons only); motoneuron ``i``
    has its own gain ``g_i`` and threshold ``T_i`` [mV of drive]; the motoneurons of a
    muscle share one membrane time constant gene.  Decoded into the network arrays as
    ``w[j, mn_i] = sign_j g_i d_u[j]`` and ``bias[mn_i] = theta - T_i``: motoneuron
    ``i`` is recruited when its share ``g_i D`` of the drive reaches ``T_i``.

    ``order: free``: a ``T_i`` gene per motoneuron.  ``order: sized``: ``T_i = theta0_u
    (P_i / P_min,u)^beta_u`` with genes ``theta0_u``, ``beta_u`` per muscle, ``P_i``
    the unit's size (``unit_sizes``, default the default plant's nominal C0) and
    ``P_min,u`` the smallest in its muscle: with equal gains beta > 0 recruits in size
    order, beta = 0 together, beta < 0 reversed (Henneman's size principle as a gene).

    Gene blocks in order: ``w`` (interneuron inputs, by post then pre), ``drive`` (per
    muscle, then presynaptic neuron), ``bias`` (interneurons), ``tau_m`` (interneurons,
    then one per muscle), ``sign`` (dale, per interneuron), ``gain`` (per motoneuron),
    then ``threshold`` (per motoneuron; free) or ``theta0``, ``beta`` (per muscle; sized).
    """

    name: ClassVar[str] = "common_drive"
    Params: ClassVar[type[BaseModel]] = CommonDriveParams

    def __init__(self, params: CommonDriveParams | None = None, **overrides: Any):
        self.params = p = _resolve_params(CommonDriveParams, params, overrides)
        _set_layer_sizes(self, p)
        ni = self.n_inter
        sizes, muscle = None, None
        if p.unit_sizes is None or p.unit_muscle is None:
            seed_sizes, seed_muscle = seed_pool_units()
            if seed_sizes.size == p.n_mu:
                sizes, muscle = seed_sizes, seed_muscle
            elif p.n_mu % 2 == 0:
                sizes = np.ones(p.n_mu)
                muscle = np.repeat([0, 1], p.n_mu // 2)
            else:
                raise ValueError(f"unit_muscle: n_mu = {p.n_mu} is not the default plant's "
                                 f"{seed_sizes.size} units; give unit_sizes and unit_muscle")
        self.unit_sizes = (np.array(p.unit_sizes, dtype=np.float64) if p.unit_sizes is not None
                           else np.asarray(sizes, dtype=np.float64))
        self.unit_muscle = (np.array(p.unit_muscle, dtype=np.int64) - 1 if p.unit_muscle is not None
                            else np.asarray(muscle, dtype=np.int64))
        self.unit_sizes.flags.writeable = False
        self.unit_muscle.flags.writeable = False
        self.n_mus = 2
        # interneuron template (the direct encoding's, motoneuron columns empty)
        conn = np.zeros((self.n_pre, self.n_post), dtype=bool)
        conn[: self.n_in, :ni] = True
        if p.recurrent and ni:
            conn[self.n_in:, :ni] = ~np.eye(ni, dtype=bool)
        self.conn = conn
        post_idx, pre_idx = np.nonzero(conn.T)
        self.pre_idx = pre_idx.astype(np.intp)
        self.post_idx = post_idx.astype(np.intp)
        self.n_conn = pre_idx.size
        #: presynaptic neurons of the drive (global indices)
        self.drive_src = (np.arange(self.n_pre) if p.input_to_motor
                          else np.arange(self.n_in, self.n_pre)).astype(np.intp)
        n_src = self.drive_src.size
        wlo = 0.0 if p.dale else -p.w_max_mv
        blocks = [("w", self.n_conn, wlo, p.w_max_mv),
                  ("drive", self.n_mus * n_src, wlo, p.w_max_mv),
                  ("bias", ni, p.bias_min_mv, p.bias_max_mv),
                  ("tau_m", ni + self.n_mus, p.tau_m_min_ms, p.tau_m_max_ms)]
        if p.dale:
            blocks.append(("sign", ni, -1.0, 1.0))
        blocks.append(("gain", self.n_mu, 0.0, p.gain_max))
        if p.order == "free":
            blocks.append(("threshold", self.n_mu, p.threshold_min_mv, p.threshold_max_mv))
        else:
            blocks.append(("theta0", self.n_mus, p.theta0_min_mv, p.theta0_max_mv))
            blocks.append(("beta", self.n_mus, p.beta_min, p.beta_max))
        _set_gene_layout(self, blocks)

    # ---- names -------------------------------------------------------------
    def gene_names(self) -> list[str]:
        """One name per gene, e.g. ``w[Ia_1->in0]``, ``drive[m1<-in3]``, ``gain[mn2]``, ``beta[m1]``."""
        nn = self.neuron_names()
        post_names = nn[self.n_in:]
        out: list[str] = []
        for name in self.slices:
            if name == "w":
                out += [f"w[{nn[j]}->{post_names[i]}]" for j, i in zip(self.pre_idx, self.post_idx)]
            elif name == "drive":
                out += [f"drive[m{u + 1}<-{nn[j]}]" for u in range(self.n_mus) for j in self.drive_src]
            elif name == "bias":
                out += [f"bias[in{a}]" for a in range(self.n_inter)]
            elif name == "tau_m":
                out += [f"tau_m[in{a}]" for a in range(self.n_inter)]
                out += [f"tau_m[m{u + 1}]" for u in range(self.n_mus)]
            elif name == "sign":
                out += [f"sign[in{a}]" for a in range(self.n_inter)]
            elif name in ("gain", "threshold"):
                out += [f"{name}[mn{m}]" for m in range(self.n_mu)]
            elif name in ("theta0", "beta"):
                out += [f"{name}[m{u + 1}]" for u in range(self.n_mus)]
        return out

    def unit_gene_index(self, plant_params_or_n_units=None) -> np.ndarray:
        """``(n_mu, k)`` int64: row ``u`` the genes of the motoneuron of motor unit ``u``.

        ``free``: its gain and threshold genes (k = 2); ``sized``: its gain gene (k = 1; the
        thresholds follow the unit's size).  Permuting rows within a muscle reassigns the
        motoneurons (the shuffle test of ``neuroevo analyze``).  The argument, if given
        (a number of units or an object with ``n_mu``), must match ``n_mu``.
        """
        a = plant_params_or_n_units
        if a is not None:
            n = int(getattr(a, "n_mu", a))
            if n != self.n_mu:
                raise ValueError(f"unit_gene_index: {n} motor units, the encoding has {self.n_mu} motoneurons")
        m = np.arange(self.n_mu)
        cols = [self.slices["gain"].start + m]
        if self.params.order == "free":
            cols.append(self.slices["threshold"].start + m)
        return np.ascontiguousarray(np.stack(cols, axis=1), dtype=np.int64)

    def motoneuron_gene_index(self, assign) -> np.ndarray:
        """``(n_genes,)`` int64 ``idx`` with ``new_genes = old_genes[idx]``: the motoneuron that
        drove unit ``i`` drives unit ``assign[i]`` (its :meth:`unit_gene_index` genes move; for
        ``sized`` the thresholds stay with the units' sizes).  ``assign``: a permutation of
        ``0..n_mu-1`` (``neuroevo analyze``'s reassignment)."""
        U = self.unit_gene_index()
        a = np.asarray(assign, dtype=np.int64)
        if a.shape != (self.n_mu,) or not np.array_equal(np.sort(a), np.arange(self.n_mu)):
            raise ValueError(f"assign must be a permutation of 0..{self.n_mu - 1}, got {a.tolist()}")
        idx = np.arange(self.n_genes, dtype=np.int64)
        idx[U[a]] = U
        return idx

    def thresholds(self, genes) -> np.ndarray:
        """``(n_pop, n_mu)`` motoneuron thresholds T_i [mV of drive] of ``genes`` (clipped)."""
        g = np.clip(np.atleast_2d(np.asarray(genes, dtype=np.float64)), self.lower, self.upper)
        if self.params.order == "free":
            return g[:, self.slices["threshold"]].copy()
        theta0 = g[:, self.slices["theta0"]][:, self.unit_muscle]
        beta = g[:, self.slices["beta"]][:, self.unit_muscle]
        p_min = np.array([self.unit_sizes[self.unit_muscle == u].min() if np.any(self.unit_muscle == u)
                          else 1.0 for u in range(self.n_mus)])
        ratio = self.unit_sizes / p_min[self.unit_muscle]
        return theta0 * np.power(ratio[None, :], beta)

    def order_report(self, genes) -> dict:
        """What the genome says of the recruitment order, per muscle (JSON-ready):
        ``order`` and, for ``sized``, ``beta`` and ``theta0_mv`` per muscle
        (``beta > 0``: size order, ``= 0``: simultaneous onset, ``< 0``: reversed)."""
        g = np.clip(np.asarray(genes, dtype=np.float64).reshape(-1), self.lower, self.upper)
        out: dict = {"encoding": self.name, "order": self.params.order}
        if self.params.order == "sized":
            out["beta"] = {f"muscle{u + 1}": float(g[self.slices["beta"]][u]) for u in range(self.n_mus)}
            out["theta0_mv"] = {f"muscle{u + 1}": float(g[self.slices["theta0"]][u])
                                for u in range(self.n_mus)}
        thr = self.thresholds(g)[0]
        out["threshold_mv"] = thr.tolist()
        out["gain"] = g[self.slices["gain"]].tolist()
        return out

    def check_plant(self, plant_params) -> None:
        """``UserError`` (one line naming the key) when the units' sizes or muscles differ from the plant's."""
        c0 = np.asarray(plant_params.mu_c0_gf, dtype=np.float64)
        mus = np.asarray(plant_params.mu_muscle, dtype=np.int64)
        if c0.shape != (self.n_mu,):
            return  # n_mu is checked where the encoding meets the plant
        if not np.array_equal(mus, self.unit_muscle):
            raise UserError(f"encoding.params.unit_muscle: the plant's units belong to muscles "
                            f"{(mus + 1).tolist()}, the encoding has {(self.unit_muscle + 1).tolist()}")
        if self.params.order == "sized" and not np.allclose(c0, self.unit_sizes, rtol=1e-9, atol=0.0):
            raise UserError(f"encoding.params.unit_sizes: the plant's nominal C0 are "
                            f"{[float(f'{x:.6g}') for x in c0]} gf; set unit_sizes to them "
                            f"(the encoding has {[float(f'{x:.6g}') for x in self.unit_sizes]})")

    # ---- decoding ------------------------------------------------------------
    def decode(self, genes) -> NetworkArrays:
        """Decode ``genes`` ``(n_pop, n_genes)`` (or ``(n_genes,)``) into networks (class docstring).

        Vectorised over the population; genes are clipped to the bounds first; NaN genes
        raise ValueError.
        """
        g = np.asarray(genes, dtype=np.float64)
        if g.ndim == 1:
            g = g[None, :]
        if g.ndim != 2 or g.shape[1] != self.n_genes:
            raise ValueError(f"genes have shape {np.shape(genes)}, expected (n_pop, {self.n_genes})")
        if np.isnan(g).any():
            rows = np.nonzero(np.isnan(g).any(axis=1))[0]
            raise ValueError(f"genes contain NaN (rows {rows[:5].tolist()})")
        g = np.clip(g, self.lower, self.upper)
        p, n_pop, sl, ni = self.params, g.shape[0], self.slices, self.n_inter
        sign_pre = np.ones((n_pop, self.n_pre))
        if p.dale:
            sign_pre[:, self.n_in:] = np.where(g[:, sl["sign"]] > 0.0, 1.0, -1.0)
        w = np.zeros((n_pop, self.n_pre, self.n_post))
        w[:, self.pre_idx, self.post_idx] = g[:, sl["w"]] * sign_pre[:, self.pre_idx]
        n_src = self.drive_src.size
        drive = g[:, sl["drive"]].reshape(n_pop, self.n_mus, n_src) * sign_pre[:, None, self.drive_src]
        gain = g[:, sl["gain"]]
        # w[j, mn_i] = (sign_j d_u[j]) g_i, u the muscle of unit i
        w[:, self.drive_src[:, None], ni + np.arange(self.n_mu)[None, :]] = (
            drive[:, self.unit_muscle, :].transpose(0, 2, 1) * gain[:, None, :])
        delay = np.full((n_pop, self.n_pre, self.n_post), p.delay_substeps, dtype=np.int32)
        bias = np.empty((n_pop, self.n_post))
        bias[:, :ni] = g[:, sl["bias"]]
        bias[:, ni:] = p.theta_mv - self.thresholds(g)
        tau = np.empty((n_pop, self.n_post))
        tg = g[:, sl["tau_m"]]
        tau[:, :ni] = tg[:, :ni]
        tau[:, ni:] = tg[:, ni:][:, self.unit_muscle]
        width = None if p.cmd_width_deg is None else math.radians(p.cmd_width_deg)
        return build_network_arrays(
            w, delay, bias, tau * 1e-3, p.theta_mv,
            n_sens=self.n_sens, n_cmd=self.n_cmd, n_inter=self.n_inter, n_mu=self.n_mu,
            tau_e=p.tau_e_ms * 1e-3, tau_i=p.tau_i_ms * 1e-3, t_ref=p.t_ref_ms * 1e-3,
            v_reset=p.v_reset_mv, dt_n=p.dt_n_ms * 1e-3, substeps=p.substeps,
            max_delay=p.max_delay, cmd_width=width,
            cmd_rate_max=p.cmd_rate_max_hz, cmd_rate_base=p.cmd_rate_base_hz,
        )


#: name -> encoding class.  Tests are parametrised over this registry.
ENCODINGS: dict[str, type] = {DirectEncoding.name: DirectEncoding,
                              CommonDriveEncoding.name: CommonDriveEncoding}


def _validation_line(e: ValidationError) -> str:
    err = e.errors()[0]
    loc = ".".join(str(x) for x in err.get("loc", ())) or "(params)"
    return f"{loc}: {err.get('msg', 'invalid value')}"


def encoding_from_dict(name: str, params: dict | None = None):
    """Encoding ``name`` with parameters ``params`` (a dict); errors as :class:`UserError`.

    Unknown name -> "unknown encoding 'x' (known: direct)"; bad parameter ->
    "encoding 'direct': n_inter: Input should be ...".
    """
    if name not in ENCODINGS:
        raise UserError(f"unknown encoding {name!r} (known: {', '.join(sorted(ENCODINGS))})")
    cls = ENCODINGS[name]
    try:
        return cls.from_dict(dict(params or {}))
    except ValidationError as e:
        raise UserError(f"encoding {name!r}: {_validation_line(e)}") from None


def make_encoding(name: str, **params: Any):
    """``make_encoding("direct", n_inter=8)``: the registered encoding with these parameters."""
    return encoding_from_dict(name, params)
