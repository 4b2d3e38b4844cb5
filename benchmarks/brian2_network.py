"""Benchmark: the default controller network alone (no plant), njit kernel vs Brian2.

Population 1000 (default) of the default direct-encoding network (13 sensory
+ 6 command pulse generators, 16 interneurons, 16 motoneurons: 51 neurons,
1104 synapses each), random genomes (seed 0), one 5 s episode on the 1 ms
sub-step, input rates from a simple signal held per 10 ms plant step
(sensory: 30 +- 25 Hz sinusoids of 0.5 Hz with per-channel phases; command:
the Gaussian place code of a target sweeping pi/2 +- 1 rad).

Both simulators run the same arrays: the njit ``genomes.run_network`` on 1 and
2 threads, and Brian2 with the 1000 individuals as one big NeuronGroup (and
block-diagonal Synapses), on its C++ standalone target with 2 OpenMP threads
(``--brian2-target cython`` selects the Cython runtime instead). Reported as
neuron-updates per second = n_pop * n_sub-steps * 51 / simulation wall time
(Brian2: the simulation loop as its compiled binary times it, code
generation, compilation, process start and loading excluded, the whole
binary's wall time is reported too as ``brian2_binary_s``; ours:
a warm call, compilation excluded). Also reported: the total spike counts of
both, as a check that they simulate the same network (Brian2's exact
integrator rounds differently, so counts agree closely, not bit for bit).

Brian2 is never a runtime dependency. It lives in its own venv (Brian2 2.9 on
Python 3.11 needs NumPy < 2.3: it uses ndarray.ptp), created on
first use by this script, or by hand:

    python3 -m venv .venv-brian2 && .venv-brian2/bin/pip install brian2 cython "numpy<2.3"

Run: ``.venv/bin/python benchmarks/brian2_network.py [--pop 1000]
[--duration 5] [--brian2-target cpp_standalone|cython] [--no-brian2]``.
Last line: one JSON object with ``brian2_neuron_updates_per_s``,
``kernel_neuron_updates_per_s_1t``, ``kernel_neuron_updates_per_s_2t``,
``speedup_vs_brian2``, ``brian2_target``, and the sizes.

Other scripts may ``import`` this file (``runpy.run_path`` or importlib) and
call :func:`run_benchmark`, which returns that dict.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
# run as a script, benchmarks/ is sys.path[0] and benchmarks/plant.py would shadow the plant package
sys.path[:] = [x for x in sys.path if Path(x or ".").resolve() != HERE]
BRIAN2_VENV = ROOT / ".venv-brian2"
BRIAN2_PY = BRIAN2_VENV / "bin" / "python"


# ------------------------------------------------------------------ our side (main venv)

def _inputs(net, n_steps: int, dt_plant: float) -> np.ndarray:
    """Input rates ``(n_pop, n_steps, n_in)`` [Hz]: same signal for every individual."""
    from genomes.encoders import command_rates_np

    t = np.arange(n_steps) * dt_plant
    ph = np.linspace(0, 2 * np.pi, net.n_sens, endpoint=False)
    sens = 30.0 + 25.0 * np.sin(2 * np.pi * 0.5 * t[:, None] + ph[None, :])
    target = np.pi / 2 + 1.0 * np.sin(2 * np.pi * 0.2 * t)
    cmd = command_rates_np(target, net.cmd_centers, net.cmd_width, net.cmd_rate_max, net.cmd_rate_base)
    rates = np.concatenate([sens, cmd], axis=1)
    return np.ascontiguousarray(np.broadcast_to(rates, (net.n_pop,) + rates.shape))


def _time_kernel(net, rates, threads: int, repeats: int = 2) -> tuple[float, np.ndarray]:
    import numba

    from genomes.network import run_network

    numba.set_num_threads(threads)
    best, counts = np.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        run = run_network(net, rates)
        best = min(best, time.perf_counter() - t0)
        counts = run.counts
    return best, counts


def _ensure_brian2_venv() -> None:
    if BRIAN2_PY.exists():
        return
    print(f"creating {BRIAN2_VENV} with brian2 (benchmark only) ...", file=sys.stderr)
    subprocess.run([sys.executable, "-m", "venv", str(BRIAN2_VENV)], check=True)
    subprocess.run([str(BRIAN2_PY), "-m", "pip", "install", "--quiet", "brian2", "cython", "numpy<2.3"], check=True)


def run_benchmark(n_pop: int = 1000, duration_s: float = 5.0, brian2_target: str = "cpp_standalone",
                  with_brian2: bool = True, seed: int = 0, brian2_threads: int = 2) -> dict:
    """Run both sides and return the figures (see module docstring)."""
    import genomes

    enc = genomes.make_encoding("direct")
    net = enc.decode(enc.random_genomes(np.random.default_rng(seed), n_pop))
    dt_plant = net.dt_n * net.substeps
    n_steps = int(round(duration_s / dt_plant))
    rates = _inputs(net, n_steps, dt_plant)
    n_sub = n_steps * net.substeps
    updates = n_pop * n_sub * net.n_neurons

    genomes.run_network(net.select(slice(0, 2)), rates[:2])  # compile / load cache
    t1, counts = _time_kernel(net, rates, 1)
    t2, _ = _time_kernel(net, rates, 2)
    out = {
        "n_pop": n_pop, "duration_s": duration_s, "n_neurons_per_net": net.n_neurons,
        "n_lif_per_net": net.n_post, "n_synapses_per_net": int(enc.n_conn),
        "neural_substeps": n_sub,
        "kernel_s_1t": t1, "kernel_s_2t": t2,
        "kernel_neuron_updates_per_s_1t": updates / t1,
        "kernel_neuron_updates_per_s_2t": updates / t2,
        "kernel_spikes_total": int(counts.sum()),
        "kernel_lif_spikes_total": int(counts[:, net.n_in:].sum()),
    }
    if with_brian2:
        _ensure_brian2_venv()
        with tempfile.TemporaryDirectory(prefix="brian2_bench_") as tmp:
            npz = Path(tmp) / "net.npz"
            np.savez(npz, w=net.w, delay=net.delay, bias=net.bias, tau_m=net.tau_m,
                     theta=net.theta, rates=rates[0],
                     scalars=np.array([net.dt_n, net.substeps, net.n_ref, net.v_reset,
                                       -net.dt_n / np.log(net.decay_e), -net.dt_n / np.log(net.decay_i),
                                       net.n_in, net.n_inter, net.n_mu, n_pop]))
            res_path = Path(tmp) / "brian2.json"
            # passive OpenMP waits: on a shared machine spinning threads collapse throughput
            env = dict(os.environ, OMP_NUM_THREADS=str(brian2_threads),
                       OMP_WAIT_POLICY=os.environ.get("OMP_WAIT_POLICY", "PASSIVE"))
            subprocess.run([str(BRIAN2_PY), __file__, "--brian2-worker", str(npz), str(res_path),
                            "--brian2-target", brian2_target, "--workdir", tmp,
                            "--brian2-threads", str(brian2_threads)],
                           check=True, env=env, cwd=tmp)
            b = json.loads(res_path.read_text())
        out.update({
            "brian2_target": b["target"], "brian2_version": b["version"],
            "brian2_threads": b["threads"],
            "brian2_run_s": b["run_s"], "brian2_build_s": b["build_s"],
            "brian2_binary_s": b["binary_s"],
            "brian2_neuron_updates_per_s": updates / b["run_s"],
            "brian2_spikes_total": b["spikes_total"], "brian2_lif_spikes_total": b["lif_spikes_total"],
            "speedup_vs_brian2": b["run_s"] / t2,
        })
        out["spike_count_rel_diff"] = (abs(out["brian2_lif_spikes_total"] - out["kernel_lif_spikes_total"])
                                       / max(1, out["kernel_lif_spikes_total"]))
    return out


# ------------------------------------------------------------------ Brian2 side (its own venv)

def _brian2_worker(npz_path: str, res_path: str, target: str, workdir: str, threads: int = 2) -> None:
    import brian2 as b2

    d = np.load(npz_path, allow_pickle=False)
    dt_n, substeps, n_ref, v_reset, tau_e, tau_i, n_in, n_inter, n_mu, n_pop = d["scalars"]
    substeps, n_ref, n_in, n_inter, n_mu, n_pop = map(int, (substeps, n_ref, n_in, n_inter, n_mu, n_pop))
    w, delay = d["w"], d["delay"]
    n_pre, n_post = w.shape[1], w.shape[2]
    rates = d["rates"]  # (n_steps, n_in), same for every individual
    n_steps = rates.shape[0]

    if target == "cpp_standalone":
        b2.set_device("cpp_standalone", build_on_run=False, directory=str(Path(workdir) / "standalone"))
        b2.prefs.devices.cpp_standalone.openmp_threads = threads
    else:
        b2.prefs.codegen.target = "cython"
        threads = 1
    b2.defaultclock.dt = dt_n * b2.second
    ta = b2.TimedArray(rates * b2.Hz, dt=dt_n * substeps * b2.second)

    # pulse generators: phase += rate dt; spike at phase >= 1, phase -= 1 (as genomes.encoders)
    inp = b2.NeuronGroup(n_pop * n_in, "phase : 1\nk_in : integer (constant)",
                         threshold="phase >= 1", reset="phase -= 1", method="euler",
                         namespace={"ta": ta})
    inp.run_regularly("phase += ta(t, k_in) * dt", when="groups")
    inp.k_in = np.tile(np.arange(n_in), n_pop)
    inp.phase = 0.0
    eqs = """
    dv/dt = (-v + bias + ie + ii) / tau_m : 1 (unless refractory)
    die/dt = -ie / tau_e : 1
    dii/dt = -ii / tau_i : 1
    bias : 1 (constant)
    tau_m : second (constant)
    theta : 1 (constant)
    """
    # refractory: ours holds V for n_ref sub-steps after the spike sub-step
    lif = b2.NeuronGroup(n_pop * n_post, eqs, threshold="v >= theta", reset="v = v_reset",
                         refractory=(n_ref + 1) * dt_n * b2.second, method="exact",
                         namespace={"tau_e": tau_e * b2.second, "tau_i": tau_i * b2.second,
                                    "v_reset": v_reset})
    lif.bias = d["bias"].ravel()
    lif.tau_m = d["tau_m"].ravel() * b2.second
    lif.theta = d["theta"].ravel()
    lif.v = v_reset

    def synapses(src, pre_lo, pre_hi, n_src_per):
        k, j, i = np.nonzero(w[:, pre_lo:pre_hi, :])
        s = b2.Synapses(src, lif, "wgt : 1 (constant)",
                        on_pre="ie_post += wgt * int(wgt > 0)\nii_post += wgt * int(wgt < 0)")
        s.connect(i=k * n_src_per + j, j=k * n_post + i)
        s.wgt = w[k, pre_lo + j, i]
        # ours: a spike at sub-step t enters the current at t + d before that
        # sub-step's update; Brian2 applies it after the update of t + delay
        s.delay = (delay[k, pre_lo + j, i] - 1) * dt_n * b2.second
        return s

    s_in = synapses(inp, 0, n_in, n_in)
    # interneurons as sources: connect from the whole LIF group (interneuron a of
    # individual k is LIF index k * n_post + a); motoneurons have no outgoing weights
    k, a, i = np.nonzero(w[:, n_in:, :])
    s_rec = b2.Synapses(lif, lif, "wgt : 1 (constant)",
                        on_pre="ie_post += wgt * int(wgt > 0)\nii_post += wgt * int(wgt < 0)")
    s_rec.connect(i=k * n_post + a, j=k * n_post + i)
    s_rec.wgt = w[k, n_in + a, i]
    s_rec.delay = (delay[k, n_in + a, i] - 1) * dt_n * b2.second
    sm_in = b2.SpikeMonitor(inp, record=False)
    sm_lif = b2.SpikeMonitor(lif, record=False)
    net = b2.Network(inp, lif, s_in, s_rec, sm_in, sm_lif)
    duration = n_steps * substeps * dt_n * b2.second
    if target == "cpp_standalone":
        net.run(duration)
        t0 = time.perf_counter()
        b2.device.build(directory=str(Path(workdir) / "standalone"), compile=True, run=False)
        build_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        b2.device.run()
        binary_s = time.perf_counter() - t0
        # the simulation loop's own time, as the binary measured it (excludes
        # process start and loading the synapse arrays from disk)
        run_s = float(getattr(b2.device, "_last_run_time", binary_s) or binary_s)
    else:
        net.store()
        t0 = time.perf_counter()
        net.run(10 * dt_n * b2.second)  # compile the Cython code
        build_s = time.perf_counter() - t0
        net.restore()  # back to t = 0 and the initial state, so counts compare
        t0 = time.perf_counter()
        net.run(duration)
        run_s = binary_s = time.perf_counter() - t0
    Path(res_path).write_text(json.dumps({
        "target": target, "version": b2.__version__, "threads": threads,
        "run_s": run_s, "build_s": build_s, "binary_s": binary_s,
        "spikes_total": int(sm_in.num_spikes) + int(sm_lif.num_spikes),
        "lif_spikes_total": int(sm_lif.num_spikes),
    }))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pop", "--n-pop", dest="n_pop", type=int, default=1000, help="population size")
    ap.add_argument("--duration", type=float, default=5.0, help="episode length [s]")
    ap.add_argument("--brian2-target", choices=["cpp_standalone", "cython"], default="cpp_standalone")
    ap.add_argument("--brian2-threads", type=int, default=2, help="OpenMP threads of cpp_standalone")
    ap.add_argument("--no-brian2", action="store_true")
    ap.add_argument("--brian2-worker", nargs=2, metavar=("NPZ", "OUT"), help=argparse.SUPPRESS)
    ap.add_argument("--workdir", help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.brian2_worker:
        _brian2_worker(a.brian2_worker[0], a.brian2_worker[1], a.brian2_target, a.workdir,
                       a.brian2_threads)
        return 0
    sys.path.insert(0, str(ROOT))
    res = run_benchmark(a.n_pop, a.duration, a.brian2_target, not a.no_brian2,
                        brian2_threads=a.brian2_threads)
    for k, v in res.items():
        if k.endswith("_per_s"):
            print(f"{k:36s} {v:.3e}", file=sys.stderr)
    print(json.dumps(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())
