"""Two-node thermal network of one actuator: the winding, and the housing/structure (DESIGN §7a).

Nodes (temperatures in degC, capacities in J/K, conductances in W/K)::

    P (Joule losses) -> [winding C_w] --G_wh-- [structure C_s] --G_sa-- ambient

* ``C_w``: the winding's copper and epoxy, from its geometry (:attr:`~.design.ActuatorDesign.
  winding_heat_capacity`);
* ``C_s``: the housing (aluminium walls over the box's surface, assumed) plus the moving parts
  (magnets, yokes, carrier, from :mod:`.rotor`), lumped: the rotor is taken to sit at the
  structure's temperature, which is then the estimate of the magnets' temperature;
* ``G_wh``: conduction from the winding to its mount (assumed) plus across the two airgaps to
  the rotor arcs (still air over the faces where the magnets overlap the winding);
* ``G_sa``: convection and radiation from the box's surface to ambient (assumed coefficient).

With the copper's resistance rising with temperature, ``P = (3/2) R20 (1 + a (T_w - 20)) i^2``
(i peak, amplitude-invariant dq) is affine in T_w, so at a constant current the network stays
linear and its response is exact: ``x(t) = e^{A t} x0 + integral_0^t e^{A s} ds u`` for the
deviations x from ambient, by Sylvester's formula on the 2x2 matrix (its eigenvalues are real and
distinct: the off-diagonal terms have a positive product). :class:`ThermalState` steps the same
exact discretisation at a constant power per step on Python floats, for a simulator's 1 ms loop.

The only heat source is the winding, so no node gets hotter than it: the winding's temperature
bounds the magnets' whatever the rotor's real coupling is, and with the epoxy's 140 degC below
the magnets' 165 degC the winding's limit is the one that binds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..base.params import describe, figure
from .design import ActuatorDesign, figure_problems


@dataclass(frozen=True)
class ThermalParameters:
    """The assumed figures of the thermal network (no published ones for this actuator)."""

    mount_conductance: float = figure(
        0.5, "W/K", "assumed",
        "winding to its stator mount: a potted winding bonded along one end (k_epoxy 0.25 "
        "W/(m K) over a 0.5 mm bond line of ~1e-3 m^2)")
    air_conductivity: float = figure(0.028, "W/(m K)", "assumed",
                                 "still air at ~60 degC, across the two airgaps (conduction)")
    surface_coefficient: float = figure(
        10.0, "W/(m^2 K)", "assumed",
        "box surface to ambient: natural convection ~5 plus radiation ~5 (emissivity ~0.85)")
    housing_wall_thickness: float = figure(0.002, "m", "assumed",
                                       "aluminium housing walls over the box's surface")
    housing_density: float = figure(2700.0, "kg/m^3", "assumed", "aluminium 6061")
    housing_specific_heat: float = figure(896.0, "J/(kg K)", "assumed", "aluminium 6061")

    def __post_init__(self) -> None:
        problems = figure_problems(self, "thermal: ", lambda name: "non-negative")
        if problems:
            raise ValueError("; ".join(problems))

    def rows(self) -> list[dict]:
        return describe(self, "thermal.")


def box_surface(design: ActuatorDesign) -> float:
    """Outer surface of the actuator's box, m^2."""
    a, b, c = design.box_length, design.box_height, design.box_depth
    return 2 * (a * b + a * c + b * c)


def airgap_conductance(design: ActuatorDesign, air_conductivity: float) -> float:
    """Conduction across both airgaps where the rotor arcs face the winding, W/K."""
    r1, r2 = design.winding_radii
    area = design.rotor_arc * design.active_length * (r1 + r2)
    return air_conductivity * area / design.gap if design.gap > 0 else math.inf


