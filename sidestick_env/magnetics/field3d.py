"""3D field of the segmented Halbach arcs (magpylib) and the Lorentz torque of the winding.

Magnets. Each Halbach segment is a magpylib ``Cuboid``: radial thickness x arc length at its mean
radius (the sector's area) x the active length, polarised along the ideal Halbach direction at
its centre (DESIGN §3: Cuboids are ~100x faster than ``CylinderSegment``; on a full ring they
give the fundamental to about 0.2 % per arc and 0.02 % for both). In the rotor frame
(psi = phi - theta) the arcs span ``|psi| <= alpha_r / 2``, whole segments, with the radial
polarisation ``sin(p psi_c)`` of :mod:`.closed_form`; the non-entire arc's ends and the axial
ends are simply where the magnets stop.

Rotor field, once. Fields add and a segment's field turns with it, so the rotor field comes
from one segment per arc and per polarisation direction (radial, tangential) computed on a polar
grid (Gauss nodes in r and z, uniform in psi with a step dividing the segment width); every
segment, and every rotor angle, is then a shift along psi.

Torque (paper eq. 4-5). The winding is ironless and lies on the cylinder, so only the axial
current density meets a tangential force: ``T = -integral r J_z B_r dV`` on the rotor (the
reaction). Each 60-degree band carries ``N_b i / A_b``: its straight part over the active
length, and its end windings, half circles of diameter one pole pitch on the winding cylinder
whose conductors bend toward the coil's other band (their axial component sees the fringe field
beyond the magnet ends). Both axial halves are alike (B_r is even in z). Band integrals over psi
come from the antiderivative of a cubic spline of the radially weighted field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import magpylib as magpy
import numpy as np
from scipy.interpolate import CubicSpline

from .closed_form import bands, remanence
from .design import ActuatorDesign
from .torque_map import MAP_RANGE, TorqueMap

ARCS = ("inner", "outer")


@dataclass(frozen=True)
class Quadrature:
    """Resolution of the 3D torque integral (for the reference design the defaults agree with
    doubled resolutions to ~1e-5 of the phase torques)."""

    n_radial: int = 6          # Gauss-Legendre nodes across the winding thickness
    n_axial: int = 10          # Gauss-Legendre nodes over half the active length
    n_end: int = 8             # Gauss-Legendre nodes along a quarter of the end-winding arc
    psi_per_segment: int = 10  # field samples per magnet segment along psi (even)
    end_windings: bool = True  # include the end windings' axial current in the fringe field

    def __post_init__(self) -> None:
        for name in ("n_radial", "n_axial", "n_end", "psi_per_segment"):
            v = getattr(self, name)
            if not isinstance(v, int) or v < 1:
                raise ValueError(f"quadrature: {name} = {v!r} must be a whole number >= 1")
        if self.psi_per_segment % 2:
            raise ValueError(f"quadrature: psi_per_segment = {self.psi_per_segment} must be even "
                             f"(segment centres must fall on the psi grid)")

    def describe(self) -> str:
        ends = "with" if self.end_windings else "without"
        return (f"{self.n_radial} radial x ({self.n_axial} axial + {self.n_end} end-winding) "
                f"Gauss nodes, {self.psi_per_segment} psi samples per segment, {ends} end "
                f"windings")


# --- magnets ---------------------------------------------------------------------------------
def segment_width(design: ActuatorDesign) -> float:
    """Angular width of one Halbach segment, rad."""
    return design.pole_pitch / design.segments_per_pole


def segment_centres(design: ActuatorDesign, full_ring: bool = False) -> np.ndarray:
    """Rotor-frame centres of the segments (rad): the rotor arc, or a full ring of 2p poles."""
    poles = 2 * design.pole_pairs if full_ring else design.poles
    n = poles * design.segments_per_pole
    return (np.arange(n) + 0.5 - n / 2) * segment_width(design)


def polarisation(design: ActuatorDesign, arc: str, centres: np.ndarray) -> np.ndarray:
    """Ideal Halbach polarisation direction at the segment centres as (radial, tangential)
    components, shape (n, 2): the inner arc (field outward) turns as ``(sin, cos)(p psi)``,
    the outer arc (field inward) as ``(sin, -cos)(p psi)``; both give ``B_r ~ sin(p psi)``
    between them."""
    if arc not in ARCS:
        raise ValueError(f"arc = {arc!r}: allowed {ARCS}")
    p = design.pole_pairs
    sign = 1.0 if arc == "inner" else -1.0
    return np.stack([np.sin(p * centres), sign * np.cos(p * centres)], axis=1)


def arc_radii(design: ActuatorDesign, arc: str) -> tuple[float, float]:
    if arc not in ARCS:
        raise ValueError(f"arc = {arc!r}: allowed {ARCS}")
    return design.inner_magnet_radii if arc == "inner" else design.outer_magnet_radii


def _cuboid(design: ActuatorDesign, arc: str, centre: float, pol_rt: tuple[float, float],
            br: float, length: float) -> magpy.magnet.Cuboid:
    """One segment as a Cuboid at rotor-frame angle ``centre`` (rad), polarisation ``br`` (T)
    along (radial, tangential) components ``pol_rt``."""
    from scipy.spatial.transform import Rotation

    r1, r2 = arc_radii(design, arc)
    rm = (r1 + r2) / 2
    return magpy.magnet.Cuboid(
        dimension=(r2 - r1, rm * segment_width(design), length),
        polarization=(br * pol_rt[0], br * pol_rt[1], 0.0),
        position=(rm * math.cos(centre), rm * math.sin(centre), 0.0),
        orientation=Rotation.from_euler("z", centre))


def halbach_magnets(design: ActuatorDesign, arcs: str = "both", full_ring: bool = False,
                    length: float | None = None, magnet_temperature: float = 20.0,
                    theta: float = 0.0) -> magpy.Collection:
    """The segmented arcs as Cuboids, rotor at angle theta (rad); ``length`` (m) defaults to the
    active length (a long one approximates the 2D closed form)."""
    if arcs not in ("inner", "outer", "both"):
        raise ValueError(f"arcs = {arcs!r}: allowed 'inner', 'outer', 'both'")
    length = design.active_length if length is None else length
    br = remanence(design, magnet_temperature)
    centres = segment_centres(design, full_ring)
    out = magpy.Collection()
    for arc in ARCS:
        if arcs in (arc, "both"):
            for c, m in zip(centres + theta, polarisation(design, arc, centres)):
                out.add(_cuboid(design, arc, float(c), (float(m[0]), float(m[1])), br, length))
    return out


def radial_component(b: np.ndarray, points: np.ndarray) -> np.ndarray:
    """B_r (T) of field vectors ``b`` at ``points`` (both (..., 3), m)."""
    phi = np.arctan2(points[..., 1], points[..., 0])
    return b[..., 0] * np.cos(phi) + b[..., 1] * np.sin(phi)


def airgap_field(design: ActuatorDesign, psi: np.ndarray, r: float | None = None, z: float = 0.0,
                 arcs: str = "both", magnet_temperature: float = 20.0) -> np.ndarray:
    """3D B_r (T) at rotor-frame angles psi (rad), radius r (m, default: the winding's mean),
    height z (m), straight from magpylib (for plots and checks)."""
    r = design.winding_radius if r is None else r
    psi = np.asarray(psi, dtype=float)
    pts = np.stack([r * np.cos(psi), r * np.sin(psi), np.full_like(psi, z)], axis=-1)
    mags = halbach_magnets(design, arcs, magnet_temperature=magnet_temperature)
    return radial_component(magpy.getB(mags, pts.reshape(-1, 3)).reshape(pts.shape), pts)


# --- the rotor field on the winding's integration grid ----------------------------------------
def _gauss(a: float, b: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(n)
    return (a + b) / 2 + (b - a) / 2 * x, (b - a) / 2 * w


@dataclass(frozen=True)
class RotorField:
    """Radially weighted rotor field ``P(psi) = sum_i w_i r_i^2 B_r(r_i, psi, z)`` (T m^3/m) at
    the axial nodes of the active half (``active``) and of the end windings (``end``), on the
    uniform rotor-frame grid ``psi`` (rad)."""

    psi: np.ndarray
    active: np.ndarray        # (n_axial, n_psi), one row per axial node
    active_weights: np.ndarray  # (n_axial,), m
    end: np.ndarray           # (n_end, n_psi)
    end_weights: np.ndarray   # (n_end,), m (the axial component of the arc element)
    end_shift: np.ndarray     # (n_end,), rad: how far the conductors have bent toward the coil


def rotor_field(design: ActuatorDesign, psi_max: float, quad: Quadrature = Quadrature(),
                magnet_temperature: float = 20.0) -> RotorField:
    """The rotor field for ``|psi| <= psi_max`` (rad) by superposing shifted single segments."""
    h = segment_width(design) / quad.psi_per_segment
    centres = segment_centres(design)
    steps = np.rint(centres / h).astype(int)  # segment centres in grid steps (exact: even n)
    n_out = int(math.ceil(psi_max / h)) + 2
    n_one = n_out + int(steps.max())          # one segment's field must reach every point
    psi_one = np.arange(-n_one, n_one + 1) * h
    r, wr = _gauss(*design.winding_radii, quad.n_radial)
    half = design.active_length / 2
    za, wa = _gauss(0.0, half, quad.n_axial)
    s, ws = _gauss(0.0, math.pi / 2, quad.n_end)
    he = design.end_turn_overhang
    ze = half + he * np.sin(s)
    z = np.concatenate([za, ze])
    pts = np.stack(np.broadcast_arrays(r[:, None, None] * np.cos(psi_one)[None, :, None],
                                       r[:, None, None] * np.sin(psi_one)[None, :, None],
                                       z[None, None, :]), axis=-1)
    flat = pts.reshape(-1, 3)
    br = remanence(design, magnet_temperature)
    n_psi = 2 * n_out + 1
    total = np.zeros((quad.n_radial, n_psi, z.size))
    for arc in ARCS:
        pol = polarisation(design, arc, centres)
        for k in range(2):  # unit radial, then unit tangential polarisation, centred at psi = 0
            unit = (1.0, 0.0) if k == 0 else (0.0, 1.0)
            one = radial_component(_cuboid(design, arc, 0.0, unit, br, design.active_length)
                                   .getB(flat).reshape(pts.shape), pts)
            for st, m in zip(steps, pol[:, k]):
                lo = n_one - n_out - st
                total += m * one[:, lo:lo + n_psi, :]
    weighted = np.einsum("i,ijk->kj", wr * r ** 2, total)  # (n_z, n_psi)
    return RotorField(psi=np.arange(-n_out, n_out + 1) * h,
                      active=weighted[:quad.n_axial], active_weights=wa,
                      end=weighted[quad.n_axial:], end_weights=ws * he * np.cos(s),
                      end_shift=design.pole_pitch / 2 * (1 - np.cos(s)))


# --- torque --------------------------------------------------------------------------------
def coil_direction(design: ActuatorDesign) -> np.ndarray:
    """+1 where a band's coil partner lies at +1 pole pitch, -1 where at -1 (per band).

    In each group of six bands (A, -C, B, -A, C, -B) the first three pair with the last three.
    """
    n = 3 * design.stator_poles
    return np.where(np.arange(n) % 6 < 3, 1.0, -1.0)


def phase_torques(design: ActuatorDesign, theta: np.ndarray, quad: Quadrature = Quadrature(),
                  magnet_temperature: float = 20.0) -> np.ndarray:
    """Torque on the rotor per ampere in each phase, N m/A, shape (len(theta), 3), at rotor
    angles theta (rad): the 3D counterpart of :func:`.closed_form.phase_torques`."""
    theta = np.atleast_1d(np.asarray(theta, dtype=float))
    centres, phase, sign = bands(design)
    w = design.band_width
    psi_max = design.stator_arc / 2 + float(np.abs(theta).max()) + w
    field = rotor_field(design, psi_max, quad, magnet_temperature)
    direction = coil_direction(design)
    lo = centres - w / 2
    hi = centres + w / 2

    def band_integrals(profile: np.ndarray, shift: float) -> np.ndarray:
        q = CubicSpline(field.psi, profile).antiderivative()
        off = (direction * shift)[None, :] - theta[:, None]
        return q(hi[None, :] + off) - q(lo[None, :] + off)  # (n_theta, n_bands)

    acc = band_integrals(field.active_weights @ field.active, 0.0)
    if quad.end_windings:
        for row, wgt, shift in zip(field.end, field.end_weights, field.end_shift):
            acc = acc + wgt * band_integrals(row, float(shift))
    r1, r2 = design.winding_radii
    density = design.conductors_per_band / (w * (r2 ** 2 - r1 ** 2) / 2)  # per ampere, 1/m^2
    per_band = -2.0 * density * sign[None, :] * acc  # both axial halves
    out = np.zeros((theta.size, 3))
    for k in range(3):
        out[:, k] = per_band[:, phase == k].sum(axis=1)
    return out


def method_name(quad: Quadrature) -> str:
    return ("3D magpylib: Cuboid Halbach segments, Lorentz force on the winding bands "
            f"({quad.describe()})")


def torque_map(design: ActuatorDesign, n_theta: int = 161, n_current: int = 5,
               quad: Quadrature = Quadrature()) -> TorqueMap:
    """The 3D torque map T(theta, i_q) over +-20 deg (and the i_d axis). The default 0.25 deg
    step resolves the ripple (its finest wiggles span ~1.5 deg); the map is linear in i_q (an
    ironless winding), so a few currents suffice."""
    theta = np.linspace(-MAP_RANGE, MAP_RANGE, n_theta)
    return TorqueMap.from_phase_torques(design, theta, phase_torques(design, theta, quad),
                                        method=method_name(quad), n_current=n_current)


# --- filament checks (independent of the grid above) -----------------------------------------
def polyline_torque(sources, vertices: np.ndarray, current: float, n_gauss: int = 8,
                    pieces: int = 1) -> np.ndarray:
    """Torque (N m, about the origin) of the Lorentz force on a current polyline: Gauss
    quadrature of ``r x (I dl x B)`` along each straight piece, B from magpylib."""
    v = np.asarray(vertices, dtype=float)
    a = np.repeat(v[:-1], pieces, axis=0)
    d = np.repeat(v[1:] - v[:-1], pieces, axis=0) / pieces
    a = a + np.tile(np.arange(pieces), len(v) - 1)[:, None] * d
    x, wg = np.polynomial.legendre.leggauss(n_gauss)
    t = (x + 1) / 2
    pts = a[:, None, :] + t[None, :, None] * d[:, None, :]
    b = magpy.getB(sources, pts.reshape(-1, 3)).reshape(pts.shape)
    force = current * np.cross(np.broadcast_to(d[:, None, :], pts.shape), b)
    return np.einsum("j,ijk->k", wg / 2, np.cross(pts, force))


def coil_vertices(design: ActuatorDesign, band: int, r: float | None = None, offset: float = 0.0,
                  n_arc: int = 48, n_side: int = 12) -> np.ndarray:
    """A closed filament of the coil through ``band`` (index) and its partner: straight sides
    over the active length at radius r (m), ``offset`` (rad) from the band centre, and
    half-circle end windings of diameter one pole pitch (``n_arc`` and ``n_side`` straight
    pieces); current +z in the band's straight side when the band's sign is +."""
    r = design.winding_radius if r is None else r
    centres, _, sign = bands(design)
    d = coil_direction(design)[band]
    start = centres[band] + offset
    half = design.active_length / 2
    he = design.end_turn_overhang
    s = np.linspace(0, math.pi, n_arc + 1)
    phi_top = start + d * design.pole_pitch / 2 * (1 - np.cos(s))
    z_top = half + he * np.sin(s)
    side = np.linspace(half, -half, n_side + 1)[1:-1]  # a straight side, downward
    phi = np.concatenate([phi_top, np.full(side.size, phi_top[-1]), phi_top[::-1],
                          np.full(side.size, start), [start]])
    z = np.concatenate([z_top, side, -z_top[::-1], -side, [half]])
    if sign[band] < 0:  # current up the band's side means going around the other way
        phi, z = phi[::-1], z[::-1]
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def filament_phase_torque(design: ActuatorDesign, phase: int, theta: float, n_r: int = 3,
                          n_phi: int = 4, n_arc: int = 48, n_side: int = 12,
                          magnet_temperature: float = 20.0) -> float:
    """Torque on the rotor per ampere in one phase (N m/A) at rotor angle theta (rad), from a
    filament model of its coils (``n_r`` x ``n_phi`` Gauss filaments per band, each a closed
    :func:`coil_vertices` loop) in the magnets turned by theta, with :func:`polyline_torque`.
    A check of :func:`phase_torques` that shares neither its grid nor its shifts."""
    mags = halbach_magnets(design, magnet_temperature=magnet_temperature, theta=theta)
    _, phases, sign = bands(design)
    r1, r2 = design.winding_radii
    r, wr = _gauss(r1, r2, n_r)
    off, wo = _gauss(-design.band_width / 2, design.band_width / 2, n_phi)
    per_area = design.conductors_per_band / (design.band_width * (r2 ** 2 - r1 ** 2) / 2)
    total = 0.0
    for b in np.nonzero((phases == phase) & (sign > 0))[0]:  # each coil once, by its + band
        for ri, wri in zip(r, wr):
            for oi, woi in zip(off, wo):
                v = coil_vertices(design, int(b), r=float(ri), offset=float(oi), n_arc=n_arc,
                                  n_side=n_side)
                total += wri * ri * woi * per_area * polyline_torque(mags, v, 1.0, n_gauss=4)[2]
    return -float(total)  # the reaction on the rotor
