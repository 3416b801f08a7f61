"""PMSM actuator: torque demand -> i_q reference -> current loop -> torque from the map.

One :class:`PMSM` per actuator, stepped once per control period ``dt`` on Python floats (the
hot loop: see DESIGN §8). Within the period:

* ``i_q_ref = demand / Kt_nom`` (or ``/ Kt(theta)`` of the map with the drive's
  ``ripple_compensation``), limited to the rated current (each limit event is counted);
* the closed current loop (i_d = 0) is first order with time constant ``1 / (2 pi f_c)``; if the
  average voltage it needs, ``v_q = R(T) i + L di/dt + e`` with back-EMF ``e = (2/3) Kt_nom w``
  and ``v_d = -p w L i``, exceeds the bus limit ``V_bus / sqrt(3)``, the winding follows its RL
  response at the limit instead (counted);
* the delivered torque is the map at the rotor angle and the period-mean current;
* the winding temperature follows ``C dT/dt = (3/2) R(T) i^2 - (T - T_amb) / R_th``; its
  limit is the design's ``winding_max_temperature`` (the simulation counts the periods that
  end above it). The magnets have no thermal node: they are taken at the ambient temperature
  (``magnets_hot`` if that is above their ``magnet_max_temperature``). Nothing derates the
  current yet.

Resistance, heat capacity, pole pairs and rated current come from the design recorded in the
torque map; the drive figures from :class:`~sidestick_env.base.params.Drive`.

May import: base, magnetics.
"""

from __future__ import annotations

import functools
import math

from .magnetics.design import ActuatorDesign
from .magnetics.torque_map import TorqueMap
from .base.params import Drive


UNSTABLE_CURRENT = 10.0   # x rated: a period-mean current this far beyond rated is numerical


class ActuatorUnstable(ArithmeticError):
    """The period-by-period actuator model went unstable (its reason names the actuator's
    figures); raised only from the rare voltage-limited branch, so the hot loop pays nothing."""


@functools.lru_cache(maxsize=16)
def design_of(torque_map: TorqueMap) -> ActuatorDesign:
    """The design a map records (the reference design if none), read once per map."""
    return torque_map.actuator_design() or ActuatorDesign()


@functools.lru_cache(maxsize=16)
def _torque_free(torque_map: TorqueMap) -> bool:
    """No torque at zero current anywhere on the map (no cogging: an ironless winding)."""
    limit = torque_map.kt_nominal * torque_map.rated_current
    return max(abs(torque_map(t, 0.0)) for t in torque_map.theta.tolist()) <= 1e-12 * limit