def _expm_and_integral(a11: float, a12: float, a21: float, a22: float, t: float
                       ) -> tuple[tuple[float, float, float, float], tuple[float, float, float,
                                                                             float]]:
    """``e^{A t}`` and ``integral_0^t e^{A s} ds`` of a 2x2 matrix with a12 a21 > 0 (real,
    distinct eigenvalues), each as (m11, m12, m21, m22), by Sylvester's formula."""
    tr = a11 + a22
    root = math.sqrt((a11 - a22) ** 2 + 4 * a12 * a21)
    l1, l2 = (tr + root) / 2, (tr - root) / 2

    def integral(lam: float) -> float:
        return t if lam == 0.0 else math.expm1(min(lam * t, 700.0)) / lam

    out = []  # exponents capped at 700: a runaway current gives a huge, finite temperature
    for f1, f2 in ((math.exp(min(l1 * t, 700.0)), math.exp(min(l2 * t, 700.0))),
                   (integral(l1), integral(l2))):
        # f(A) = (f(l1) (A - l2 I) - f(l2) (A - l1 I)) / (l1 - l2)
        c1, c2 = f1 / (l1 - l2), f2 / (l1 - l2)
        out.append((c1 * (a11 - l2) - c2 * (a11 - l1), (c1 - c2) * a12,
                    (c1 - c2) * a21, c1 * (a22 - l2) - c2 * (a22 - l1)))
    return out[0], out[1]


def _secant_root(f, lo: float, f_lo: float, x: float, tol: float = 1e-12) -> float:
    """Root of the increasing ``f`` above ``lo`` (f(lo) < 0): secant steps from x, falling
    back to bisection inside the bracket found."""
    fx = f(x)
    while fx < 0:  # find the bracket's upper end
        lo, f_lo, x = x, fx, 2 * x
        fx = f(x)
    hi, f_hi = x, fx
    a, fa, b, fb = lo, f_lo, hi, f_hi
    for _ in range(100):
        c = b - fb * (b - a) / (fb - fa) if fb != fa else (lo + hi) / 2
        if not lo < c < hi:
            c = (lo + hi) / 2
        fc = f(c)
        if fc < 0:
            lo = c
        else:
            hi = c
        a, fa, b, fb = b, fb, c, fc
        if hi - lo <= tol * hi or abs(fc) < 1e-10:
            break
    return c if abs(fc) < 1e-10 else lo


