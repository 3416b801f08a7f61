"""Gymnasium environment ``Sidestick-v0``: a thin wrapper around :class:`~.sim.Simulation`.

The tables are in the class docstring (``help(SidestickEnv)``), generated from the declared
signals (:mod:`.base.signals`).

May import: base, magnetics, plant, scenarios, sim, gymnasium.
"""

from __future__ import annotations

import math
import operator
import textwrap
from pathlib import Path
from typing import Any, Mapping

import gymnasium as gym
import numpy as np

from .base.linear import PlantModel
from .base.params import Drive, Timing
from .base.signals import BY_NAME, OBSERVATION, SIMULATED, markdown
from .base.units import AXES
from .magnetics.torque_map import TorqueMap
from .scenarios import Scenario, get_scenario
from .sim import Simulation

_OBSERVE = operator.itemgetter(*OBSERVATION)
assert len(OBSERVATION) == 4 and len(AXES) == 2   # as _observation unpacks them
RESET_OPTIONS: tuple[str, ...] = ()   # the keys reset(options=...) accepts (none yet)
MAX_PIXELS = 8192


def _pixels(name: str, value: Any) -> int:
    """A frame size: a whole number of pixels, 1 to MAX_PIXELS."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) \
            or not 1 <= value <= MAX_PIXELS:
        raise ValueError(f"{name} = {value!r}: expected a whole number of pixels, 1 to "
                         f"{MAX_PIXELS}")
    return int(value)


def _indent(text: str) -> str:
    return textwrap.indent(text, "    ")


class SidestickEnv(gym.Env):
    __doc__ = f"""The active sidestick under a scenario.

    ## Description

    A two-axis gimbal sidestick (MuJoCo, ``assets/sidestick.xml``: joints ``pitch`` and
    ``roll``), each axis driven by two PMSM actuators in parallel (motors ``pitch_a``,
    ``pitch_b``, ``roll_a``, ``roll_b``) whose torque comes from a Halbach-derived torque map,
    behind an input transport delay t_d (default 0.05 s). The agent commands a torque per
    controlled axis every control period T_s (default 1 ms) and is asked to track the
    scenario's reference.

    ## Action space

    ``Box(-T_max, T_max, (n_axes,), float64)``: torque demand per controlled axis, N m, in the
    order pitch, roll. T_max is the axis limit, two actuators at rated current (6.75 N m with
    the packaged map).
    A demand beyond it is saturated and counted (``info["saturated"]``,
    ``info["saturation_count"]``); a NaN or infinite demand or a wrong shape raises
    ``ValueError``.

    ## Observation space

    ``Box(-inf, inf, ({len(OBSERVATION)} n_axes,), float64)``: per controlled axis i, in the order
    pitch, roll, ``obs[{len(OBSERVATION)} i + j]`` is the j-th of:

{_indent(markdown(BY_NAME[n] for n in OBSERVATION))}

    ## Rewards

    ``reward = -sum_axes (theta_ref - theta)^2`` in rad^2, with the true angle after the step.

    ## Starting state

    At rest at the centre (both angles and rates 0), actuators idle at ambient temperature.
    ``reset(seed=None, options=None)``: ``seed`` None or an integer >= 0; ``options`` takes no
    key yet, and any key given raises ``ValueError`` (it is not ignored).

    ## Episode end

    Truncation when the scenario's duration has elapsed (``duration / T_s`` steps).
    Termination only if the simulation diverges (MuJoCo's instability warnings: a NaN,
    infinite or huge state, acceleration or control; or a non-finite state): never a silent
    reset. ``info["termination"]`` then names the reason, and the state it can no longer
    know is NaN (observation, angles, rates and reward of that step).

    ## Info

    After each step, every simulated signal (tuples per axis are in the order (pitch, roll)
    whichever axes are controlled; per actuator (pitch_a, pitch_b, roll_a, roll_b)); "at t_k"
    is the state after the step, "over the period" what the step did:

