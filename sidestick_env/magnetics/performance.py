"""Performance of an actuator design: torque, mass, Joule losses, efficiency (paper eq. 10), the
5-minute thermal check and the box check (paper eq. 3, with the design's other geometric
limits from :meth:`~.design.ActuatorDesign.geometry_limits`).

The torque constant comes from whichever model the caller trusts (the closed form inside the
optimiser, the 3D map to confirm); every figure the results rest on is a field of
:class:`OperatingPoint`, printed next to them.

Efficiency, eq. (10): ``eta = P_em / (P_em + P_joule)`` with ``P_em = T_m * Omega`` (the paper's
"T_m . gamma" is the torque times the speed) at rated current and the stated speed, and
``P_joule = (3/2) R i^2`` (peak phase current, amplitude-invariant dq). Eddy losses are
neglected, as in the paper (electrical frequency < 10 Hz at 100 deg/s).

Thermal check: the torque ``thermal_torque`` held for ``thermal_duration`` with no cooling
(adiabatic winding, heat capacity of its copper and epoxy), the resistance rising with the
temperature: ``C dT/dt = (3/2) R20 (1 + a (T - 20)) i^2``, solved exactly. The magnets have no
losses of their own (ironless winding, eddy currents neglected); their temperature is bounded
by the winding's (the worst case of a perfect thermal contact), checked against 165 degC.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

from ..base.params import describe, figure
from .closed_form import remanence
from .design import DEG, ActuatorDesign


@dataclass(frozen=True)
class OperatingPoint:
    """The figures behind the performance figures (name, value, unit, source: see ``rows``)."""

    speed: float = figure(100 * DEG, "rad/s", "paper",
                      "speed of the efficiency eq. 10: the specified maximum, 100 deg/s")
    winding_temperature: float = figure(20.0, "degC", "assumed",
                                    "winding temperature for R in the Joule losses of eq. 10")
    torque_spec: float = figure(3.2, "N m", "paper", "required torque per actuator (eq. 1)")
    thermal_torque: float = figure(3.2, "N m", "paper", "torque held in the thermal check")
    thermal_duration: float = figure(300.0, "s", "paper", "3.2 N m for at most 5 minutes")
    start_temperature: float = figure(55.0, "degC", "assumed",
                                  "winding and magnets at the start of the thermal check "
                                  "(hot cockpit); also the magnet temperature for Kt there")

    def __post_init__(self) -> None:
        for name in ("speed", "torque_spec", "thermal_torque", "thermal_duration"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"operating point: {name} = {v!r} must be a finite positive "
                                 f"number")

    def rows(self) -> list[dict]:
        return describe(self, "operating_point.")


class Limit(NamedTuple):
    """One constraint: ``value <= limit`` (``upper``) or ``value >= limit``, in ``unit``."""

    value: float
    limit: float
    unit: str
    upper: bool = True

    @property
    def ok(self) -> bool:
        return self.value <= self.limit if self.upper else self.value >= self.limit

    @property
    def margin(self) -> float:
        """Slack relative to the limit: >= 0 when the constraint holds."""
        slack = self.limit - self.value if self.upper else self.value - self.limit
        return slack / abs(self.limit)


@dataclass(frozen=True)
class Performance:
    """Figures of one design under one torque model (SI units; temperatures in degC)."""

    model: str                     # where kt came from
    kt: float                      # N m/A, mean over the travel at rated current
    ripple: float                  # half peak-to-peak of Kt over the travel / mean
    rated_current: float           # A, peak
    torque: float                  # N m at rated current
    mass: float                    # kg, active parts
    resistance: float              # ohm per phase at op.winding_temperature
    joule_loss: float              # W at rated current
    em_power: float                # W, torque * speed
    efficiency: float              # eq. (10)
    thermal_current: float         # A, peak, for op.thermal_torque (hot magnets)
    winding_end_temperature: float  # degC after op.thermal_duration, adiabatic
    magnet_temperature_bound: float  # degC, <= the winding's
    limits: dict[str, Limit] = field(default_factory=dict)

    @property
    def torque_per_mass(self) -> float:
        """N m/kg."""
        return self.torque / self.mass

    @property
    def ok(self) -> bool:
        return all(lim.ok for lim in self.limits.values())

    @property
    def failures(self) -> list[str]:
        return [f"{name}: {lim.value:.4g} {lim.unit} against the limit {lim.limit:.4g} "
                f"{lim.unit}" for name, lim in self.limits.items() if not lim.ok]


def adiabatic_temperature(design: ActuatorDesign, current: float, duration: float,
                          start: float) -> float:
    """Winding temperature (degC) after ``duration`` (s) at peak phase current ``current`` (A)
    from ``start`` (degC), no cooling, resistance rising with temperature."""
    a = design.materials.copper_tempco
    rate = 1.5 * design.phase_resistance(20.0) * current ** 2 / design.winding_heat_capacity
    u0 = 1 + a * (start - 20.0)
    return 20.0 + (u0 * math.exp(min(a * rate * duration, 50.0)) - 1) / a  # capped: no overflow


def evaluate(design: ActuatorDesign, kt: float, ripple: float = 0.0, model: str = "",
             op: OperatingPoint = OperatingPoint()) -> Performance:
    """Performance of ``design`` whose torque constant (N m/A at 20 degC magnets) is ``kt``."""
    i = design.rated_current
    torque = kt * i
    r = design.phase_resistance(op.winding_temperature)
    joule = 1.5 * r * i ** 2
    p_em = torque * op.speed
    hot = remanence(design, op.start_temperature) / remanence(design, 20.0)
    i_th = op.thermal_torque / (kt * hot)
    t_end = adiabatic_temperature(design, i_th, op.thermal_duration, op.start_temperature)
    m = design.materials
    limits = {
        "torque at rated current (Table 1)": Limit(torque, op.torque_spec, "N m", upper=False),
        "thermal-check current <= rated": Limit(i_th, i, "A"),
        "winding temperature after the thermal check": Limit(t_end, m.winding_max_temperature,
                                                             "degC"),
        "magnet temperature bound (demagnetisation)": Limit(t_end, m.magnet_max_temperature,
                                                            "degC"),
    }
    limits.update({k: Limit(v, lim, "" if "fill" in k else "m")
                   for k, (v, lim) in design.geometry_limits().items()})
    return Performance(model=model, kt=kt, ripple=ripple, rated_current=i, torque=torque,
                       mass=design.mass, resistance=r, joule_loss=joule, em_power=p_em,
                       efficiency=p_em / (p_em + joule), thermal_current=i_th,
                       winding_end_temperature=t_end, magnet_temperature_bound=t_end,
                       limits=limits)


def closed_form_kt(design: ActuatorDesign) -> float:
    """Mean Kt over the travel (N m/A) of the closed form: its phase torques at the centre and
    both ends of the travel under field orientation (the closed form has no ripple there)."""
    import numpy as np

    from .closed_form import phase_currents, phase_torques

    theta = np.array([-design.travel, 0.0, design.travel])
    return float(np.mean((phase_currents(design, theta, 1.0) * phase_torques(design, theta))
                         .sum(axis=1)))


def of_map(design: ActuatorDesign, tmap, op: OperatingPoint = OperatingPoint()) -> Performance:
    """Performance with Kt and ripple from a :class:`~.torque_map.TorqueMap`."""
    return evaluate(design, tmap.kt_nominal, tmap.ripple, tmap.method, op)


def report(perfs: dict[str, Performance], op: OperatingPoint = OperatingPoint()) -> str:
    """Side-by-side table of performances (column name -> Performance), then the limits and the
    operating point."""
    from ..base.tables import assumptions_table, table

    names = list(perfs)
    ps = list(perfs.values())
    rows = [
        ["Kt (mean over travel)", "N m/A"] + [f"{p.kt:.4f}" for p in ps],
        ["Kt ripple over travel", "+- %"] + [f"{100 * p.ripple:.2f}" for p in ps],
        ["rated current (peak)", "A"] + [f"{p.rated_current:.3f}" for p in ps],
        ["torque at rated current", "N m"] + [f"{p.torque:.3f}" for p in ps],
        ["active mass", "kg"] + [f"{p.mass:.3f}" for p in ps],
        ["torque per mass", "N m/kg"] + [f"{p.torque_per_mass:.3f}" for p in ps],
        ["phase resistance", "ohm"] + [f"{p.resistance:.3f}" for p in ps],
        ["Joule losses at rated current", "W"] + [f"{p.joule_loss:.2f}" for p in ps],
        [f"efficiency eq. 10 at {op.speed / DEG:g} deg/s", ""] + [f"{p.efficiency:.4f}"
                                                                  for p in ps],
        [f"current for {op.thermal_torque:g} N m (hot)", "A"] + [f"{p.thermal_current:.3f}"
                                                                 for p in ps],
        [f"winding after {op.thermal_duration / 60:g} min", "degC"]
        + [f"{p.winding_end_temperature:.1f}" for p in ps],
    ]
    out = [table(["figure", "unit", *names], rows), ""]
    lim_rows = []
    for name in ps[0].limits:
        lim_rows.append([name] + [f"{p.limits[name].value:.4g} / {p.limits[name].limit:.4g} "
                                  f"{p.limits[name].unit} {'ok' if p.limits[name].ok else 'FAIL'}"
                                  for p in ps])
    out += [table(["limit (value / limit)", *names], lim_rows), ""]
    out += ["Figures these results assume:", assumptions_table(op.rows())]
    return "\n".join(out)
