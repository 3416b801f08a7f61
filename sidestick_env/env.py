"""Gymnasium environment ``Sidestick-v0``: the active sidestick under a scenario.

## Description

A two-axis gimbal sidestick (MuJoCo, ``assets/sidestick.xml``), each axis driven by two PMSM
actuators in parallel whose torque comes from a Halbach-derived torque map, behind an input
transport delay t_d (default 0.05 s). The agent commands a torque per controlled axis every
control period T_s (default 1 ms) and is asked to track the scenario's reference.

## Action space

``Box(-T_max, T_max, (n_axes,), float64)``: torque demand per controlled axis, N m, in the order
pitch, roll. T_max is the axis limit, two actuators at rated current (about 6.5 N m). A demand
beyond it is saturated and counted in ``info["saturation_count"]``; a NaN or infinite demand or
a wrong shape raises ``ValueError``.

## Observation space

``Box(-inf, inf, (4 n_axes,), float64)``, per controlled axis:

| index | observation                      | unit  |
|-------|----------------------------------|-------|
| 4i+0  | measured angle (with noise)      | rad   |
| 4i+1  | measured angular rate (w/ noise) | rad/s |
| 4i+2  | reference angle                  | rad   |
| 4i+3  | reference angular rate           | rad/s |

## Rewards

``reward = -sum_axes (theta_ref - theta)^2`` in rad^2, with the true angle after the step.

## Episode end

Truncation when the scenario's duration has elapsed (``duration / T_s`` steps); no termination.

## Info

Values are floats and tuples of floats (cheap to build at 1 kHz; ``np.asarray`` them if needed),
per axis in the order (pitch, roll) whichever axes are controlled: ``time`` (s, after the step);
``angle``, ``rate`` (true state, rad and rad/s); ``reference`` (rad); ``load_torque`` (N m);
``demand`` (the saturated, delayed demand reaching the actuators, N m); ``delivered_torque``
(N m); per actuator in the order pitch_a, pitch_b, roll_a, roll_b:
``actuator_torque`` (N m), ``i_q`` (period-mean A), ``temperature`` (degC); ``saturated`` (this
step), ``saturation_count``, ``current_limited``, ``voltage_limited`` (event counts).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from . import paths
from .magnetics.torque_map import TorqueMap
from .model import PlantModel
from .params import Drive, Timing, describe
from .plant import AXES, Plant, axis_torque_limit, inertia_and_damping, nominal_parameters
from .scenarios import Scenario, get_scenario


_NO_NOISE = (0.0, 0.0, 0.0, 0.0)


class SidestickEnv(gym.Env):
    """The active sidestick under a scenario; see the module docstring for the tables."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, scenario: str | Scenario = "nominal_step", *,
                 control_period: float = Timing.control_period,
                 delay: float = Timing.delay,
                 physics_dt: float = Timing.physics_dt,
                 drive: Drive | None = None,
                 torque_map: str | Path | TorqueMap | None = None,
                 ideal_current_loop: bool = False,
                 mjcf: str | Path | None = None,
                 render_mode: str | None = None,
                 width: int = 480, height: int = 480):
        self.timing = Timing(control_period, delay, physics_dt)
        self.scenario = get_scenario(scenario)
        if torque_map is None or isinstance(torque_map, (str, Path)):
            torque_map = TorqueMap.load(torque_map or paths.TORQUE_MAP)
        self.torque_map = torque_map
        self.drive = drive or Drive()
        self.ideal_current_loop = bool(ideal_current_loop)
        self.mjcf = Path(mjcf) if mjcf is not None else paths.MJCF
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode = {render_mode!r}: allowed None or 'rgb_array'")
        self.render_mode = render_mode
        self._size = (int(height), int(width))
        self._renderer = None

        self.axes = self.scenario.axes
        self._ax = [AXES.index(a) for a in self.axes]
        self._n_steps = round(self.scenario.duration / self.timing.control_period)
        self.torque_limit = axis_torque_limit(torque_map)
        n = len(self.axes)
        self.action_space = gym.spaces.Box(-self.torque_limit, self.torque_limit, (n,), np.float64)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (4 * n,), np.float64)
        self._plant: Plant | None = None
        self._realized: Scenario | None = None
        if self.scenario.randomize is None:
            self._build(self.scenario)
        self._k = -1

    # --- construction --------------------------------------------------------------------
    def _build(self, scenario: Scenario) -> None:
        if self._plant is None or self._plant.changes != scenario.plant:
            self._plant = Plant(scenario.plant, self.timing, self.torque_map, self.drive,
                                self.ideal_current_loop, self.mjcf)
            if self._renderer is not None:
                self._renderer.close()
                self._renderer = None
        self._realized = scenario
        t = np.arange(self._n_steps + 1) * self.timing.control_period
        s = scenario.sample(t)
        # per step k: (pitch ref, pitch ref rate, roll ref, roll ref rate) and (pitch, roll) load
        self._ref = np.stack([s[f"{a}_{x}"] for a in AXES for x in ("ref", "ref_rate")],
                             axis=1).tolist()
        self._load = [tuple(x) for x in np.stack([s[f"{a}_load"] for a in AXES], axis=1).tolist()]

    @property
    def plant(self) -> Plant:
        if self._plant is None:
            raise RuntimeError("call reset() first: the random scenario draws its plant there")
        return self._plant

    @property
    def realized_scenario(self) -> Scenario:
        """The scenario of the current episode (for ``random``: the draw)."""
        if self._realized is None:
            raise RuntimeError("call reset() first")
        return self._realized

    def nominal_model(self, axis: str | None = None) -> PlantModel:
        """Nominal model of a controlled axis: J and B of the MJCF hands-off, from MuJoCo."""
        if axis is None:
            if len(self.axes) != 1:
                raise ValueError(f"scenario {self.scenario.name!r} controls {self.axes}: "
                                 f"name the axis")
            axis = self.axes[0]
        if axis not in AXES:
            raise ValueError(f"axis = {axis!r}: allowed {AXES}")
        j, b = nominal_parameters(str(self.mjcf))[axis]
        return PlantModel(J=j, B=b, delay=self.timing.delay, dt=self.timing.control_period,
                          torque_limit=self.torque_limit, axis=axis)

    def nominal_models(self) -> tuple[PlantModel, ...]:
        return tuple(self.nominal_model(a) for a in self.axes)

    def true_model(self, axis: str | None = None) -> PlantModel:
        """The true plant of this episode as a PlantModel (J and B from the compiled, changed
        MJCF at the centre): for oracle studies only; a real controller does not know it."""
        nominal = self.nominal_model(axis)
        j, b = inertia_and_damping(self.plant.model)[nominal.axis]
        return PlantModel(J=j, B=b, delay=nominal.delay, dt=nominal.dt,
                          torque_limit=nominal.torque_limit, axis=nominal.axis)

    def assumptions(self) -> list[dict[str, Any]]:
        """Every assumed figure that shapes this environment's results."""
        rows = describe(self.timing, "timing.") + describe(self.drive, "drive.")
        tm = self.torque_map
        rows += [
            {"name": "torque_map", "value": tm.method, "unit": "", "source": "design",
             "note": f"Kt_nom {tm.kt_nominal:.4f} N m/A, ripple +-{100 * tm.ripple:.2f} %, "
                     f"rated {tm.rated_current:.3f} A ({tm.version})"},
            {"name": "torque_limit", "value": self.torque_limit, "unit": "N m",
             "source": "design", "note": "per axis: two actuators at rated current"},
            {"name": "ideal_current_loop", "value": self.ideal_current_loop, "unit": "",
             "source": "assumed", "note": ""},
        ]
        for axis in AXES:
            j, b = nominal_parameters(str(self.mjcf))[axis]
            rows.append({"name": f"nominal.{axis}.J", "value": j, "unit": "kg m^2",
                         "source": "assumed", "note": "MJCF masses, hands-off, from MuJoCo"})
            rows.append({"name": f"nominal.{axis}.B", "value": b, "unit": "N m s/rad",
                         "source": "design", "note": "MJCF joint damping"})
        return rows

    # --- gymnasium API -------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        scenario = self.scenario.realize(self.np_random)
        self._build(scenario)
        self._plant.reset()
        n = self._n_steps + 1
        noise = scenario.noise
        if noise.angle > 0 or noise.rate > 0:
            z = self.np_random.standard_normal((n, 2 * len(AXES)))
            z[:, 0::2] *= noise.angle
            z[:, 1::2] *= noise.rate
            self._noise = z.tolist()
        else:
            self._noise = None
        self._k = 0
        return self._observation(), self._info(False)

    def step(self, action):
        k = self._k
        if not 0 <= k < self._n_steps:
            raise RuntimeError("call reset() before step()" if k < 0 else
                               f"the episode ended at {self.scenario.duration} s: call reset()")
        u = self._check_action(action)
        plant = self._plant
        before = plant.saturated
        load = self._load[k]
        plant.step(u[0], u[1], load[0], load[1])
        self._k = k = k + 1
        angles = plant.angles
        ref = self._ref[k]
        reward = 0.0
        for i in self._ax:
            e = ref[2 * i] - angles[i]
            reward -= e * e
        return (self._observation(), reward, False, k >= self._n_steps,
                self._info(plant.saturated > before))

    def _check_action(self, action) -> list[float]:
        if type(action) is not np.ndarray:
            try:
                action = np.asarray(action, dtype=np.float64)
            except (TypeError, ValueError):
                raise ValueError(f"action {action!r} is not numeric: expected {len(self.axes)} "
                                 f"torque demand(s) in N m for {self.axes}") from None
        if action.shape != self.action_space.shape:
            raise ValueError(f"action has shape {action.shape}, expected "
                             f"{self.action_space.shape}: one torque demand (N m) per "
                             f"controlled axis {self.axes}")
        u = [0.0, 0.0]
        for i, x in zip(self._ax, action.tolist()):
            try:
                ok = math.isfinite(x)
            except TypeError:
                ok = False
            if not ok:
                raise ValueError(f"action for {AXES[i]} = {x!r}: torque demands must be finite "
                                 f"real numbers, within +-{self.torque_limit:.3f} N m")
            u[i] = x
        return u

    def _observation(self) -> np.ndarray:
        k = self._k
        p = self._plant
        angles, rates, ref = p.angles, p.rates, self._ref[k]
        nz = self._noise[k] if self._noise is not None else _NO_NOISE
        obs = []
        for i in self._ax:
            obs += (angles[i] + nz[2 * i], rates[i] + nz[2 * i + 1], ref[2 * i], ref[2 * i + 1])
        return np.array(obs)

    def _info(self, saturated: bool) -> dict[str, Any]:
        k = self._k
        p = self._plant
        a0, a1, a2, a3 = p.actuators
        ref = self._ref[k]
        return {
            "time": k * self.timing.control_period,
            "angle": p.angles,
            "rate": p.rates,
            "reference": (ref[0], ref[2]),
            "load_torque": self._load[k - 1 if k else 0],
            "demand": p.applied,
            "delivered_torque": (a0.torque + a1.torque, a2.torque + a3.torque),
            "actuator_torque": (a0.torque, a1.torque, a2.torque, a3.torque),
            "i_q": (a0.i_mean, a1.i_mean, a2.i_mean, a3.i_mean),
            "temperature": (a0.temperature, a1.temperature, a2.temperature, a3.temperature),
            "saturated": saturated,
            "saturation_count": p.saturated,
            "current_limited": a0.current_limited + a1.current_limited + a2.current_limited
            + a3.current_limited,
            "voltage_limited": a0.voltage_limited + a1.voltage_limited + a2.voltage_limited
            + a3.voltage_limited,
        }

    # Everything run_episode records, for all axes and actuators, as one flat tuple (cheap):
    SNAPSHOT = (("time", 1), ("angle", 2), ("rate", 2), ("reference", 2), ("reference_rate", 2),
                ("load_torque", 2), ("applied", 2), ("actuator_torque", 4), ("i_q", 4),
                ("temperature", 4))

    def snapshot(self) -> tuple[float, ...]:
        """The state now and what the plant did in the last period (see SNAPSHOT)."""
        k = self._k
        p = self._plant
        a0, a1, a2, a3 = p.actuators
        r = self._ref[k]
        return ((k * self.timing.control_period,) + p.angles + p.rates + (r[0], r[2], r[1], r[3])
                + self._load[k - 1 if k else 0] + p.applied
                + (a0.torque, a1.torque, a2.torque, a3.torque)
                + (a0.i_mean, a1.i_mean, a2.i_mean, a3.i_mean)
                + (a0.temperature, a1.temperature, a2.temperature, a3.temperature))

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        import mujoco

        model, data = self.plant.visual()
        if self._renderer is None:
            h, w = self._size
            self._renderer = mujoco.Renderer(model, h, w)
        self._renderer.update_scene(data, camera="side")
        return self._renderer.render()

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