{_indent(markdown(SIMULATED))}

    ## Arguments

    | parameter | type | default | description |
    |---|---|---|---|
    | `scenario` | str or Scenario | `"nominal_step"` | a name of `sidestick scenarios`, or a Scenario built by hand |
    | `control_period` | float | {Timing.control_period} | T_s, s |
    | `delay` | float | {Timing.delay} | input transport delay t_d, s (a whole number of T_s) |
    | `physics_dt` | float | {Timing.physics_dt} | MuJoCo step, s (T_s a whole number of it) |
    | `drive` | Drive | `Drive()` | PMSM drive figures (bus voltage, inductance, current loop, cooling) |
    | `torque_map` | path or TorqueMap | packaged | T(theta, i_q) of the actuators |
    | `ideal_current_loop` | bool | False | i_q follows its reference at once |
    | `mjcf` | path | packaged | another model file with the same joints, motors and sites |
    | `render_mode` | str | None | None or "rgb_array" (headless) |
    | `width`, `height` | int | 480 | frame size, pixels |
    """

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
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode = {render_mode!r}: allowed None or 'rgb_array'")
        size = tuple(_pixels(name, v) for name, v in (("height", height), ("width", width)))
        self.sim = Simulation(get_scenario(scenario), Timing(control_period, delay, physics_dt),
                              torque_map, drive, ideal_current_loop, mjcf)
        self.render_mode = render_mode
        self._size = size
        self._renderer = None
        self._renderer_plant = None
        self.axes = self.sim.axes
        self._ax = [AXES.index(a) for a in self.axes]
        self._one = self._ax[0] if len(self._ax) == 1 else None   # else both, in AXES order
        n, lim = len(self.axes), self.sim.torque_limit
        self.action_space = gym.spaces.Box(-lim, lim, (n,), np.float64)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (len(OBSERVATION) * n,),
                                                np.float64)


    # --- what the simulation knows -------------------------------------------------------
    scenario = property(lambda self: self.sim.scenario, doc="The scenario (template).")
    timing = property(lambda self: self.sim.timing, doc="Control period, delay, physics step.")
    torque_limit = property(lambda self: self.sim.torque_limit, doc="Axis limit, N m.")
    torque_map = property(lambda self: self.sim.torque_map, doc="The actuators' torque map.")
    mjcf = property(lambda self: self.sim.mjcf, doc="The model file.")

    @property
    def plant(self):
        if self.sim.plant is None:
            raise RuntimeError("call reset() first: the random scenario draws its plant there")
        return self.sim.plant

    @property
    def realized_scenario(self) -> Scenario:
        """The scenario of the current episode (for ``random``: the draw)."""
        if self.sim.k < 0:
            raise RuntimeError("call reset() first")
        return self.sim.realized

    def _axis(self, axis: str | None) -> str:
        if axis is None:
            if len(self.axes) != 1:
                raise ValueError(f"scenario {self.scenario.name!r} controls {self.axes}: "
                                 f"name the axis")
            return self.axes[0]
        return axis

    def nominal_model(self, axis: str | None = None) -> PlantModel:
        """Nominal model of a controlled axis (the only one if None): J and B of the MJCF
        hands-off, from MuJoCo."""
        return self.sim.nominal_model(self._axis(axis))

    def nominal_models(self) -> tuple[PlantModel, ...]:
        return tuple(self.sim.nominal_model(a) for a in self.axes)

    def true_model(self, axis: str | None = None) -> PlantModel:
        """The true plant of this episode (oracle studies only)."""
        return self.sim.true_model(self._axis(axis))

    def assumptions(self) -> list[dict[str, Any]]:
        """Every assumed figure that shapes this environment's results."""
        return self.sim.assumptions()

    # --- gymnasium API -------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode. ``seed``: None or an integer >= 0. ``options``: none is supported
        yet (:data:`RESET_OPTIONS`); any given raises ``ValueError`` rather than being
        ignored."""
        if seed is not None and (isinstance(seed, (bool, np.bool_))
                                 or not isinstance(seed, (int, np.integer)) or seed < 0):
            raise ValueError(f"seed = {seed!r}: expected None or an integer >= 0")
        if options is not None:
            if not isinstance(options, Mapping):
                raise TypeError(f"options = {options!r}: expected a dict of reset options")
            unknown = sorted(map(str, set(options) - set(RESET_OPTIONS)))
            if unknown:
                allowed = ", ".join(RESET_OPTIONS) or "none (this version takes no options)"
                raise ValueError(f"reset options {unknown} are not supported; allowed: "
                                 f"{allowed}")
        super().reset(seed=None if seed is None else int(seed))
        self.sim.reset(self.np_random)
        return self._observation(), self._info()

    def step(self, action):
        sim = self.sim
        if not 0 <= sim.k < sim.end:
            raise RuntimeError("call reset() before step()" if sim.k < 0 else
                               f"the episode terminated ({sim.termination}): call reset()"
                               if sim.terminated else
                               f"the episode ended at {self.scenario.duration} s: call reset()")
        u = self._check_action(action)
        sim.step(u[0], u[1])
        values = sim.values
        angles, ref = values["angle"], values["reference"]
        reward = 0.0
        for i in self._ax:
            e = ref[i] - angles[i]
            reward -= e * e
        return self._observation(), reward, sim.terminated, sim.done, self._info()

    def _check_action(self, action) -> list[float]:
        if type(action) is np.ndarray and action.dtype == np.float64 \
                and action.shape == self.action_space.shape:   # the common case, made fast
            x = action.tolist()
            total = sum(x)
            if total - total == 0.0:   # all finite (else NaN): the checks below name the bad one
                if self._one is None:
                    return x
                u = [0.0, 0.0]
                u[self._one] = x[0]
                return u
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
        # the four declared signals of each controlled axis (OBSERVATION), unpacked by name
        # order: a third cheaper than a comprehension over them (the hot loop)
        m, r, ref, ref_rate = _OBSERVE(self.sim.values)
        if self._one is not None:
            i = self._one
            return np.array([m[i], r[i], ref[i], ref_rate[i]])
        return np.array([m[0], r[0], ref[0], ref_rate[0], m[1], r[1], ref[1], ref_rate[1]])

    def _info(self) -> dict[str, Any]:
        return dict(self.sim.values)   # a copy: what the user does to it stays theirs

    def __getstate__(self) -> dict:
        """Copies and pickles carry the episode on (the plant re-takes its MuJoCo views); a
        renderer is not copied (made again on the next render)."""
        state = self.__dict__.copy()
        state["_renderer"] = state["_renderer_plant"] = None
        return state

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        import mujoco

        model, data = self.plant.visual()
        if self._renderer is None or self._renderer_plant is not self.plant:
            if self._renderer is not None:
                self._renderer.close()
            h, w = self._size
            self._renderer = mujoco.Renderer(model, h, w)
            self._renderer_plant = self.plant
        self._renderer.update_scene(data, camera="side")
        return self._renderer.render()

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
