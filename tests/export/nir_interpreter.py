"""An independent NumPy interpreter of NIR graphs on a fixed time step (zero-order hold).

Written from NIR's documented node equations (``nir`` 1.0 docstrings and the
primitives table of the NIR docs), not from the workbench's ``genomes/``:

- ``LI``:  tau dv/dt = (v_leak - v) + r I
- ``LIF``: the same, then z = 1 where v > v_threshold, and v = v_reset there
- ``Linear``: y = W x;  ``Affine``: y = W x + b;  ``Scale``: y = s * x
- ``Delay``: y(t) = x(t - tau)
- ``Input`` / ``Output``: pass-through; several edges into a node are summed.

Discretisation (the reading the exporter states in the graph metadata): one
update per step of ``dt``; a node's input is held constant over the step
(zero-order hold), for which the ODE's exact solution is

    v(t + dt) = v(t) exp(-dt/tau) + (1 - exp(-dt/tau)) (v_leak + r I)

A node's input in step k is the sum of its predecessors' outputs in step k;
nodes are evaluated in an order where every predecessor comes first, except
that a Delay node's output (its input ``round(tau/dt)`` steps earlier) is
known at the start of a step, so cycles through Delay nodes of >= 1 step are
fine.  A cycle without such a Delay is refused.  Initial state: LIF v =
v_reset, LI v = 0, delay lines hold zeros.

Everything is float64.  This file is test support, not part of the package.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np

import nir

__all__ = ["NIRInterpreter"]

_SUPPORTED = (nir.Input, nir.Output, nir.Linear, nir.Affine, nir.Scale, nir.LI, nir.LIF, nir.Delay)


class NIRInterpreter:
    """``NIRInterpreter(graph, dt).run({input_name: (T, n) array}) -> {node: (T, n) outputs}``."""

    def __init__(self, graph: nir.NIRGraph, dt: float):
        self.graph, self.dt = graph, float(dt)
        self.preds: dict[str, list[str]] = defaultdict(list)
        for a, b in graph.edges:
            self.preds[b].append(a)
        for name, node in graph.nodes.items():
            if not isinstance(node, _SUPPORTED):
                raise NotImplementedError(f"node {name!r}: {type(node).__name__} is not interpreted")
        self.delay_steps: dict[str, np.ndarray] = {}
        for name, node in graph.nodes.items():
            if isinstance(node, nir.Delay):
                k = np.rint(np.asarray(node.delay, dtype=np.float64) / self.dt)
                if not np.allclose(k * self.dt, node.delay, rtol=0, atol=1e-9 * self.dt):
                    raise ValueError(f"Delay {name!r}: {node.delay} is not a whole number of steps")
                if k.min() < 1:
                    raise NotImplementedError(f"Delay {name!r}: delays under one step are not interpreted")
                self.delay_steps[name] = k.astype(np.int64)
        self.order = self._order()

    def _order(self) -> list[str]:
        # edges into a Delay (>= 1 step) do not constrain the order within a step
        def constrains(b: str) -> bool:
            return b not in self.delay_steps

        indeg = {n: 0 for n in self.graph.nodes}
        succ = defaultdict(list)
        for a, b in self.graph.edges:
            if constrains(b):
                indeg[b] += 1
                succ[a].append(b)
        ready = [n for n in self.graph.nodes if indeg[n] == 0]
        order = []
        while ready:
            n = ready.pop(0)
            order.append(n)
            for b in succ[n]:
                indeg[b] -= 1
                if indeg[b] == 0:
                    ready.append(b)
        if len(order) != len(self.graph.nodes):
            raise ValueError("the graph has a cycle without a Delay of at least one step")
        return order

    def _size(self, name: str) -> int:
        node = self.graph.nodes[name]
        t = node.output_type if not isinstance(node, nir.Input) else node.input_type
        return int(np.prod(list(t.values())[0]))

    def run(self, inputs: dict, record: list | None = None, record_state: list | None = None):
        """Run over the ``T`` steps of ``inputs`` (``{Input node: (T, n)}``).

        Returns ``{node: (T, n) outputs}`` for the nodes in ``record`` (default:
        the Output nodes), and with ``record_state`` also ``{"state:" + node: (T, n)}``
        (the LI/LIF potential at the end of each step, after a reset).
        """
        g, dt = self.graph, self.dt
        T = {np.asarray(v).shape[0] for v in inputs.values()}
        if len(T) != 1:
            raise ValueError("inputs of different lengths")
        T = T.pop()
        record = list(record) if record is not None else [n for n, v in g.nodes.items()
                                                           if isinstance(v, nir.Output)]
        record_state = list(record_state or [])
        state, consts = {}, {}
        for name, node in g.nodes.items():
            if isinstance(node, (nir.LI, nir.LIF)):
                tau = np.asarray(node.tau, dtype=np.float64)
                consts[name] = (np.exp(-dt / tau), -np.expm1(-dt / tau))
                state[name] = (np.array(node.v_reset, dtype=np.float64, copy=True)
                               if isinstance(node, nir.LIF) else np.zeros(tau.shape))
        lines = {n: np.zeros((int(k.max()) + 1, k.size)) for n, k in self.delay_steps.items()}
        rec = {n: np.zeros((T, self._size(n))) for n in record}
        rec.update({f"state:{n}": np.zeros((T, state[n].size)) for n in record_state})
        for t in range(T):
            out: dict[str, np.ndarray] = {}
            # Delay outputs are known at the start of the step
            for name, k in self.delay_steps.items():
                L = lines[name]
                out[name] = L[(t - k) % L.shape[0], np.arange(k.size)]
            for name in self.order:
                node = g.nodes[name]
                if isinstance(node, nir.Input):
                    out[name] = np.asarray(inputs[name][t], dtype=np.float64)
                    continue
                if isinstance(node, nir.Delay):
                    continue
                u = sum(out[p] for p in self.preds[name])
                if isinstance(node, nir.Output):
                    out[name] = u
                elif isinstance(node, nir.Linear):
                    out[name] = np.asarray(node.weight) @ u
                elif isinstance(node, nir.Affine):
                    out[name] = np.asarray(node.weight) @ u + np.asarray(node.bias)
                elif isinstance(node, nir.Scale):
                    out[name] = np.asarray(node.scale) * u
                else:  # LI, LIF: exact update with the input held over the step
                    a, b = consts[name]
                    v = state[name] * a + b * (np.asarray(node.v_leak) + np.asarray(node.r) * u)
                    if isinstance(node, nir.LIF):
                        z = v > np.asarray(node.v_threshold)
                        v = np.where(z, np.asarray(node.v_reset), v)
                        out[name] = z.astype(np.float64)
                    else:
                        out[name] = v
                    state[name] = v
            # what enters each delay line in this step
            for name, k in self.delay_steps.items():
                L = lines[name]
                L[t % L.shape[0]] = sum(out[p] for p in self.preds[name])
            for n in record:
                rec[n][t] = out[n]
            for n in record_state:
                rec[f"state:{n}"][t] = state[n]
        return rec
