"""Replay: re-simulate a run's best genome and write ``replay.mcap`` for Foxglove.

``write_replay_mcap(path, traces, geometry, metadata=None) -> {topic: count}``
writes normalised episode traces (``neuroevo.episode_trace``), one message per
plant step per channel:

=========================  ===========================  =============================================
topic                      schema                       content
=========================  ===========================  =============================================
``/joint``                 ``neuroevo.Joint``           theta, omega, target [rad, rad/s], in deg too
``/muscle/1``, ``/muscle/2`` ``neuroevo.Muscle``        length [m], velocity [m/s], force [N]
``/motor_units``           ``neuroevo.MotorUnits``      per unit (arrays in ``names`` order) Q_C,
                                                        C0, T_SEC [gf], pulse [0/1], ``types``
``/spikes/motoneurons``    ``neuroevo.Spikes``          spikes per unit in the step, fired indices
``/spikes/sensory``        ``neuroevo.Spikes``          spikes per sensory neuron in the step
``/afferents``             ``neuroevo.Afferents``       named afferent drives [Hz]
``/contact``               ``neuroevo.Contact``         obstacle contact force [N], in_contact
``/tf``                    ``foxglove.FrameTransform``  world -> limb (rotation about the pivot)
``/scene``                 ``foxglove.SceneUpdate``     bones, pivot, muscles, obstacle
=========================  ===========================  =============================================

Every neuroevo message also has ``episode`` (index) and ``t_s`` (episode time,
end of the step [s]). Log time = episode time in ns (``(k + 1) dt`` for step
k); episodes follow one another: episode e starts at
``e * (n_steps * dt + 1 s)``, so with one episode log time is exactly episode
time. Metadata ``"replay"`` records the run, generation, fitness and genome hash.

``replay_run(run_dir, generation=None, out=None, plots_dir=None) -> ReplayResult``
does the whole replay of a run folder (see its docstring).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from neuroevo import foxglove as fx
from neuroevo.mcap_json import JsonMcapWriter

REPLAY_FILENAME = "replay.mcap"
EPISODE_GAP_NS = 1_000_000_000

TOPIC_JOINT = "/joint"
TOPIC_MUSCLE = ("/muscle/1", "/muscle/2")
TOPIC_UNITS = "/motor_units"
TOPIC_MN = "/spikes/motoneurons"
TOPIC_SENSORY = "/spikes/sensory"
TOPIC_AFFERENTS = "/afferents"
TOPIC_CONTACT = "/contact"
TOPIC_TF = "/tf"
TOPIC_SCENE = "/scene"
STEP_TOPICS = (TOPIC_JOINT, *TOPIC_MUSCLE, TOPIC_UNITS, TOPIC_MN, TOPIC_SENSORY,
               TOPIC_AFFERENTS, TOPIC_CONTACT, TOPIC_TF, TOPIC_SCENE)

_NUM = {"type": ["number", "null"]}  # null: not finite (a diverged episode)
_NUMS = {"type": "array", "items": _NUM}
_STRS = {"type": "array", "items": {"type": "string"}}
_BASE = {"episode": {"type": "integer", "minimum": 0}, "t_s": {"type": "number"}}


def _obj(title: str, desc: str, props: dict) -> dict:
    allp = {**_BASE, **props}
    return {"title": title, "description": desc, "type": "object", "properties": allp,
            "required": list(allp)}


JOINT_SCHEMA = _obj("neuroevo.Joint", "Joint state and target at the end of a plant step.", {
    "theta_rad": _NUM, "omega_rad_per_s": _NUM, "target_rad": _NUM,
    "theta_deg": _NUM, "target_deg": _NUM})
MUSCLE_SCHEMA = _obj("neuroevo.Muscle", "One muscle in a plant step.", {
    "muscle": {"type": "integer"}, "length_m": _NUM, "velocity_m_per_s": _NUM, "force_N": _NUM})
UNITS_SCHEMA = _obj("neuroevo.MotorUnits", "Every motor unit in a plant step (arrays in `names` order).", {
    "names": _STRS, "types": _STRS, "muscle": {"type": "array", "items": {"type": "integer"}},
    "q_c_gf": _NUMS, "c0_gf": _NUMS, "t_sec_gf": _NUMS,
    "pulse": {"type": "array", "items": {"type": "integer", "minimum": 0, "maximum": 1}}})
SPIKES_SCHEMA = _obj("neuroevo.Spikes", "Spikes of a neuron group in a plant step.", {
    "names": _STRS, "count": {"type": "array", "items": {"type": "integer", "minimum": 0}},
    "fired": {"type": "array", "items": {"type": "integer", "minimum": 0}}})
CONTACT_SCHEMA = _obj("neuroevo.Contact", "Obstacle contact in a plant step.", {
    "force_N": _NUM, "in_contact": {"type": "boolean"}})


def afferents_schema(names: Sequence[str]) -> dict:
    """Schema of ``/afferents``: one number [Hz] per afferent name."""
    return _obj("neuroevo.Afferents", "Afferent drives [Hz] in a plant step.",
                {n: _NUM for n in names})


def _f(x: float) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def _fl(a: np.ndarray) -> list:
    return [v if math.isfinite(v) else None for v in np.asarray(a, dtype=np.float64).tolist()]


def write_replay_mcap(path: str | os.PathLike, traces: Sequence[Mapping[str, Any]],
                      geometry: fx.LimbGeometry, metadata: Mapping[str, str] | None = None) -> dict:
    """Write the replay log of normalised episode traces (module docstring) to
    ``path``; returns ``{topic: number of messages}``. Non-finite values (a diverged
    episode) are written as JSON null in neuroevo channels; the drawing uses a
    finite stand-in."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    counts = {t: 0 for t in STEP_TOPICS}
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as fh:
        w = JsonMcapWriter(fh, chunk_size=4 << 20)
        if metadata:
            w.add_metadata("replay", {str(k): str(v) for k, v in metadata.items()})
        first = traces[0] if traces else None
        w.add_channel(TOPIC_JOINT, JOINT_SCHEMA)
        for t in TOPIC_MUSCLE:
            w.add_channel(t, MUSCLE_SCHEMA)
        w.add_channel(TOPIC_UNITS, UNITS_SCHEMA)
        w.add_channel(TOPIC_MN, SPIKES_SCHEMA)
        w.add_channel(TOPIC_SENSORY, SPIKES_SCHEMA)
        w.add_channel(TOPIC_AFFERENTS, afferents_schema(first["afferent_names"] if first else []))
        w.add_channel(TOPIC_CONTACT, CONTACT_SCHEMA)
        w.add_channel(TOPIC_TF, fx.load_schema(fx.SCHEMA_FRAME_TRANSFORM))
        w.add_channel(TOPIC_SCENE, fx.load_schema(fx.SCHEMA_SCENE_UPDATE))
        offset_ns = 0
        for ep, tr in enumerate(traces):
            n = len(tr["theta"])
            dt_ns = int(round(tr["dt_s"] * 1e9))
            names, types = list(tr["unit_names"]), list(tr["unit_types"])
            muscle = [int(m) for m in tr["unit_muscle"]]
            snames = list(tr["sensory_names"])
            anames = list(tr["afferent_names"])
            theta, omega, target = (_fl(tr[k]) for k in ("theta", "omega", "target"))
            length, vel, force = (np.asarray(tr[k], np.float64) for k in ("length", "velocity", "force"))
            qc, c0, tsec = (np.asarray(tr[k], np.float64) for k in ("q_c", "c0", "t_sec"))
            pulses = np.asarray(tr["pulses"]).astype(int)
            mn = np.asarray(tr["mn_spikes"]).astype(int)
            ss = np.asarray(tr["sensory_spikes"]).astype(int)
            aff = np.asarray(tr["afferents"], np.float64)
            contact = np.asarray(tr["contact"], np.float64)
            th_draw = np.asarray(tr["theta"], np.float64)
            for k in range(n):
                t_ns = offset_ns + (k + 1) * dt_ns
                base = {"episode": ep, "t_s": (k + 1) * tr["dt_s"]}
                th, tg = theta[k], target[k]
                w.write(TOPIC_JOINT, {**base, "theta_rad": th, "omega_rad_per_s": omega[k],
                                      "target_rad": tg,
                                      "theta_deg": None if th is None else math.degrees(th),
                                      "target_deg": None if tg is None else math.degrees(tg)}, t_ns)
                for m in range(2):
                    w.write(TOPIC_MUSCLE[m], {**base, "muscle": m + 1, "length_m": _f(length[k, m]),
                                              "velocity_m_per_s": _f(vel[k, m]),
                                              "force_N": _f(force[k, m])}, t_ns)
                w.write(TOPIC_UNITS, {**base, "names": names, "types": types, "muscle": muscle,
                                      "q_c_gf": _fl(qc[k]), "c0_gf": _fl(c0[k]),
                                      "t_sec_gf": _fl(tsec[k]),
                                      "pulse": pulses[k].tolist()}, t_ns)
                w.write(TOPIC_MN, {**base, "names": names, "count": mn[k].tolist(),
                                   "fired": np.nonzero(mn[k])[0].tolist()}, t_ns)
                w.write(TOPIC_SENSORY, {**base, "names": snames, "count": ss[k].tolist(),
                                        "fired": np.nonzero(ss[k])[0].tolist()}, t_ns)
                w.write(TOPIC_AFFERENTS, {**base, **dict(zip(anames, _fl(aff[k])))}, t_ns)
                w.write(TOPIC_CONTACT, {**base, "force_N": _f(contact[k]),
                                        "in_contact": bool(contact[k] > 0.0)}, t_ns)
                w.write(TOPIC_TF, fx.limb_transform(th_draw[k], t_ns), t_ns)
                w.write(TOPIC_SCENE, fx.limb_scene(geometry, th_draw[k], (force[k, 0], force[k, 1]),
                                                   contact[k], t_ns), t_ns)
            for t in STEP_TOPICS:
                counts[t] += n
            offset_ns += n * dt_ns + EPISODE_GAP_NS
        w.finish()
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    return counts
