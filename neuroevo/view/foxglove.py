"""Foxglove messages that draw the moving limb in Foxglove's 3D panel.

Uses Foxglove's well-known schemas exactly as Foxglove publishes them (copied
unchanged into ``neuroevo/view/schemas/``, MIT licence in ``FOXGLOVE_LICENSE``):
``foxglove.FrameTransform`` and ``foxglove.SceneUpdate``; ``load_schema(name)``
returns one.

Scene (the seed's fig. 1, in the x-z plane of frame ``"world"``, z up, metres):

- the pivot is the origin; the fixed bone runs from the pivot up the +z axis
  and carries both muscle origins at ``L2`` (point ``O = (0, 0, L2)``);
- the limb's axis is ``u(theta) = (sin theta, 0, cos theta)``: theta = 0 folds it
  onto the fixed bone, theta = pi hangs it straight down (where gravity pulls it,
  seed-notes item 6). Frame ``"limb"`` is the limb's own frame: its +x axis is
  ``u(theta)``, a rotation of ``theta - pi/2`` about +y (``limb_transform``);
- the limb cylinder spans ``-L3 .. L1 + L4`` along limb x (radius ``radius_m``);
- muscle 1 is the line from ``O`` to the insertion ``L1 u(theta)``, muscle 2
  from ``O`` to ``-L3 u(theta)``: their lengths are the seed's (3c), (3d)
  (``|O - L1 u|^2 = L1^2 + L2^2 - 2 L1 L2 cos theta``); their colour goes from
  pale to deep red with force / peak force;
- with the obstacle on, a grey plate along ``u(obstacle_angle)`` around the
  contact arm, drawn orange while the contact force is non-zero.

Public API: ``LimbGeometry`` (``.from_params(plant_params)``; ``obstacle_dir`` +1: the
obstacle occupies theta > angle),
``limb_transform(theta, t_ns)``, ``limb_scene(geom, theta, forces_N, contact_N, t_ns)``,
``load_schema(name)``, ``timestamp(t_ns)``, ``FRAME_WORLD``, ``FRAME_LIMB``.
"""

from __future__ import annotations

import json
import math
from functools import lru_cache
from importlib import resources
from typing import Any, NamedTuple

FRAME_WORLD = "world"
FRAME_LIMB = "limb"
SCHEMA_FRAME_TRANSFORM = "foxglove.FrameTransform"
SCHEMA_SCENE_UPDATE = "foxglove.SceneUpdate"
LINE_STRIP = 0
LINE_LIST = 2

_IDENTITY = {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}
_ZERO_DURATION = {"sec": 0, "nsec": 0}


@lru_cache(maxsize=None)
def _schema_text(name: str) -> str:
    fname = name.split(".", 1)[1] + ".json"  # foxglove.SceneUpdate -> SceneUpdate.json
    return resources.files("neuroevo.view").joinpath("schemas", fname).read_text("utf-8")


def load_schema(name: str) -> dict:
    """Foxglove's published JSON schema ``name`` (e.g. ``"foxglove.SceneUpdate"``);
    its ``"title"`` is ``name``."""
    schema = json.loads(_schema_text(name))
    if schema.get("title") != name:
        raise ValueError(f"schema file for {name} has title {schema.get('title')!r}")
    return schema


