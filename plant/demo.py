"""Open-loop plant demo: a recruitment volley into muscle 1, then muscle 2.

``python -m plant.demo [--out DIR]`` simulates 4 s from theta = 2.0 rad:
muscle 1's units recruited in size order (S first, FF last) for 1.5 s, a
pause, then a tetanus of muscle 2, and writes ``plant_demo.png`` (angle,
muscle forces, C0 per unit) into DIR (default ``runs/plant-demo``).
"""

import argparse
from pathlib import Path

import numpy as np

from plant import PlantParams, simulate


def demo_pulses(params: PlantParams, n_steps: int) -> np.ndarray:
    """``(n_steps, n_mu)`` bool: size-ordered recruitment of muscle 1, then muscle 2."""
    pulses = np.zeros((n_steps, params.n_mu), dtype=bool)
    m1 = np.flatnonzero(params.mu_muscle == 0)
    m2 = np.flatnonzero(params.mu_muscle == 1)
    for k, u in enumerate(m1):  # one more unit every 100 ms, every other step (50 AP/s)
        pulses[10 * k:150:2, u] = True
    pulses[250:350, m2] = True  # 1 s tetanus at 100 AP/s
    return pulses


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="runs/plant-demo", help="output folder")
    args = ap.parse_args(argv)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    params = PlantParams()
    n_steps = 400
    tr = simulate(params, demo_pulses(params, n_steps), theta0=2.0)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    ax[0].plot(tr.time, tr.theta)
    ax[0].set_ylabel("theta [rad]")
    ax[1].plot(tr.time, tr.force[:, 0], label="muscle 1")
    ax[1].plot(tr.time, tr.force[:, 1], label="muscle 2")
    ax[1].set_ylabel("force [N]")
    ax[1].legend()
    names = {0: "S", 1: "FR", 2: "FF"}
    seen = set()
    for u in range(params.n_mu):
        key = (int(params.mu_muscle[u]), int(params.mu_type[u]))
        ax[2].plot(tr.time, tr.c0[:, u] / tr.c0[0, u], color=f"C{key[0] * 3 + key[1]}",
                   label=None if key in seen else f"muscle {key[0] + 1} {names[key[1]]}")
        seen.add(key)
    ax[2].set_ylabel("C0 / C0 nominal")
    ax[2].set_xlabel("time [s]")
    ax[2].legend()
    fig.tight_layout()
    path = out / "plant_demo.png"
    fig.savefig(path, dpi=100)
    print(f"theta {tr.theta[0]:.3f} -> min {tr.theta.min():.3f} -> end {tr.theta[-1]:.3f} rad; "
          f"peak force {tr.force.max():.3f} N; min C0/C0_nom {np.min(tr.c0 / tr.c0[0]):.3f}; wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
