"""The bits of common-drive controllers on a graded pool: a contract, like the regression table.

The pre-registered studies (experiments/studies on main) run the ``common_drive``
encoding on graded 40-unit pools with motoneuron and common noise, on the levels
task and on holds; their committed champions must replay to the same numbers after
any kernel change.  The regression table runs the direct encoding on the seed pool
only, so this file freezes a small evaluation of the studies' kind: the sha256 of
every metric array of 6 random genomes (gains 1, so that the motoneurons take part).
Frozen from main at 864b1d5 (the kernels as at 8cf8a3c) (before the chunked kernel, issue 22 of session 3) by
running this file's ``_digest`` there.  It holds the metrics' bits, not the state's:
three one-ulp breaks tried in session 3 left these digests unchanged (the LIF sum's two
synaptic terms swapped, the same sum re-associated, and ``D = TL * (1 / Ij)`` for
``TL / Ij`` in plant.step), so a change that moves the state by an ulp without moving a
metric bit passes; why the plant break passes was not found before the session ended.
"""

import hashlib

import numpy as np
import pytest

import genomes
import neuroevo
from neuroevo.sim.tasks import HoldTask, LevelsTask
from plant import PlantParams

NOISE = {"mn_noise_sigma_mV": 0.5, "common_noise_sigma_mV": 0.25, "common_noise_band_hz": [1.0, 3.0]}


def _digest(order: str, task, kernel: str) -> str:
    plant = PlantParams.from_dict({"pool": "graded", "pool_units": 40})
    enc = genomes.make_encoding(
        "common_drive", order=order, n_inter=8, n_mu=int(plant.n_mu),
        unit_sizes=[float(x) for x in plant.mu_c0_gf],
        unit_muscle=[int(m) + 1 for m in plant.mu_muscle], **NOISE)
    g = enc.random_genomes(np.random.default_rng(7), 6)
    g[:, enc.slices["gain"]] = 1.0
    m = neuroevo.evaluate(g, enc, task, plant, seed=3, generation=2, kernel=kernel, threads=2)
    assert m.spikes_per_mu.sum() > 0 and not m.diverged.all()   # the units take part
    h = hashlib.sha256()
    for name, a in m.as_dict().items():
        h.update(name.encode())
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


LEVELS = LevelsTask(force_levels=[0.02, 0.05, 0.10, 0.20], episodes=1, duration_s=2.0,
                    level_settle_s=0.25, angle_deg=90.0, settle_s=0.5)
HOLD = HoldTask(episodes=2, duration_s=1.0, settle_s=0.3)

FROZEN = {
    ("free", "levels"): "e331b90d2aa8e58cb9727486e81493b12e09b539282de7987042f1f0ef1c5cd8",
    ("sized", "levels"): "f1ff5b22cd4df096eda358fccccf8490087b5d89bc50c5f77700080464f8b209",
    ("sized", "hold"): "6ef52a2633aabf4b2fe54544c680360eceb5488d3545c7636a6c783ad038a249",
}


@pytest.mark.parametrize("kernel", ["lockstep", "pair"])
@pytest.mark.parametrize("order,task", list(FROZEN), ids=["-".join(k) for k in FROZEN])
def test_common_drive_graded_bits(order, task, kernel):
    assert _digest(order, LEVELS if task == "levels" else HOLD, kernel) == FROZEN[(order, task)]


if __name__ == "__main__":   # how FROZEN was made (run with main's tree on PYTHONPATH)
    for (order, task) in FROZEN:
        print(order, task, _digest(order, LEVELS if task == "levels" else HOLD, "lockstep"))