def timestamp(t_ns: int) -> dict:
    """Foxglove ``time`` ``{"sec", "nsec"}`` of a non-negative time in ns."""
    t = int(t_ns)
    if t < 0:
        raise ValueError(f"negative time {t} ns")
    return {"sec": t // 1_000_000_000, "nsec": t % 1_000_000_000}


class LimbGeometry(NamedTuple):
    """Drawing geometry [m] (seed fig. 1). ``obstacle_angle_rad`` is None without
    an obstacle; ``peak_force_N`` scales the muscle colours (per muscle)."""

    L1_m: float
    L2_m: float
    L3_m: float
    L4_m: float
    radius_m: float
    obstacle_angle_rad: float | None
    obstacle_arm_m: float
    peak_force_N: tuple[float, float]
    obstacle_dir: int = 1

    @classmethod
    def from_params(cls, p: Any) -> "LimbGeometry":
        """From a ``plant.PlantParams`` (fields ``L1_m``..``L4_m``, ``radius_m``,
        ``obstacle_enabled``, ``obstacle_angle_rad``, ``obstacle_arm_resolved_m``)."""
        L1, L2, L3, L4 = (float(getattr(p, k)) for k in ("L1_m", "L2_m", "L3_m", "L4_m"))
        obstacle = bool(getattr(p, "obstacle_enabled", False))
        arm = getattr(p, "obstacle_arm_resolved_m", None)
        arm = float(arm) if arm is not None else L1 + L4
        try:  # (41): whole-muscle max force [gf] x f x gf->N
            gf = p.max_force_gf
            f = float(p.force_multiplier)
            peak = (float(gf[0]) * f * 9.807e-3, float(gf[1]) * f * 9.807e-3)
        except (AttributeError, TypeError, IndexError):
            peak = (1.0, 1.0)
        return cls(L1, L2, L3, L4, float(getattr(p, "radius_m", 0.01)),
                   float(p.obstacle_angle_rad) if obstacle else None, arm, peak,
                   int(getattr(p, "obstacle_dir", 1)))


def _axis(theta: float) -> tuple[float, float, float]:
    """Unit vector of the limb's axis in the world frame."""
    return (math.sin(theta), 0.0, math.cos(theta))


def _rot_y(angle: float) -> dict:
    """Quaternion of a rotation by ``angle`` [rad] about +y."""
    return {"x": 0.0, "y": math.sin(0.5 * angle), "z": 0.0, "w": math.cos(0.5 * angle)}


def _finite(theta: float) -> float:
    return float(theta) if math.isfinite(theta) else math.pi


def limb_transform(theta: float, t_ns: int) -> dict:
    """``foxglove.FrameTransform`` world -> limb at joint angle ``theta`` [rad]
    (a non-finite theta, from a diverged episode, is drawn hanging at pi)."""
    th = _finite(theta)
    return {
        "timestamp": timestamp(t_ns),
        "parent_frame_id": FRAME_WORLD,
        "child_frame_id": FRAME_LIMB,
        "translation": {"x": 0.0, "y": 0.0, "z": 0.0},
        "rotation": _rot_y(th - 0.5 * math.pi),
    }


def _color(r: float, g: float, b: float, a: float = 1.0) -> dict:
    return {"r": float(r), "g": float(g), "b": float(b), "a": float(a)}


def _pose(x=0.0, y=0.0, z=0.0, orientation=None) -> dict:
    return {"position": {"x": float(x), "y": float(y), "z": float(z)},
            "orientation": dict(orientation or _IDENTITY)}


def _entity(eid: str, frame: str, t: dict, **prims) -> dict:
    ent = {"timestamp": t, "frame_id": frame, "id": eid, "lifetime": dict(_ZERO_DURATION),
           "frame_locked": frame == FRAME_LIMB, "metadata": []}
    for k in ("arrows", "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models"):
        ent[k] = prims.get(k, [])
    return ent


def _line(points, color: dict, thickness: float, kind: int = LINE_STRIP) -> dict:
    return {"type": kind, "pose": _pose(), "thickness": float(thickness),
            "scale_invariant": False,
            "points": [{"x": float(p[0]), "y": float(p[1]), "z": float(p[2])} for p in points],
            "color": color, "colors": [], "indices": []}


def _muscle_color(force: float, peak: float) -> dict:
    s = force / peak if peak > 0.0 and math.isfinite(force) else 0.0
    s = min(max(s, 0.0), 1.0)
    return _color(1.0, 0.8 * (1.0 - s), 0.8 * (1.0 - s), 1.0)


def limb_scene(geom: LimbGeometry, theta: float, forces_N: tuple[float, float],
               contact_N: float, t_ns: int) -> dict:
    """``foxglove.SceneUpdate`` drawing the fixed bone, pivot, limb, both muscles
    and (if on) the obstacle at angle ``theta`` [rad], muscle forces ``forces_N``
    [N] and obstacle contact force ``contact_N`` [N], at time ``t_ns``."""
    th = _finite(theta)
    t = timestamp(t_ns)
    L1, L2, L3, L4, r = geom.L1_m, geom.L2_m, geom.L3_m, geom.L4_m, geom.radius_m
    bone_len = 1.25 * L2
    bone = _entity("fixed_bone", FRAME_WORLD, t,
                   cylinders=[{"pose": _pose(0.0, 0.0, 0.5 * bone_len), "size":
                               {"x": 2 * r, "y": 2 * r, "z": bone_len},
                               "bottom_scale": 1.0, "top_scale": 1.0,
                               "color": _color(0.85, 0.82, 0.72)}],
                   spheres=[{"pose": _pose(), "size": {"x": 3 * r, "y": 3 * r, "z": 3 * r},
                             "color": _color(0.3, 0.3, 0.3)},
                            {"pose": _pose(0.0, 0.0, L2), "size": {"x": 1.5 * r, "y": 1.5 * r,
                                                                   "z": 1.5 * r},
                             "color": _color(0.6, 0.1, 0.1)}])
    limb_len = L3 + L1 + L4
    # cylinder axis is its local z; turn it onto limb x (rotation +pi/2 about y)
    limb = _entity("limb", FRAME_LIMB, t,
                   cylinders=[{"pose": _pose(0.5 * (L1 + L4 - L3), 0.0, 0.0, _rot_y(0.5 * math.pi)),
                               "size": {"x": 2 * r, "y": 2 * r, "z": limb_len},
                               "bottom_scale": 1.0, "top_scale": 1.0,
                               "color": _color(0.93, 0.9, 0.8)}],
                   spheres=[{"pose": _pose(L1, 0.0, 0.0), "size": {"x": 1.5 * r, "y": 1.5 * r,
                                                                    "z": 1.5 * r},
                             "color": _color(0.6, 0.1, 0.1)},
                            {"pose": _pose(-L3, 0.0, 0.0), "size": {"x": 1.5 * r, "y": 1.5 * r,
                                                                     "z": 1.5 * r},
                             "color": _color(0.1, 0.1, 0.6)}])
    ux, uy, uz = _axis(th)
    origin = (0.0, 0.0, L2)
    ins1 = (L1 * ux, L1 * uy, L1 * uz)       # muscle 1 inserts at L1 on the limb
    ins2 = (-L3 * ux, -L3 * uy, -L3 * uz)    # muscle 2 behind the pivot, at -L3
    f1, f2 = (float(forces_N[0]), float(forces_N[1]))
    muscles = _entity("muscles", FRAME_WORLD, t,
                      lines=[_line([origin, ins1], _muscle_color(f1, geom.peak_force_N[0]), 1.2 * r),
                             _line([origin, ins2], _muscle_color(f2, geom.peak_force_N[1]), 1.2 * r)],
                      texts=[])
    entities = [bone, limb, muscles]
    if geom.obstacle_angle_rad is not None:
        a = geom.obstacle_angle_rad
        vx, _, vz = _axis(a)
        arm = geom.obstacle_arm_m
        touching = math.isfinite(contact_N) and contact_N > 0.0
        col = _color(1.0, 0.55, 0.0) if touching else _color(0.5, 0.5, 0.5)
        # a plate just beside the contact line, on the side the obstacle occupies
        # (d u / d theta = (cos a, 0, -sin a) points toward larger theta), 40 % of the
        # arm long around the contact point
        off = 1.5 * r
        sgn = 1.0 if geom.obstacle_dir >= 0 else -1.0
        nx, nz = sgn * math.cos(a), -sgn * math.sin(a)
        p0 = (0.8 * arm * vx + off * nx, 0.0, 0.8 * arm * vz + off * nz)
        p1 = (1.2 * arm * vx + off * nx, 0.0, 1.2 * arm * vz + off * nz)
        entities.append(_entity("obstacle", FRAME_WORLD, t, lines=[_line([p0, p1], col, 2.0 * r)]))
    return {"deletions": [], "entities": entities}
