"""The gimbal, stick and grip as simple rerun shapes posed by the simulated angles.

Shapes come from the compiled MJCF (``assets/sidestick.xml``, visual geoms kept): boxes,
capsules and spheres per body, in the body frame. The entity tree mirrors MuJoCo's body tree
(``gimbal`` = world, ``gimbal/roll_frame``, ``gimbal/roll_frame/stick``, ...), so rerun composes
the hinge rotations as MuJoCo does. Quaternions: MuJoCo stores w, x, y, z; rerun takes x, y, z, w
(:func:`xyzw`).
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Sequence

import mujoco
import numpy as np
import pyarrow as pa
import rerun as rr
from rerun.chunk import Chunk

from ..base.assets import MJCF
from ..base.units import AXES
from ..plant import PlantChanges, build_model

GRIP_GEOM = "grip"      # drawn in the controller's colour
LABEL_SITE = "grip_mid"  # the controller's name is written 0.05 m above it
FORCE_SCALE = 0.005     # m of arrow per N of the pilot's grip force


def xyzw(q_wxyz: np.ndarray) -> np.ndarray:
    """MuJoCo quaternion(s) (w, x, y, z) -> rerun's order (x, y, z, w)."""
    q = np.asarray(q_wxyz, dtype=float)
    return q[..., [1, 2, 3, 0]]


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a b of quaternions in (x, y, z, w) order (broadcasting)."""
    ax, ay, az, aw = np.moveaxis(np.asarray(a, dtype=float), -1, 0)
    bx, by, bz, bw = np.moveaxis(np.asarray(b, dtype=float), -1, 0)
    return np.stack([aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz], axis=-1)


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Vector(s) v rotated by unit quaternion(s) q (x, y, z, w)."""
    q = np.asarray(q, dtype=float)
    u, w = q[..., :3], q[..., 3:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def hinge(axis: Sequence[float], angle: np.ndarray) -> np.ndarray:
    """Quaternions (N, 4), x, y, z, w, of rotations by ``angle`` (N,) rad about a unit axis."""
    half = 0.5 * np.asarray(angle, dtype=float)
    return np.concatenate([np.sin(half)[:, None] * np.asarray(axis, dtype=float)[None, :],
                           np.cos(half)[:, None]], axis=1)


def static_chunk(*archetypes) -> Chunk:
    """The archetypes as one static chunk, a template to place with ``with_entity_path``:
    sending prebuilt chunks costs a tenth of ``rr.log`` (whose Python side dominates)."""
    columns = [rr.ComponentColumn(batch.component_descriptor(), batch,
                                  lengths=[len(batch.as_arrow_array())])
               for archetype in archetypes for batch in archetype.as_component_batches()]
    return Chunk.from_columns("/", [], columns)


class ArrowBatch:
    """An arrow array as a component batch (what ``rr.ComponentColumn`` wraps)."""

    def __init__(self, array: pa.Array):
        self.array = array

    def as_arrow_array(self) -> pa.Array:
        return self.array


# rerun's own arrow type of one quaternion (fixed-size list of 4 float32, items not null)
_QUATERNION = next(iter(rr.Transform3D.columns(quaternion=[[0.0, 0.0, 0.0, 1.0]]))) \
    .as_arrow_array().type.value_type


def quaternion_column(q: np.ndarray) -> rr.ComponentColumn:
    """``Transform3D:quaternion`` of (N, 4) x, y, z, w rows, one per time: the column
    ``rr.Transform3D.columns`` builds, made by one pyarrow call."""
    q = np.ascontiguousarray(q, dtype=np.float32)
    values = pa.FixedSizeListArray.from_arrays(pa.array(q.ravel()), type=_QUATERNION)
    return rr.ComponentColumn(rr.Transform3D.descriptor_quaternion(), ArrowBatch(values),
                              offsets=np.arange(len(q) + 1, dtype=np.int32))


def gimbal(changes: PlantChanges = PlantChanges(), mjcf: str | Path = MJCF) -> "Gimbal":
    """The :class:`Gimbal` drawing a plant. What it draws depends only on the MJCF and on
    whether a hand is on the grip, so one is built per such pair (compiling the model and
    converting its shapes is most of the cost of logging them)."""
    return _gimbal(changes.hand_mass > 0, str(mjcf))


@functools.lru_cache(maxsize=8)
def _gimbal(hand: bool, mjcf: str) -> "Gimbal":
    return Gimbal(hand, mjcf)


class Gimbal:
    """Body tree and shapes of the visual model; logs them under a root entity."""

    def __init__(self, hand: bool = False, mjcf: str | Path = MJCF):
        # the hand's mass only decides whether it is drawn (hands-off: transparent)
        m = self.model = build_model(PlantChanges(hand_mass=1.0 if hand else 0.0), mjcf,
                                     visual=True)
        self.paths: list[str] = []   # per body, relative to the root ("" = world)
        self.hinges: dict[int, tuple[str, np.ndarray]] = {}   # body id -> (axis name, axis)
        for b in range(m.nbody):
            parent = self.paths[m.body_parentid[b]] if b else ""
            self.paths.append(f"{parent}/{rr.escape_entity_path_part(m.body(b).name)}" if b
                              else "")
            for j in range(m.body_jntadr[b], m.body_jntadr[b] + m.body_jntnum[b]):
                name = m.joint(j).name
                if m.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE or name not in AXES \
                        or np.any(m.jnt_pos[j] != 0) or m.body_jntnum[b] != 1:
                    raise ValueError(f"body {m.body(b).name!r}: only one hinge named after an "
                                     f"axis {AXES}, at the body origin, can be drawn")
                self.hinges[b] = (name, m.jnt_axis[j].copy())
        grip, site = m.geom(GRIP_GEOM), m.site(LABEL_SITE)
        if grip.bodyid[0] != site.bodyid[0]:
            raise ValueError(f"geom {GRIP_GEOM!r} and site {LABEL_SITE!r} must share a body")
        self._grip = (int(grip.id), int(grip.bodyid[0]), site.pos + (0.0, 0.0, 0.05))
        self._site = site.pos.copy()
        # Built once, as static chunks: converting shapes is most of the cost of logging
        # them. All of a body's shapes sit on the body's own entity (one chunk per body).
        self._world = self._shapes(0, skip=grip.id)
        self._static: list[tuple[str, Chunk]] = []   # (path relative to the root, chunk)
        for b in range(1, m.nbody):
            parts: list[object] = []
            shapes = self._shapes(b, skip=grip.id)
            childless = not np.any(m.body_parentid[1:] == b)
            if (np.any(m.body_pos[b] != 0) or b not in self.hinges) \
                    and (shapes or not childless or b == self._grip[1]):
                # a hinged body gets its rotation over time: only its translation is static
                fixed = {} if b in self.hinges else {"quaternion": xyzw(m.body_quat[b])}
                parts.append(rr.Transform3D(translation=m.body_pos[b], **fixed))
            if parts + shapes:   # none: nothing to draw (the hands-off hand)
                self._static.append((self.paths[b], static_chunk(*parts, *shapes)))
        self._placed: dict[tuple[float, ...], Chunk] = {}    # offset -> world body
        self._marks: dict[tuple, Chunk] = {}                 # (colour, label) -> grip, label

    def static_chunks(self, root: str, color: Sequence[int], label: str,
                      offset: Sequence[float] = (0.0, 0.0, 0.0)) -> list[Chunk]:
        """Shapes and fixed transforms as static chunks under ``root``: placed at ``offset``
        m, the grip in ``color`` (RGB) and ``label`` above it (at ``.../stick/grip``)."""
        key = (tuple(int(c) for c in color), label)
        g, body, at = self._grip
        if key not in self._marks:
            self._marks[key] = static_chunk(*self._shapes(body, only=g, color=key[0]), rr.Points3D(
                [at], radii=0.004, colors=[key[0]], labels=[label], show_labels=True))
        where = tuple(float(x) for x in offset)
        if where not in self._placed:
            self._placed[where] = static_chunk(rr.Transform3D(translation=where), *self._world)
        return ([self._placed[where].with_entity_path(root)]
                + [chunk.with_entity_path(root + rel) for rel, chunk in self._static]
                + [self._marks[key].with_entity_path(f"{root}{self.paths[body]}/grip")])

    def send_pose(self, rec: rr.RecordingStream, root: str, time: rr.TimeColumn,
                  angles: np.ndarray) -> None:
        """Hinge rotations over time; ``angles`` (N, 2) rad in the order pitch, roll."""
        m = self.model
        for b, (axis_name, axis) in self.hinges.items():
            q = hinge(axis, angles[:, AXES.index(axis_name)])
            if np.any(m.body_quat[b] != (1.0, 0.0, 0.0, 0.0)):
                q = quat_mul(xyzw(m.body_quat[b]), q)
            rec.send_columns(root + self.paths[b], indexes=[time], columns=[quaternion_column(q)])

    def send_force(self, rec: rr.RecordingStream, root: str, time: rr.TimeColumn,
                   force: np.ndarray, scale: float = FORCE_SCALE) -> None:
        """The pilot's grip force over time as an arrow at the grip middle point, in the
        stick's frame (so it tilts with it): ``force`` (N, 2) N, pitch (along +x, the
        direction positive pitch moves the grip) and roll (along -y)."""
        body = self._grip[1]
        n = len(force)
        vectors = np.zeros((n, 3))
        vectors[:, 0], vectors[:, 1] = scale * force[:, 0], -scale * force[:, 1]
        columns = rr.Arrows3D.columns(vectors=vectors, origins=np.tile(self._site, (n, 1)))
        rec.send_columns(f"{root}{self.paths[body]}/pilot_force", indexes=[time],
                         columns=columns)

    def _shapes(self, body: int, skip: int = -1, only: int | None = None,
                color: Sequence[int] | None = None) -> list[object]:
        """The body's visible geoms by kind (``only`` one geom, or all but ``skip``), in their
        MJCF colours or in ``color`` (RGB)."""
        m = self.model
        kinds: dict[int, list[int]] = {}
        for g in range(m.body_geomadr[body], m.body_geomadr[body] + m.body_geomnum[body]):
            # the hands-off hand is transparent: not drawn
            if (g == only if only is not None else g != skip) and m.geom_rgba[g][3] > 0:
                kinds.setdefault(int(m.geom_type[g]), []).append(g)

        def colors(ids):
            if color is not None:
                return [list(color) + [255]] * len(ids)
            return np.round(255 * m.geom_rgba[ids]).astype(np.uint8)

        out: list[object] = []
        solid = rr.components.FillMode.Solid
        if ids := kinds.get(mujoco.mjtGeom.mjGEOM_BOX):
            out.append(rr.Boxes3D(half_sizes=m.geom_size[ids], centers=m.geom_pos[ids],
                                  quaternions=xyzw(m.geom_quat[ids]), colors=colors(ids),
                                  fill_mode=solid))
        if ids := kinds.get(mujoco.mjtGeom.mjGEOM_CAPSULE):
            # MuJoCo: centred on pos, half-length size[1] along local z; rerun: from the
            # origin along +z for ``length``
            q = xyzw(m.geom_quat[ids])
            half = m.geom_size[ids, 1]
            start = m.geom_pos[ids] - quat_rotate(q, np.stack([0 * half, 0 * half, half], 1))
            out.append(rr.Capsules3D(lengths=2 * half, radii=m.geom_size[ids, 0],
                                     translations=start, quaternions=q, colors=colors(ids),
                                     fill_mode=solid))
        if ids := kinds.get(mujoco.mjtGeom.mjGEOM_SPHERE):
            r = m.geom_size[ids, 0]
            out.append(rr.Ellipsoids3D(half_sizes=np.stack([r, r, r], 1),
                                       centers=m.geom_pos[ids], colors=colors(ids),
                                       fill_mode=solid))
        return out
