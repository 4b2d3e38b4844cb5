"""The replay log: its topics, schemas and writers (``replay.mcap``, for Foxglove).

``write_replay_mcap(path, traces, geometry, metadata=None) -> {topic: count}``
writes normalised episode traces (``neuroevo.sim.episode_trace``), one message per
plant step per channel:

=========================  ===========================  =============================================
topic                      schema                       content
=========================  ===========================  =============================================
``/joint``                 ``neuroevo.Joint``           theta, omega, target [rad, rad/s], in deg
                                                        too; external torque [N m], range limit
``/muscle/1``, ``/muscle/2`` ``neuroevo.Muscle``        length [m], velocity [m/s], force [N]
``/motor_units``           ``neuroevo.MotorUnits``      per unit (arrays in ``names`` order) Q_C,
                                                        C0, T_SEC [gf], pulse [0/1], ``types``
``/spikes/motoneurons``    ``neuroevo.Spikes``          spikes per unit in the step, fired indices
``/spikes/sensory``        ``neuroevo.Spikes``          spikes per sensory neuron in the step
``/spikes/command``        ``neuroevo.Spikes``          spikes per command neuron in the step
``/afferents``             ``neuroevo.Afferents``       named afferent drives [Hz]
``/contact``               ``neuroevo.Contact``         obstacle contact force [N], in_contact
``/tf``                    ``foxglove.FrameTransform``  world -> limb (rotation about the pivot)
``/scene``                 ``foxglove.SceneUpdate``     bones, pivot, muscles, obstacle
=========================  ===========================  =============================================

Every neuroevo message also has ``episode`` (index) and ``t_s`` (episode time,
end of the step [s]). Log time = episode time in ns (``(k + 1) dt`` for step
k); episodes follow one another: episode e starts at
``e * (n_steps * dt + 1 s)``, so with one episode log time is exactly episode
time. Metadata ``"replay"`` records the run, generation, fitness and genome hash;
metadata ``"units"`` the motor units, each a JSON array in unit-index order:
``index``, ``names``, ``types``, ``muscle`` (1/2) and ``c0_nominal_gf`` (the unit's
size, nominal C0 [gf]; ``null`` when the traces do not carry it), so that any tool can
rank the units of a graded pool by size.

:class:`ReplayLogWriter` writes the same log range by range (a streamed
replay: bounded memory, the same bytes); ``write_replay_mcap`` is it in one go.
"""
from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from neuroevo.view import foxglove as fx
from neuroevo.runs.mcap_json import JsonMcapWriter

EPISODE_GAP_NS = 1_000_000_000

TOPIC_JOINT = "/joint"
TOPIC_MUSCLE = ("/muscle/1", "/muscle/2")
TOPIC_UNITS = "/motor_units"
TOPIC_MN = "/spikes/motoneurons"
TOPIC_SENSORY = "/spikes/sensory"
TOPIC_COMMAND = "/spikes/command"
TOPIC_AFFERENTS = "/afferents"
TOPIC_CONTACT = "/contact"
TOPIC_TF = "/tf"
TOPIC_SCENE = "/scene"
STEP_TOPICS = (TOPIC_JOINT, *TOPIC_MUSCLE, TOPIC_UNITS, TOPIC_MN, TOPIC_SENSORY, TOPIC_COMMAND,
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
    "theta_deg": _NUM, "target_deg": _NUM, "ext_torque_Nm": _NUM, "limit": {"type": "boolean"}})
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


def _units_metadata(tr: Mapping[str, Any]) -> dict[str, str]:
    """The ``"units"`` metadata record of a normalised trace (module docstring)."""
    n = len(tr["unit_names"])
    size = tr.get("unit_c0_nominal_gf")
    return {"index": json.dumps([int(i) for i in tr.get("unit_index", range(n))]),
            "names": json.dumps(list(tr["unit_names"])),
            "types": json.dumps(list(tr["unit_types"])),
            "muscle": json.dumps([int(m) for m in tr["unit_muscle"]]),
            "c0_nominal_gf": json.dumps(None if size is None else _fl(size))}


