"""Fixed probe tasks: ``PROBES = {name: {...}}``, the same for every run.

A probe is a task with fixed parameters (every key written out, so a changed
task default cannot move it) and the time windows [s] its recruitment metrics
use: ``threshold_window_s`` (onsets used for recruitment thresholds) and
``hold_window_s`` (rotation and steadiness); ``None`` = the whole episode.
``neuroevo analyze --probe NAME`` and the run log's ``/generation/recruitment``
evaluate a genome on them so that runs can be compared (``docs/recruitment.md``).
"""

from __future__ import annotations

from typing import Any, Mapping

from neuroevo.errors import UserError
from neuroevo.sim.tasks import make_task

__all__ = ["PROBES", "PROBE_SEED", "resolve_probe"]

#: seed, generation and individual index every probe is evaluated with (its
#: episodes are then the same for every run, whatever the run's seed)
PROBE_SEED = 0

#: The fixed probes, by name: a task (the experiment's ``task:`` mapping, all
#: keys given so that a change of a task default does not move the probe) and
#: the windows [s] of the metrics: ``threshold_window_s`` (onsets used for
#: recruitment thresholds: the rising half of the ramp) and ``hold_window_s``
#: (rotation and steadiness).  ``None`` = the whole episode.
PROBES: dict[str, dict] = {
    "ramp": {
        "description": "hold 90 deg while an external load rises slowly from 0 to 60 % of "
                       "muscle 1's maximal torque and falls back (10 s up, 10 s down); "
                       "one episode, no noise",
        "task": {"name": "ramp", "episodes": 1, "duration_s": 20.0, "settle_s": 1.0,
                 "target_deg": 90.0, "target_jitter_deg": 0.0, "theta0_deg": 90.0,
                 "theta0_jitter_deg": 0.0, "peak_fraction": 0.6, "start_s": 0.0,
                 "rise_s": 10.0, "plateau_s": 0.0, "fall_s": 10.0,
                 "resample_each_generation": False, "encoder_noise_sigma": 0.0},
        "threshold_window_s": [0.0, 10.0],
        "hold_window_s": [1.0, 20.0],
    },
    "force_ramp": {
        "description": "rest on the support at 90 deg while the wanted muscle-1 force rises "
                       "slowly from 0 to 25 % of its maximal isometric force and falls back "
                       "(10 s up, 10 s down; told as the levels task tells a level); one "
                       "episode, no noise: the probe of controllers evolved on `levels`",
        "task": {"name": "force_ramp", "episodes": 1, "duration_s": 20.0, "settle_s": 1.0,
                 "angle_deg": 90.0, "peak_fraction": 0.25, "rise_s": 10.0, "fall_s": 10.0,
                 "score_from": 0.02, "resample_each_generation": False,
                 "encoder_noise_sigma": 0.0},
        "threshold_window_s": [0.0, 10.0],
        "hold_window_s": [1.0, 20.0],
    },
}


# ---------------------------------------------------------------------------
def resolve_probe(probe: Any) -> dict | None:
    """``{"name", "task" (a task model), "task_dict", "threshold_window_s",
    "hold_window_s", "description"}`` of a probe name (:data:`PROBES`) or a
    probe dict of the same form; ``None`` for none.  An unknown name, or a
    probe whose task this version does not have, raises :class:`UserError`."""
    if probe is None:
        return None

    if isinstance(probe, str):
        if probe not in PROBES:
            raise UserError(f"probe: unknown probe {probe!r} (known: {', '.join(sorted(PROBES))})")
        name, d = probe, PROBES[probe]
    elif isinstance(probe, Mapping):
        d = dict(probe)
        name = str(d.get("name", "custom"))
    else:
        raise UserError(f"probe: expected a name or a mapping, got {type(probe).__name__}")
    task = make_task(dict(d["task"]), where=f"probe {name!r}: task")
    return {"name": name, "task": task, "task_dict": task.model_dump(mode="json"),
            "threshold_window_s": d.get("threshold_window_s"),
            "hold_window_s": d.get("hold_window_s"),
            "description": d.get("description", "")}