class PMSM:
    """One actuator. ``ideal=True`` makes the current loop ideal (i_q = i_q_ref, no voltage
    limit, no lag); the torque still comes from the map."""

    def __init__(self, torque_map: TorqueMap, drive: Drive, dt: float, ideal: bool = False):
        self.map = torque_map
        self.drive = drive
        self.dt = dt
        self.ideal = ideal
        design = design_of(torque_map)
        self.kt = torque_map.kt_nominal
        self.i_max = torque_map.rated_current
        self.torque_limit = self.kt * self.i_max
        self.r20 = design.phase_resistance(20.0)
        self.alpha_cu = design.materials.copper_tempco
        self.pole_pairs = design.pole_pairs
        self.heat_capacity = design.winding_heat_capacity
        self.winding_limit = design.materials.winding_max_temperature
        self.magnets_hot = drive.ambient_temperature > design.materials.magnet_max_temperature
        self.ke = 2.0 / 3.0 * self.kt  # q-axis back-EMF per rad/s (amplitude-invariant dq)
        tau = 1.0 / (2 * math.pi * drive.current_bandwidth)
        self._a = math.exp(-dt / tau)
        self._mean = (1 - self._a) * tau / dt  # mean of e^{-t/tau} over dt
        self._ell_dt = drive.phase_inductance / dt
        self._vmax2 = drive.max_phase_voltage ** 2
        self._cool = 1.0 / drive.thermal_resistance
        self._dt_c = dt / self.heat_capacity
        self._ambient = drive.ambient_temperature
        self._lookup = torque_map.lookup
        self._compensate = bool(drive.ripple_compensation)
        # with no torque at zero current (no cogging: ironless winding), an idle actuator (no
        # current, at ambient) under zero demand delivers exactly zero and stays idle, so the
        # plant need not step it
        self._idle_torque_free = _torque_free(torque_map)
        self.reset()

    def reset(self) -> None:
        self.idle = self._idle_torque_free  # no current, at ambient: delivers 0 under 0 demand
        self.i_q = 0.0
        self.i_mean = 0.0
        self.temperature = self.drive.ambient_temperature
        self.torque = 0.0
        self.current_limited = 0
        self.voltage_limited = 0

    def _kt_at(self, theta: float) -> float:
        """Kt of the map at theta (N m/A, at rated current): what compensation divides by."""
        return self._lookup(theta, self.i_max) / self.i_max

    @property
    def resistance(self) -> float:
        """Phase resistance at the present winding temperature, ohm."""
        return self.r20 * (1 + self.alpha_cu * (self.temperature - 20.0))

    def copy_state(self, other: "PMSM") -> None:
        """Take the state of an identical actuator (the twin of an axis, same inputs)."""
        self.i_q, self.i_mean, self.temperature = other.i_q, other.i_mean, other.temperature
        self.torque = other.torque
        self.current_limited, self.voltage_limited = other.current_limited, other.voltage_limited
        self.idle = other.idle

    def step(self, demand: float, theta: float, omega: float) -> float:
        """Advance one period under a torque demand (N m) at angle theta (rad) and speed omega
        (rad/s); return the period-mean delivered torque, N m."""
        temp = self.temperature
        amb = self._ambient
        i0 = self.i_q
        i_max = self.i_max
        i_ref = demand / (self._kt_at(theta) if self._compensate else self.kt)
        if i_ref > i_max:
            i_ref = i_max
            self.current_limited += 1
        elif i_ref < -i_max:
            i_ref = -i_max
            self.current_limited += 1
        res = self.r20 * (1 + self.alpha_cu * (temp - 20.0))
        if self.ideal:
            i1 = i_mean = i_ref
        else:
            i1 = i_ref + (i0 - i_ref) * self._a
            i_mean = i_ref + (i0 - i_ref) * self._mean
            e = self.ke * omega
            v_q = res * i_mean + self._ell_dt * (i1 - i0) + e
            v_d = self.pole_pairs * omega * self.drive.phase_inductance * i_mean
            if v_q * v_q + v_d * v_d > self._vmax2:
                i1, i_mean = self._voltage_limited(i0, i_ref, v_q, v_d, e, res)
        self.i_q = i1
        self.i_mean = i_mean
        self.temperature = temp = temp + self._dt_c * (
            1.5 * res * i_mean * i_mean - (temp - amb) * self._cool)
        self.idle = i1 == 0.0 and temp == amb and self._idle_torque_free
        self.torque = t = self._lookup(theta, i_mean)
        return t

    def _voltage_limited(self, i0: float, i_ref: float, v_q: float, v_d: float, e: float,
                         res: float) -> tuple[float, float]:
        """The RL response of the winding with v_q held at the bus limit for one period."""
        self.voltage_limited += 1
        v_lim = math.sqrt(max(self._vmax2 - v_d * v_d, 0.0))
        v_q = v_lim if v_q > 0 else -v_lim
        i_ss = (v_q - e) / res
        tau_e = self.drive.phase_inductance / res
        a = math.exp(-self.dt / tau_e)
        i1 = i_ss + (i0 - i_ss) * a
        i_mean = i_ss + (i0 - i_ss) * (1 - a) * tau_e / self.dt
        if (i_ss - i_ref) * (i_ref - i0) > 0:  # the limit still overshoots the target: stop there
            lo, hi = (i0, i_ref) if i0 < i_ref else (i_ref, i0)
            i1 = min(max(i1, lo), hi)
            i_mean = min(max(i_mean, lo), hi)
        if not abs(i_mean) <= UNSTABLE_CURRENT * self.i_max:
            # back-EMF braking at the bus limit, explicit from one period to the next: with a
            # stiff machine (large Kt^2 / R against the inertia) it overshoots and grows
            raise ActuatorUnstable(
                f"a period-mean current of {i_mean:.3g} A, {abs(i_mean) / self.i_max:.3g} x "
                f"rated, at the bus voltage limit (back-EMF {e:.3g} V): the period-by-period "
                f"model is unstable for this machine (Kt {self.kt:.3g} N m/A, R {res:.3g} ohm) "
                f"at T_s = {self.dt:g} s")
        return i1, i_mean