def write_replay_mcap(path: str | os.PathLike, traces: Sequence[Mapping[str, Any]],
                      geometry: fx.LimbGeometry, metadata: Mapping[str, str] | None = None) -> dict:
    """Write the replay log of normalised episode traces (module docstring) to
    ``path``; returns ``{topic: number of messages}``. Non-finite values (a diverged
    episode) are written as JSON null in neuroevo channels; the drawing uses a
    finite stand-in.  (:class:`ReplayLogWriter` writes the same bytes from traces
    handed over a range of steps at a time.)"""
    with ReplayLogWriter(path, geometry, metadata) as w:
        for tr in traces:
            w.write_steps(tr, 0)
            w.end_episode()
    return w.counts


class ReplayLogWriter:
    """The replay log written as the traces come: the same bytes as :func:`write_replay_mcap`.

    ``ReplayLogWriter(path, geometry, metadata=None)``; then, for each episode in order,
    ``write_steps(trace, k0)`` for consecutive step ranges of the episode (``trace`` a
    normalised trace of ``n`` steps, :func:`neuroevo.sim.episode_trace.episode_trace`,
    holding the episode's steps ``k0 .. k0 + n - 1``), and ``end_episode()``; then
    ``close()`` (or use it as a context manager: the file appears, atomically, only on a
    clean exit).  The first trace given supplies the ``"units"`` metadata and the
    afferent names, as the first episode's does for :func:`write_replay_mcap`; a log
    with no step written has neither.  ``counts``: ``{topic: messages}`` so far.
    Messages are written as they come (the MCAP writer holds at most one 4 MiB chunk),
    so memory does not grow with the episode.
    """

    def __init__(self, path: str | os.PathLike, geometry: fx.LimbGeometry,
                 metadata: Mapping[str, str] | None = None):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.geometry = geometry
        self.metadata = metadata
        self.counts = {t: 0 for t in STEP_TOPICS}
        self._tmp = self.path.with_name(self.path.name + ".tmp")
        self._fh = open(self._tmp, "wb")
        self._w = JsonMcapWriter(self._fh, chunk_size=4 << 20)
        if metadata:
            self._w.add_metadata("replay", {str(k): str(v) for k, v in metadata.items()})
        self._open = False
        self._episode = 0
        self._offset_ns = 0
        self._n = 0          # steps of the current episode written so far
        self._dt_ns = 0

    def _channels(self, first: Mapping[str, Any] | None) -> None:
        w = self._w
        if first is not None:
            w.add_metadata("units", _units_metadata(first))
        w.add_channel(TOPIC_JOINT, JOINT_SCHEMA)
        for t in TOPIC_MUSCLE:
            w.add_channel(t, MUSCLE_SCHEMA)
        w.add_channel(TOPIC_UNITS, UNITS_SCHEMA)
        w.add_channel(TOPIC_MN, SPIKES_SCHEMA)
        w.add_channel(TOPIC_SENSORY, SPIKES_SCHEMA)
        w.add_channel(TOPIC_COMMAND, SPIKES_SCHEMA)
        w.add_channel(TOPIC_AFFERENTS, afferents_schema(first["afferent_names"] if first else []))
        w.add_channel(TOPIC_CONTACT, CONTACT_SCHEMA)
        w.add_channel(TOPIC_TF, fx.load_schema(fx.SCHEMA_FRAME_TRANSFORM))
        w.add_channel(TOPIC_SCENE, fx.load_schema(fx.SCHEMA_SCENE_UPDATE))
        self._open = True

    def write_steps(self, tr: Mapping[str, Any], k0: int) -> None:
        """Write steps ``k0 .. k0 + n - 1`` of the current episode from trace ``tr`` (``n``
        steps); ``k0`` must be the number of its steps written so far."""
        if k0 != self._n:
            raise ValueError(f"k0: expected {self._n} (the steps of episode {self._episode} "
                             f"written so far), got {k0}")
        if not self._open:
            self._channels(tr)
        w, ep, offset_ns = self._w, self._episode, self._offset_ns
        n = len(tr["theta"])
        dt_ns = int(round(tr["dt_s"] * 1e9))
        self._dt_ns = dt_ns
        names, types = list(tr["unit_names"]), list(tr["unit_types"])
        muscle = [int(m) for m in tr["unit_muscle"]]
        snames = list(tr["sensory_names"])
        anames = list(tr["afferent_names"])
        theta, omega, target = (_fl(tr[key]) for key in ("theta", "omega", "target"))
        length, vel, force = (np.asarray(tr[key], np.float64) for key in ("length", "velocity", "force"))
        qc, c0, tsec = (np.asarray(tr[key], np.float64) for key in ("q_c", "c0", "t_sec"))
        pulses = np.asarray(tr["pulses"]).astype(int)
        mn = np.asarray(tr["mn_spikes"]).astype(int)
        ss = np.asarray(tr["sensory_spikes"]).astype(int)
        cs = np.asarray(tr["command_spikes"]).astype(int)
        cnames = list(tr["command_names"])
        ext = _fl(tr["ext_torque"])
        limit = np.asarray(tr["limit"]) > 0
        aff = np.asarray(tr["afferents"], np.float64)
        contact = np.asarray(tr["contact"], np.float64)
        th_draw = np.asarray(tr["theta"], np.float64)
        geometry = self.geometry
        for i in range(n):
            k = k0 + i
            t_ns = offset_ns + (k + 1) * dt_ns
            base = {"episode": ep, "t_s": (k + 1) * tr["dt_s"]}
            th, tg = theta[i], target[i]
            w.write(TOPIC_JOINT, {**base, "theta_rad": th, "omega_rad_per_s": omega[i],
                                  "target_rad": tg,
                                  "theta_deg": None if th is None else math.degrees(th),
                                  "target_deg": None if tg is None else math.degrees(tg),
                                  "ext_torque_Nm": ext[i], "limit": bool(limit[i])}, t_ns)
            for m in range(2):
                w.write(TOPIC_MUSCLE[m], {**base, "muscle": m + 1, "length_m": _f(length[i, m]),
                                          "velocity_m_per_s": _f(vel[i, m]),
                                          "force_N": _f(force[i, m])}, t_ns)
            w.write(TOPIC_UNITS, {**base, "names": names, "types": types, "muscle": muscle,
                                  "q_c_gf": _fl(qc[i]), "c0_gf": _fl(c0[i]),
                                  "t_sec_gf": _fl(tsec[i]),
                                  "pulse": pulses[i].tolist()}, t_ns)
            w.write(TOPIC_MN, {**base, "names": names, "count": mn[i].tolist(),
                               "fired": np.nonzero(mn[i])[0].tolist()}, t_ns)
            w.write(TOPIC_SENSORY, {**base, "names": snames, "count": ss[i].tolist(),
                                    "fired": np.nonzero(ss[i])[0].tolist()}, t_ns)
            w.write(TOPIC_COMMAND, {**base, "names": cnames, "count": cs[i].tolist(),
                                    "fired": np.nonzero(cs[i])[0].tolist()}, t_ns)
            w.write(TOPIC_AFFERENTS, {**base, **dict(zip(anames, _fl(aff[i])))}, t_ns)
            w.write(TOPIC_CONTACT, {**base, "force_N": _f(contact[i]),
                                    "in_contact": bool(contact[i] > 0.0)}, t_ns)
            w.write(TOPIC_TF, fx.limb_transform(th_draw[i], t_ns), t_ns)
            w.write(TOPIC_SCENE, fx.limb_scene(geometry, th_draw[i], (force[i, 0], force[i, 1]),
                                               contact[i], t_ns), t_ns)
        for t in STEP_TOPICS:
            self.counts[t] += n
        self._n += n

    def end_episode(self) -> None:
        """The current episode is complete; the next ``write_steps`` starts the next one."""
        self._offset_ns += self._n * self._dt_ns + EPISODE_GAP_NS
        self._episode += 1
        self._n = 0

    def close(self) -> None:
        """Finish the file and move it into place (atomically)."""
        if not self._open:
            self._channels(None)
        self._w.finish()
        self._fh.flush()
        os.fsync(self._fh.fileno())
        self._fh.close()
        os.replace(self._tmp, self.path)

    def abort(self) -> None:
        """Drop the partial file (the target path is left as it was)."""
        self._fh.close()
        self._tmp.unlink(missing_ok=True)

    def __enter__(self) -> "ReplayLogWriter":
        return self

    def __exit__(self, exc_type, *exc) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()
