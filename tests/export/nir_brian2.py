"""Translate an exported controller's NIR graph into Brian2 and run it (slow-tier test support).

Two halves, so that Brian2 can live in its own venv (``.venv-brian2``, see
``benchmarks/brian2_network.py``; it has numpy and brian2 but no ``nir``):

- :func:`graph_to_spec` (main venv, needs ``nir``): walks the read-back
  graph and writes plain arrays: spike sources (``Input`` nodes fed by a
  given raster, ``LIF`` nodes), ``LI`` filters and ``LIF`` neurons with their
  NIR parameters, synapses ``source -> Linear -> Delay -> LI`` (weight,
  delay in steps) and couplings ``LI -> Linear -> LIF``.  Only this shape of
  graph is translated (what ``neuroevo export`` writes); anything else raises.
- :func:`run_spec` (Brian2 venv, ``python nir_brian2.py SPEC.npz OUT.json``):
  builds the network and returns the spike count of every LIF node.

The Brian2 model reads the graph the way its metadata says (zero-order hold
on dt, node outputs of a step feed their successors in the same step):

- LIF ``x`` (its input) is a per-step constant: a summed variable
  ``x_post = G * y_pre`` from the LI groups, updated in the ``groups`` slot
  just before the LIF's state update; ``dv/dt = ((v_leak - v) + r x) / tau``
  integrated with ``method="exact"`` is then the ZOH update.
- LI ``dy/dt = (v_leak - y) / tau`` (exact) plus, per spike, ``y += (1 -
  exp(-dt/tau)) r w`` (one step of input u = w held over the step).
- Brian2 applies a spike's synaptic effect after the state update of the
  step it is delivered in, so a NIR Delay of k steps becomes a synaptic
  delay of ``(k - 1) dt`` (the same shift ``benchmarks/brian2_network.py``
  uses against the workbench).
- Thresholds ``v > v_threshold``, reset ``v = v_reset``, no refractory
  period; LIF v starts at v_reset, LI y at 0.
"""

from __future__ import annotations

import json
import sys

import numpy as np


def graph_to_spec(graph, dt: float, input_raster: dict) -> dict:
    """Arrays (for ``np.savez``) describing ``graph``; ``input_raster``: ``{Input node: (T, n) 0/1}``."""
    import nir

    preds: dict = {}
    for a, b in graph.edges:
        preds.setdefault(b, []).append(a)
    spec: dict = {"dt": np.array(float(dt))}
    layout = {"inputs": [], "lif": [], "li": [], "syn": [], "couple": []}
    T = None
    for name, node in graph.nodes.items():
        if isinstance(node, nir.Input):
            r = np.asarray(input_raster[name])
            T = r.shape[0]
            t_idx, n_idx = np.nonzero(r)
            spec[f"in_{name}_t"], spec[f"in_{name}_i"] = t_idx.astype(np.int64), n_idx.astype(np.int64)
            layout["inputs"].append({"name": name, "n": int(r.shape[1])})
        elif isinstance(node, nir.LIF):
            for f in ("tau", "r", "v_leak", "v_threshold", "v_reset"):
                spec[f"lif_{name}_{f}"] = np.asarray(getattr(node, f), dtype=np.float64)
            layout["lif"].append({"name": name, "n": int(node.tau.size)})
        elif isinstance(node, nir.LI):
            for f in ("tau", "r", "v_leak"):
                spec[f"li_{name}_{f}"] = np.asarray(getattr(node, f), dtype=np.float64)
            layout["li"].append({"name": name, "n": int(node.tau.size)})
    spiking = {d["name"] for d in layout["inputs"]} | {d["name"] for d in layout["lif"]}
    k = 0
    for li in layout["li"]:
        for dname in preds.get(li["name"], []):
            d = graph.nodes[dname]
            if not isinstance(d, nir.Delay):
                raise NotImplementedError(f"{li['name']}: input {dname!r} is not a Delay")
            steps = np.rint(np.asarray(d.delay) / dt).astype(np.int64)
            for lname in preds.get(dname, []):
                lin = graph.nodes[lname]
                (src,) = preds[lname]
                if not isinstance(lin, nir.Linear) or src not in spiking:
                    raise NotImplementedError(f"{dname}: input {lname!r} is not Linear of spikes")
                post, pre = np.nonzero(lin.weight)
                spec[f"syn{k}_pre"], spec[f"syn{k}_post"] = pre.astype(np.int64), post.astype(np.int64)
                spec[f"syn{k}_w"] = np.asarray(lin.weight, dtype=np.float64)[post, pre]
                spec[f"syn{k}_delay"] = steps[post]
                layout["syn"].append({"id": k, "source": src, "target": li["name"]})
                k += 1
    k = 0
    for lif in layout["lif"]:
        for gname in preds.get(lif["name"], []):
            g = graph.nodes[gname]
            (src,) = preds[gname]
            if not isinstance(g, nir.Linear) or not isinstance(graph.nodes[src], nir.LI):
                raise NotImplementedError(f"{lif['name']}: input {gname!r} is not Linear of an LI")
            post, pre = np.nonzero(g.weight)
            spec[f"cpl{k}_pre"], spec[f"cpl{k}_post"] = pre.astype(np.int64), post.astype(np.int64)
            spec[f"cpl{k}_g"] = np.asarray(g.weight, dtype=np.float64)[post, pre]
            layout["couple"].append({"id": k, "source": src, "target": lif["name"]})
            k += 1
    layout["steps"] = int(T)
    spec["layout"] = np.array(json.dumps(layout))
    return spec


