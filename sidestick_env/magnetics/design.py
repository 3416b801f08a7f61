"""The actuator design: a radial double-airgap Halbach machine on a non-entire arc (paper §2).

Two SmCo Halbach arcs ride on the rotor (the inner one facing out, the outer one facing in, each
on a thin FeCo back yoke); an ironless three-phase winding sits between them on the stator arc.
All lengths in metres, angles in radians, currents in amperes; JSON files store the same SI
values. :meth:`ActuatorDesign.violations` lists every broken constraint by name, and the
constructor refuses a design that breaks one.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..base import files
from ..base.units import DEG, TRAVEL


@dataclass(frozen=True)
class Materials:
    """Material figures (SI). Remanence and temperature limits from the paper, the rest assumed."""

    remanence: float = 1.16               # T, SmCo at 20 degC (the paper prints "116")
    remanence_tempco: float = -3.5e-4     # 1/K, SmCo 2:17 (assumed)
    magnet_density: float = 8400.0        # kg/m^3 (assumed)
    magnet_max_temperature: float = 165.0  # degC, demagnetisation (paper)
    yoke_density: float = 8120.0          # kg/m^3, FeCo (assumed)
    copper_resistivity: float = 1.72e-8   # ohm m at 20 degC
    copper_tempco: float = 0.00393        # 1/K
    copper_density: float = 8960.0        # kg/m^3
    copper_specific_heat: float = 385.0   # J/(kg K)
    epoxy_density: float = 1200.0         # kg/m^3 (assumed)
    epoxy_specific_heat: float = 1100.0   # J/(kg K) (assumed)
    winding_max_temperature: float = 140.0  # degC, epoxy class (paper)

    def violations(self) -> list[str]:
        """Every figure that is not a finite number within its physical range, by name."""
        out = []
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            lo, hi, unit = MATERIAL_RANGES[f.name]
            if not (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                    and lo <= v <= hi):
                out.append(f"materials.{f.name} = {v!r} {unit} is out of range: allowed "
                           f"{lo:g} to {hi:g} {unit}")
        return out


# Physical ranges of the material figures (lo, hi, unit): any magnet from bonded ferrite to
# SmCo and NdFeB, copper or aluminium windings, any insulation class.
MATERIAL_RANGES: dict[str, tuple[float, float, str]] = {
    "remanence": (0.1, 1.6, "T"),
    "remanence_tempco": (-0.01, 0.0, "1/K"),
    "magnet_density": (1000.0, 12000.0, "kg/m^3"),
    "magnet_max_temperature": (20.0, 500.0, "degC"),
    "yoke_density": (1000.0, 20000.0, "kg/m^3"),
    "copper_resistivity": (1e-9, 1e-6, "ohm m"),
    "copper_tempco": (0.0, 0.01, "1/K"),
    "copper_density": (1000.0, 20000.0, "kg/m^3"),
    "copper_specific_heat": (100.0, 5000.0, "J/(kg K)"),
    "epoxy_density": (500.0, 5000.0, "kg/m^3"),
    "epoxy_specific_heat": (100.0, 5000.0, "J/(kg K)"),
    "winding_max_temperature": (20.0, 500.0, "degC"),
}


# Upper limits of the figures the box constraints do not bound (value, unit)
DESIGN_LIMITS: dict[str, tuple[float, str]] = {
    "box_length": (1.0, "m"), "box_height": (1.0, "m"), "box_depth": (1.0, "m"),
    "wire_area": (1e-4, "m^2"), "max_fill_factor": (1.0, ""),
    "rated_current_density": (5e7, "A/m^2"), "turns_per_phase": (100000, ""),
}


@dataclass(frozen=True)
class ActuatorDesign:
    """Geometry, winding and materials of one actuator (SI units)."""

    box_length: float = 0.175          # m, L_box (paper Table 1)
    box_height: float = 0.150          # m, H_box
    box_depth: float = 0.060           # m, P_box
    travel: float = TRAVEL             # rad, +- travel (paper Table 1)
    winding_radius: float = 0.120      # m, mean radius of the winding band
    winding_thickness: float = 0.006   # m, radial
    gap: float = 0.0005                # m, mechanical gap on each side of the winding
    magnet_thickness: float = 0.005    # m, radial, both arcs
    yoke_thickness: float = 0.002      # m, FeCo back yoke of each arc
    pole_pitch: float = 7.5 * DEG      # rad, one pole of the virtual full machine
    poles: int = 6                     # poles on the rotor arc: alpha_r = poles * pole_pitch
    segments_per_pole: int = 4         # Halbach segments per pole
    active_length: float = 0.036       # m, axial (36 mm meets the 60 mm depth)
    turns_per_phase: int = 200
    wire_area: float = 0.39e-6         # m^2, copper cross-section of one conductor
    max_fill_factor: float = 0.55      # copper / winding cross-section (assumed)
    rated_current_density: float = 7.5e6  # A/m^2 peak, 5-minute rating (assumed)
    materials: Materials = field(default_factory=Materials)

    def __post_init__(self) -> None:
        problems = self.violations()
        if problems:
            raise ValueError("invalid actuator design:\n  " + "\n  ".join(problems))

    # --- derived geometry ------------------------------------------------------------------
    @property
    def pole_pairs(self) -> int:
        """p of the virtual full machine: pi / pole_pitch (24 for 7.5 deg poles)."""
        return round(math.pi / self.pole_pitch)

    @property
    def rotor_arc(self) -> float:
        """alpha_r, rad."""
        return self.poles * self.pole_pitch

    @property
    def stator_poles(self) -> int:
        """Poles' worth of winding on the stator: the rotor arc plus the travel on each side."""
        return self.poles + 2 * math.ceil(self.travel / self.pole_pitch - 1e-9)

    @property
    def stator_arc(self) -> float:
        """alpha_s = alpha_r + 2 travel (rounded up to whole poles), rad."""
        return self.stator_poles * self.pole_pitch

    @property
    def inner_magnet_radii(self) -> tuple[float, float]:
        rb = self.winding_radius - self.winding_thickness / 2 - self.gap
        return rb - self.magnet_thickness, rb

    @property
    def outer_magnet_radii(self) -> tuple[float, float]:
        ra = self.winding_radius + self.winding_thickness / 2 + self.gap
        return ra, ra + self.magnet_thickness

    @property
    def winding_radii(self) -> tuple[float, float]:
        return (self.winding_radius - self.winding_thickness / 2,
                self.winding_radius + self.winding_thickness / 2)

    @property
    def outer_radius(self) -> float:
        """r_f, the outer radius of the outer yoke, m."""
        return self.outer_magnet_radii[1] + self.yoke_thickness

    @property
    def band_width(self) -> float:
        """Angular width of one phase band (60 electrical degrees), rad."""
        return self.pole_pitch / 3

    @property
    def conductors_per_band(self) -> float:
        """Each phase has one band per stator pole; a turn passes through two bands."""
        return 2 * self.turns_per_phase / self.stator_poles

    @property
    def fill_factor(self) -> float:
        r1, r2 = self.winding_radii
        band_area = self.band_width * (r2 ** 2 - r1 ** 2) / 2
        return self.conductors_per_band * self.wire_area / band_area

    @property
    def end_turn_overhang(self) -> float:
        """Axial overhang of one end winding: a half circle over one pole pitch, m."""
        return self.winding_radius * self.pole_pitch / 2

    @property
    def depth(self) -> float:
        """Axial size: active length plus both end windings, m."""
        return self.active_length + 2 * self.end_turn_overhang

    @property
    def chord(self) -> float:
        """Chord of the stator arc at r_f (its footprint along L_box), m (paper eq. 3)."""
        return 2 * self.outer_radius * math.sin(self.stator_arc / 2)

    @property
    def turn_length(self) -> float:
        """Mean length of one turn: two active sides and two half-circle end windings, m."""
        return 2 * self.active_length + 2 * math.pi * self.end_turn_overhang

    @property
    def rated_current(self) -> float:
        """Peak phase current at the rated current density, A."""
        return self.rated_current_density * self.wire_area

    def phase_resistance(self, temperature: float = 20.0) -> float:
        """Phase resistance at the given winding temperature (degC), ohm."""
        m = self.materials
        r20 = m.copper_resistivity * self.turns_per_phase * self.turn_length / self.wire_area
        return r20 * (1 + m.copper_tempco * (temperature - 20.0))

    # --- masses --------------------------------------------------------------------------
    def _arc_volume(self, r1: float, r2: float, arc: float) -> float:
        return arc * (r2 ** 2 - r1 ** 2) / 2 * self.active_length

    @property
    def masses(self) -> dict[str, float]:
        """Mass by part, kg (magnets, yokes, copper, epoxy; structure not included)."""
        m = self.materials
        ia, ib = self.inner_magnet_radii
        oa, ob = self.outer_magnet_radii
        w1, w2 = self.winding_radii
        copper = 3 * self.turns_per_phase * self.turn_length * self.wire_area * m.copper_density
        winding_volume = self._arc_volume(w1, w2, self.stator_arc)
        epoxy = winding_volume * (1 - self.fill_factor) * m.epoxy_density
        return {
            "magnets": (self._arc_volume(ia, ib, self.rotor_arc)
                        + self._arc_volume(oa, ob, self.rotor_arc)) * m.magnet_density,
            "yokes": (self._arc_volume(ia - self.yoke_thickness, ia, self.rotor_arc)
                      + self._arc_volume(ob, ob + self.yoke_thickness, self.rotor_arc))
            * m.yoke_density,
            "copper": copper,
            "epoxy": epoxy,
        }

    @property
    def mass(self) -> float:
        """Active mass, kg."""
        return sum(self.masses.values())

    @property
    def winding_heat_capacity(self) -> float:
        """Heat capacity of the winding (copper and epoxy), J/K."""
        m, masses = self.materials, self.masses
        return masses["copper"] * m.copper_specific_heat + masses["epoxy"] * m.epoxy_specific_heat

    @property
    def rotor_inertia(self) -> float:
        """Inertia of the rotor (magnet arcs and yokes) about the actuator axis, kg m^2."""
        m = self.materials
        ia, ib = self.inner_magnet_radii
        oa, ob = self.outer_magnet_radii
        y = self.yoke_thickness

        def arc_j(r1: float, r2: float, rho: float) -> float:
            return rho * self.rotor_arc * self.active_length * (r2 ** 4 - r1 ** 4) / 4

        return (arc_j(ia, ib, m.magnet_density) + arc_j(oa, ob, m.magnet_density)
                + arc_j(ia - y, ia, m.yoke_density) + arc_j(ob, ob + y, m.yoke_density))

    # --- constraints ---------------------------------------------------------------------
    def geometry_limits(self) -> dict[str, tuple[float, float]]:
        """The continuous geometric constraints as ``name -> (value, limit)``, each meaning
        ``value <= limit`` in m (what an optimiser keeps feasible; :meth:`violations` checks
        the same quantities and the discrete ones)."""
        ia, _ = self.inner_magnet_radii
        return {
            "box: r_f <= H_box (eq. 3)": (self.outer_radius, self.box_height),
            "box: stator chord 2 r_f sin(alpha_s/2) <= L_box (eq. 3)": (self.chord,
                                                                         self.box_length),
            "box: active length + end windings <= P_box": (self.depth, self.box_depth),
            "winding: fill factor <= max_fill_factor": (self.fill_factor, self.max_fill_factor),
            "20 % of winding_radius < inner yoke bore radius": (0.2 * self.winding_radius,
                                                                ia - self.yoke_thickness),
        }

    def replace_unchecked(self, **changes: Any) -> "ActuatorDesign":
        """A copy with ``changes`` that skips validation, for optimisers probing infeasible
        points; call :meth:`violations` (or build a checked copy) on what you keep."""
        names = {f.name for f in dataclasses.fields(self)}
        unknown = set(changes) - names
        if unknown:
            raise TypeError(f"design: unknown field(s) {sorted(unknown)}")
        new = object.__new__(type(self))
        for name in names:
            object.__setattr__(new, name, changes.get(name, getattr(self, name)))
        return new

    def checked(self) -> "ActuatorDesign":
        """The same design, validated (raises ValueError naming every broken constraint)."""
        return dataclasses.replace(self)

    def violations(self) -> list[str]:
        """Every broken constraint, each naming itself and the allowed range."""
        out = []

        def need(ok: bool, text: str) -> None:
            if not ok:
                out.append(text)

        for name in ("box_length", "box_height", "box_depth", "travel", "winding_radius",
                     "winding_thickness", "magnet_thickness", "pole_pitch", "active_length",
                     "wire_area", "max_fill_factor", "rated_current_density"):
            v = getattr(self, name)
            need(isinstance(v, (int, float)) and math.isfinite(v) and v > 0,
                 f"{name} = {v!r} must be a finite positive number")
        for name, (hi, unit) in DESIGN_LIMITS.items():
            v = getattr(self, name)
            unit = f" {unit}" if unit else ""
            need(not isinstance(v, (int, float)) or not v > hi,
                 f"{name} = {v!r}{unit} is out of range: allowed up to {hi:g}{unit}")
        for name in ("gap", "yoke_thickness"):
            v = getattr(self, name)
            need(isinstance(v, (int, float)) and math.isfinite(v) and v >= 0,
                 f"{name} = {v!r} m must be >= 0 (a negative gap or yoke is not a geometry)")
        for name in ("poles", "segments_per_pole", "turns_per_phase"):
            v = getattr(self, name)
            need(isinstance(v, int) and not isinstance(v, bool) and v >= 1,
                 f"{name} = {v!r} must be a whole number >= 1")
        out += self.materials.violations()
        if out:
            return out  # the derived checks below need sane numbers
        need(abs(math.pi / self.pole_pitch - self.pole_pairs) < 1e-6 and self.pole_pairs >= 2,
             f"pole_pitch = {self.pole_pitch / DEG:.4g} deg must divide 180 deg into a whole "
             f"number (>= 2) of pole pairs")
        need(self.poles % 2 == 0, f"poles = {self.poles} must be even (whole pole pairs on the arc)")
        ia, _ = self.inner_magnet_radii
        need(ia - self.yoke_thickness > 0.2 * self.winding_radius,
             f"magnet_thickness + gap + winding_thickness/2 + yoke_thickness = "
             f"{self.winding_radius - ia + self.yoke_thickness:.4g} m leaves no room inside "
             f"winding_radius = {self.winding_radius:.4g} m (inner yoke bore must stay > 20 % of it)")
        need(self.rotor_arc <= self.stator_arc,
             "alpha_r <= alpha_s (paper eq. 2)")
        need(self.travel <= 30 * DEG, f"travel = {self.travel / DEG:.4g} deg must be <= 30 deg")
        need(self.outer_radius <= self.box_height,
             f"box: r_f = winding_radius + winding_thickness/2 + gap + magnet_thickness + "
             f"yoke_thickness = {self.outer_radius * 1e3:.1f} mm must be <= H_box = "
             f"{self.box_height * 1e3:.1f} mm (paper eq. 3)")
        need(self.stator_arc < math.pi,
             f"stator_arc = {self.stator_arc / DEG:.1f} deg must be < 180 deg")
        need(self.chord <= self.box_length,
             f"box: stator arc chord 2 r_f sin(alpha_s/2) = {self.chord * 1e3:.1f} mm must be "
             f"<= L_box = {self.box_length * 1e3:.1f} mm (arc too wide for the box, paper eq. 3)")
        need(self.depth <= self.box_depth,
             f"box: active length + end windings = {self.depth * 1e3:.1f} mm must be <= "
             f"P_box = {self.box_depth * 1e3:.1f} mm")
        need(self.fill_factor <= self.max_fill_factor,
             f"winding: fill factor {self.fill_factor:.3f} must be <= max_fill_factor = "
             f"{self.max_fill_factor:.3f} (too many turns or too thick a wire for the band)")
        return out

    # --- files ---------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "ActuatorDesign":
        if not isinstance(data, dict):
            raise ValueError("design: expected a JSON object of design fields")
        data = {k: v for k, v in data.items() if not k.startswith("_")}
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = set(data) - known
        if unknown:
            raise ValueError(f"design: unknown field(s) {sorted(unknown)}; known: {sorted(known)}")
        mats = data.pop("materials", {})
        mknown = {f.name for f in dataclasses.fields(Materials)}
        if not isinstance(mats, dict) or set(mats) - mknown:
            raise ValueError(f"design: materials must be an object with fields from {sorted(mknown)}")
        for k in ("poles", "segments_per_pole", "turns_per_phase"):
            if k in data and isinstance(data[k], float) and data[k].is_integer():
                data[k] = int(data[k])
        return cls(**data, materials=Materials(**mats))

    def save(self, path: str | Path) -> Path:
        path = Path(path)
        payload = {"_format": "sidestick-actuator-design/1",
                   "_units": "SI: m, rad, A, A/m^2, T, kg/m^3, ohm m, degC", **self.to_dict()}
        return files.write_text(path, json.dumps(payload, indent=2) + "\n")

    @classmethod
    def load(cls, path: str | Path) -> "ActuatorDesign":
        path = Path(path)
        data = files.read(path, "design")
        try:
            return cls.from_dict(data)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"design file {path}: {exc}") from None