@dataclass(frozen=True)
class ThermalNetwork:
    """The network's constants (SI) and its exact responses. Build it with :meth:`of`."""

    winding_capacity: float      # J/K
    structure_capacity: float    # J/K, housing + rotor
    winding_to_structure: float  # W/K
    structure_to_ambient: float  # W/K
    resistance_20: float         # ohm, mean phase resistance at 20 degC
    copper_tempco: float         # 1/K
    remanence_tempco: float = 0.0  # 1/K, the magnets' (Kt scales with the remanence)
    parts: dict[str, float] = field(default_factory=dict)  # how the constants were made

    def __post_init__(self) -> None:
        for name in ("winding_capacity", "structure_capacity", "winding_to_structure",
                     "structure_to_ambient", "resistance_20"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"thermal network: {name} = {v!r} must be finite and > 0")

    @classmethod
    def of(cls, design: ActuatorDesign, params: ThermalParameters = ThermalParameters()
           ) -> "ThermalNetwork":
        from .rotor import rotor_heat_capacity

        housing = (box_surface(design) * params.housing_wall_thickness * params.housing_density
                   * params.housing_specific_heat)
        rotor = rotor_heat_capacity(design)
        gap = airgap_conductance(design, params.air_conductivity)
        return cls(winding_capacity=design.winding_heat_capacity,
                   structure_capacity=housing + rotor,
                   winding_to_structure=params.mount_conductance + gap,
                   structure_to_ambient=params.surface_coefficient * box_surface(design),
                   resistance_20=design.phase_resistance(20.0),
                   copper_tempco=design.materials.copper_tempco,
                   remanence_tempco=design.materials.remanence_tempco,
                   parts={"housing heat capacity, J/K": housing,
                          "rotor heat capacity, J/K": rotor,
                          "airgap conductance, W/K": gap,
                          "mount conductance, W/K": params.mount_conductance})

    # --- linear algebra ------------------------------------------------------------------
    def _matrix(self, current: float = 0.0) -> tuple[float, float, float, float]:
        """A of ``dx/dt = A x + u`` (x: deviations from ambient), the copper's R(T) at the
        peak phase current ``current`` (A) folded into A11."""
        g, h = self.winding_to_structure, self.structure_to_ambient
        cw, cs = self.winding_capacity, self.structure_capacity
        heat = 1.5 * self.resistance_20 * self.copper_tempco * current ** 2 / cw
        return -g / cw + heat, g / cw, g / cs, -(g + h) / cs

    def step_coefficients(self, dt: float) -> tuple[float, float, float, float, float, float]:
        """The exact step of ``dt`` (s) at a constant power P (W) into the winding, on the
        deviations (w, s) from ambient: ``w' = e11 w + e12 s + g1 P``,
        ``s' = e21 w + e22 s + g2 P``; returns (e11, e12, e21, e22, g1, g2)."""
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"thermal step: dt = {dt!r} s must be finite and > 0")
        e, q = _expm_and_integral(*self._matrix(), dt)
        c = 1.0 / self.winding_capacity
        return (*e, q[0] * c, q[2] * c)

    def resistance(self, winding_temperature: float) -> float:
        """Mean phase resistance at the winding temperature (degC), ohm."""
        return self.resistance_20 * (1 + self.copper_tempco * (winding_temperature - 20.0))

    def kt_factor(self, magnet_temperature: float) -> float:
        """Kt at the magnets' temperature (degC) over Kt at 20 degC (the remanence ratio; use
        :attr:`ThermalState.structure` as the magnets' temperature)."""
        return 1 + self.remanence_tempco * (magnet_temperature - 20.0)

    def joule_loss(self, current: float, winding_temperature: float) -> float:
        """(3/2) R(T) i^2, W, at peak phase current ``current`` (A) and T (degC)."""
        return 1.5 * self.resistance(winding_temperature) * current ** 2

    @property
    def time_constants(self) -> tuple[float, float]:
        """The network's two time constants, s (fast, slow), at zero current."""
        a11, a12, a21, a22 = self._matrix()
        root = math.sqrt((a11 - a22) ** 2 + 4 * a12 * a21)
        return -2 / (a11 + a22 - root), -2 / (a11 + a22 + root)

    def steady_state(self, power: float) -> tuple[float, float]:
        """Rise above ambient (K) of the winding and the structure at a constant power (W)."""
        g, h = self.winding_to_structure, self.structure_to_ambient
        return power * (1 / g + 1 / h), power / h

    def response(self, duration: float, start: tuple[float, float], ambient: float,
                 current: float | None = None, power: float | None = None
                 ) -> tuple[float, float]:
        """Temperatures (degC) of the winding and the structure after ``duration`` (s) from
        ``start`` (degC, degC) at ``ambient`` (degC), under a constant peak phase current (A,
        with R(T)) or a constant power (W); exact."""
        if (current is None) == (power is None):
            raise ValueError("thermal response: give either current or power")
        if duration < 0:
            raise ValueError(f"thermal response: duration = {duration!r} s must be >= 0")
        if current is not None:
            a = self._matrix(current)
            p0 = self.joule_loss(current, ambient)
        else:
            a, p0 = self._matrix(), power
        e, q = _expm_and_integral(*a, duration)
        x1, x2 = start[0] - ambient, start[1] - ambient
        u1 = p0 / self.winding_capacity
        return (ambient + e[0] * x1 + e[1] * x2 + q[0] * u1,
                ambient + e[2] * x1 + e[3] * x2 + q[2] * u1)

    def hottest_current(self, duration: float, start: float, winding_limit: float,
                        magnet_limit: float = math.inf) -> float:
        """The largest constant peak phase current (A) for which, from ``start`` (degC, every
        node and the ambient), the winding stays at or below ``winding_limit`` and the structure
        (the magnets' estimate) at or below ``magnet_limit`` (degC) after ``duration`` (s).

        Both temperatures rise monotonically with the current; each limit's current is the
        root of ``T(i^2) = limit`` by the secant method from the constant-resistance answer
        (the rise is linear in the power without R(T)), kept inside a bracket."""
        key = (duration, start, winding_limit, magnet_limit)
        memo = self.__dict__.setdefault("_hottest", {})  # the network is frozen: memoise
        if key not in memo:
            memo[key] = self._hottest_current(*key)
        return memo[key]

    def _hottest_current(self, duration: float, start: float, winding_limit: float,
                         magnet_limit: float) -> float:
        if winding_limit <= start or magnet_limit <= start:
            return 0.0
        unit = self.response(duration, (0.0, 0.0), 0.0, power=1.0)  # K per W, no R(T)
        loss = 1.5 * self.resistance_20 * (1 + self.copper_tempco * (start - 20.0))
        best = math.inf
        for node, limit in ((0, winding_limit), (1, magnet_limit)):
            if not math.isfinite(limit) or unit[node] <= 0:
                continue

            def excess(i2: float, node: int = node, limit: float = limit) -> float:
                return self.response(duration, (start, start), start,
                                     current=math.sqrt(i2))[node] - limit

            x1 = (limit - start) / unit[node] / loss  # i^2 without R(T)
            best = min(best, _secant_root(excess, 0.0, excess(0.0), x1))
        return math.sqrt(best)

    def rows(self) -> list[dict]:
        """The network's constants and what made them, as figure rows."""
        fast, slow = self.time_constants
        rows = [("winding heat capacity (copper + epoxy)", self.winding_capacity, "J/K"),
                ("structure heat capacity (housing + rotor)", self.structure_capacity, "J/K"),
                ("winding to structure conductance", self.winding_to_structure, "W/K"),
                ("structure to ambient conductance", self.structure_to_ambient, "W/K"),
                ("time constants (fast, slow)", f"{fast:.1f}, {slow:.1f}", "s")]
        rows += [(k.split(",")[0], v, k.split(", ")[1]) for k, v in self.parts.items()]
        return [{"name": f"thermal network: {n}", "value": v, "unit": u, "source": "design",
                 "note": ""} for n, v, u in rows]