def run_spec(npz_path: str) -> dict:
    """Build and run the Brian2 network of a spec file; ``{lif node: spikes per neuron}``."""
    import brian2 as b2

    d = np.load(npz_path, allow_pickle=False)
    lay = json.loads(str(d["layout"]))
    dt = float(d["dt"])
    b2.prefs.codegen.target = "numpy"
    b2.defaultclock.dt = dt * b2.second
    T = lay["steps"]
    groups, objs = {}, []
    for inp in lay["inputs"]:
        n = inp["name"]
        g = b2.SpikeGeneratorGroup(inp["n"], d[f"in_{n}_i"], d[f"in_{n}_t"] * dt * b2.second)
        groups[n] = g
    for li in lay["li"]:
        n = li["name"]
        g = b2.NeuronGroup(li["n"], """dy/dt = (v_leak - y) / tau : 1
                                       tau : second (constant)
                                       v_leak : 1 (constant)
                                       jump : 1 (constant)""", method="exact", name=f"li_{n}")
        tau = d[f"li_{n}_tau"]
        g.tau = tau * b2.second
        g.v_leak = d[f"li_{n}_v_leak"]
        g.jump = -np.expm1(-dt / tau) * d[f"li_{n}_r"]  # one step of held input u adds (1 - a) r u
        g.y = 0.0
        groups[n] = g
    parts: dict = {}
    for c in lay["couple"]:
        parts.setdefault(c["target"], []).append(f"x_part{c['id']}")
    for lif in lay["lif"]:
        n = lif["name"]
        xs = parts.get(n, [])
        # x (the LIF's input) is the sum of summed variables, constants within a step
        eqs = ("dv/dt = ((v_leak - v) + r * (" + (" + ".join(xs) or "0") + ")) / tau : 1\n"
               + "".join(f"{x} : 1\n" for x in xs)
               + "tau : second (constant)\nr : 1 (constant)\nv_leak : 1 (constant)\n"
               + "v_thr : 1 (constant)\nv_res : 1 (constant)")
        g = b2.NeuronGroup(lif["n"], eqs, threshold="v > v_thr", reset="v = v_res",
                           method="exact", name=f"lif_{n}")
        g.tau = d[f"lif_{n}_tau"] * b2.second
        g.r = d[f"lif_{n}_r"]
        g.v_leak = d[f"lif_{n}_v_leak"]
        g.v_thr = d[f"lif_{n}_v_threshold"]
        g.v_res = d[f"lif_{n}_v_reset"]
        g.v = d[f"lif_{n}_v_reset"]
        groups[n] = g
    for s in lay["syn"]:
        k = s["id"]
        syn = b2.Synapses(groups[s["source"]], groups[s["target"]], "w : 1 (constant)",
                          on_pre="y_post += w * jump_post", name=f"syn{k}")
        syn.connect(i=d[f"syn{k}_pre"], j=d[f"syn{k}_post"])
        syn.w = d[f"syn{k}_w"]
        syn.delay = (d[f"syn{k}_delay"] - 1) * dt * b2.second
        objs.append(syn)
    for c in lay["couple"]:
        # summed variables are updated in the "groups" slot just before the target's
        # state update, from the LI values at the start of the step (before they decay)
        k = c["id"]
        syn = b2.Synapses(groups[c["source"]], groups[c["target"]],
                          f"gain : 1 (constant)\nx_part{k}_post = gain * y_pre : 1 (summed)",
                          name=f"cpl{k}")
        syn.connect(i=d[f"cpl{k}_pre"], j=d[f"cpl{k}_post"])
        syn.gain = d[f"cpl{k}_g"]
        objs.append(syn)
    mons = {lif["name"]: b2.SpikeMonitor(groups[lif["name"]]) for lif in lay["lif"]}
    net = b2.Network(*groups.values(), *objs, *mons.values())
    net.run(T * dt * b2.second, namespace={})
    return {n: np.bincount(np.asarray(m.i), minlength=groups[n].N).tolist() for n, m in mons.items()}


if __name__ == "__main__":  # python nir_brian2.py SPEC.npz OUT.json
    res = run_spec(sys.argv[1])
    with open(sys.argv[2], "w") as fh:
        json.dump(res, fh)
