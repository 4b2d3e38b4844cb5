"""One genome's per-step trace, a range of steps at a time: long episodes in bounded memory.

``trace_stream(genes, encoding, task, plant_params, seed, generation, *, index_offset=0,
chunk_steps)`` sets up what :func:`neuroevo.sim.evaluate.evaluate` sets up for one
individual (the task's episodes of ``generation``, its plant overrides, the encoder
noise of global row ``index_offset``, the motoneuron noise of ``(seed, generation)``)
and returns a :class:`TraceStream`.  Iterating over it yields ``(episode, k0, trace)``:
episodes in order, and for each its steps in ranges of ``chunk_steps`` (the last one
shorter), ``trace`` the :func:`neuroevo.sim.evaluate.trace_dict` of steps
``k0 .. k0 + n - 1`` (leading axes ``(1, n)``; ``time_s`` the steps' end times in the
episode [s]).  The ranges are run by :class:`neuroevo.sim.lockstep.TraceChunks`, which
carries the kernel state from one range to the next: every array holds the bits that
``evaluate(..., trace_individuals=[0])`` gives for those steps (tested), and the
trace costs ``O(n_episodes * chunk_steps)`` memory instead of ``O(n_episodes * n_steps)``.
After the iteration, :meth:`TraceStream.metrics` gives the individual's
:class:`neuroevo.sim.evaluate.Metrics` (bit-identical to ``evaluate``'s).

What still grows with the episode: the episode arrays every evaluation holds
(``target``, ``ext_torque``, the command-rate table, a force task's ``force_ref``:
``(n_episodes, n_steps)`` float64 each, the table ``n_cmd`` times that), and, only when
the task has encoder noise (``encoder_noise_sigma > 0``), the pre-drawn noise
``(n_episodes, n_steps, n_in)``.
"""

from __future__ import annotations

from typing import Any, Iterator

import numpy as np

from neuroevo.errors import UserError
from neuroevo.sim.evaluate import Metrics, _noise, mn_noise_for, task_plant, trace_dict
from neuroevo.sim.tasks import make_task

__all__ = ["TraceStream", "trace_stream"]


class TraceStream:
    """See the module docstring; made by :func:`trace_stream`.

    ``episodes``: the task's :class:`neuroevo.sim.tasks.Episodes`; ``plant_params``: the
    plant the episodes run on (overrides applied); ``n_episodes``, ``n_steps``.
    """

    def __init__(self, chunks, episodes, plant_params, n_mu: int, n_sens: int, n_in: int,
                 individual: int):
        self._chunks = chunks
        self.episodes = episodes
        self.plant_params = plant_params
        self.n_episodes = int(episodes.n_episodes)
        self.n_steps = int(episodes.n_steps)
        self._shape = (n_mu, n_sens, n_in)
        self._individual = int(individual)

    def __iter__(self) -> Iterator[tuple[int, int, dict[str, Any]]]:
        n_mu, n_sens, n_in = self._shape
        dt = float(self.episodes.dt)
        for q, k0, rows in self._chunks:
            tr = trace_dict(rows[None], n_mu, n_sens, n_in, dt, self._individual)
            tr["time_s"] = (k0 + np.arange(1, rows.shape[0] + 1)) * dt
            yield q % self.n_episodes, k0, tr

    def metrics(self) -> Metrics:
        """The individual's metrics ``(1, n_episodes)`` (after the iteration)."""
        scal, spk, div = self._chunks.outputs()
        return Metrics(spikes_per_mu=spk, diverged=div, **scal)


def trace_stream(genes, encoding, task, plant_params, seed: int, generation: int, *,
                 index_offset: int = 0, chunk_steps: int) -> TraceStream:
    """The chunked trace of one genome ``genes`` ``(n_genes,)`` or ``(1, n_genes)`` (module
    docstring); the same checks as ``evaluate`` (``UserError`` on bad genes)."""
    from neuroevo.sim.lockstep import TraceChunks

    task = make_task(task)
    g = np.asarray(genes, dtype=np.float64)
    if g.ndim == 1:
        g = g[None, :]
    n_genes = int(getattr(encoding, "n_genes"))
    if g.shape != (1, n_genes) or not np.all(np.isfinite(g)):
        raise UserError(f"genes: expected one genome of {n_genes} finite genes, got shape {g.shape}")
    if not (isinstance(index_offset, (int, np.integer)) and index_offset >= 0):
        raise UserError(f"index_offset: expected an integer >= 0, got {index_offset!r}")
    params = task_plant(task, plant_params)
    ep = task.make_episodes(seed, generation, float(params.dt_s), plant=params)
    pa = params.kernel_arrays()
    check = getattr(encoding, "check_plant", None)
    if callable(check):
        check(params)
    net = encoding.decode(g)
    if net.n_mu != pa.pmu.shape[1]:
        raise UserError(f"encoding: n_mu = {net.n_mu} motoneurons, but the plant has "
                        f"{pa.pmu.shape[1]} motor units")
    noise = _noise(seed, generation, [int(index_offset)], ep.n_episodes, ep.n_steps, net.n_in,
                   float(task.encoder_noise_sigma))
    chunks = TraceChunks(net, pa.pj, pa.pmu, pa.pm, ep.theta0, ep.omega0, ep.target, ep.ext_torque,
                         ep.settle_steps, noise, chunk_steps=chunk_steps, force_ref=ep.force_ref,
                         force_norm=ep.force_norm,
                         mn_noise=mn_noise_for(encoding, net, params, seed, generation,
                                               ep.n_episodes))
    return TraceStream(chunks, ep, params, int(pa.pmu.shape[1]), int(net.n_sens), int(net.n_in),
                       int(index_offset))