class ThermalState:
    """The network's state, stepped on Python floats by its exact discretisation at a constant
    power per step (``step(power, dt)``); the per-step matrices are cached for the last dt.

    ``winding`` and ``structure`` are temperatures in degC; ``structure`` is the estimate of the
    magnets' temperature (see the module)."""

    def __init__(self, network: ThermalNetwork, ambient: float, start: float | None = None):
        self.network = network
        self.ambient = float(ambient)
        self.winding = self.structure = float(ambient if start is None else start)
        self._dt = None
        self._k = (0.0,) * 6

    def _coefficients(self, dt: float) -> tuple[float, ...]:
        if dt != self._dt:
            self._k = self.network.step_coefficients(dt)
            self._dt = dt
        return self._k

    def step(self, power: float, dt: float) -> None:
        """Advance ``dt`` (s) with ``power`` (W) into the winding, constant over the step."""
        e11, e12, e21, e22, g1, g2 = self._coefficients(dt)
        amb = self.ambient
        w, s = self.winding - amb, self.structure - amb
        self.winding = amb + e11 * w + e12 * s + g1 * power
        self.structure = amb + e21 * w + e22 * s + g2 * power

    def step_current(self, current: float, dt: float) -> float:
        """Advance ``dt`` (s) at peak phase current ``current`` (A), the losses taken at the
        winding's temperature at the start of the step; returns those losses, W."""
        power = self.network.joule_loss(current, self.winding)
        self.step(power, dt)
        return power
