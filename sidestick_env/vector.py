"""``Sidestick-v0`` as a native gymnasium vector env: N sticks stepped together.

``gymnasium.make_vec("sidestick_env:Sidestick-v0", num_envs=N,
vectorization_mode="vector_entry_point", scenario=...)`` returns a :class:`SidestickVectorEnv`
on a :class:`~.batch.BatchSimulation`: the control period of all N sticks as numpy, MuJoCo
stepped for all N in C. Sub-env i is the single env (:class:`~.env.SidestickEnv`, same
arguments) seeded with ``seed + i``: the same observations, rewards, ends and info (tests: every
scenario, to 1e-9). Autoreset is gymnasium 1.x's default, ``NEXT_STEP``: the step after a
sub-env ends resets it (its action ignored, reward 0, neither terminated nor truncated) and
returns its first observation; the reset continues the sub-env's own generator, as
``env.reset()`` without a seed does. ``info`` maps every simulated signal to an array over
the sub-envs ((N,) or (N, 2) per axis, (N, 4) per actuator; ``termination`` a list of
strings).

May import: base, magnetics, plant, scenarios, sim, batch, env, gymnasium.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from .base.params import Drive, Timing
from .base.units import AXES
from .batch import BatchSimulation
from .env import RESET_OPTIONS
from .magnetics.torque_map import TorqueMap
from .scenarios import Scenario, get_scenario


class SidestickVectorEnv(gym.vector.VectorEnv):
    """N ``Sidestick-v0`` sub-envs of one scenario in one batch; see the module docstring.

    Arguments: ``num_envs`` (1 to 100000), ``nthread`` (MuJoCo's pool: None for the machine's
    cores, 0 for this thread) and those of :class:`~.env.SidestickEnv` but rendering.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 1, scenario: str | Scenario = "nominal_step", *,
                 control_period: float = Timing.control_period, delay: float = Timing.delay,
                 physics_dt: float = Timing.physics_dt, drive: Drive | None = None,
                 torque_map: str | Path | TorqueMap | None = None,
                 ideal_current_loop: bool = False, mjcf: str | Path | None = None,
                 nthread: int | None = None):
        self.batch = BatchSimulation(get_scenario(scenario), num_envs,
                                     Timing(control_period, delay, physics_dt), torque_map,
                                     drive, ideal_current_loop, mjcf, nthread)
        self.num_envs = self.batch.n
        self.axes = self.batch.axes
        self._ax = [AXES.index(a) for a in self.axes]
        n, lim = len(self.axes), self.batch.torque_limit
        self.single_action_space = gym.spaces.Box(-lim, lim, (n,), np.float64)
        self.single_observation_space = gym.spaces.Box(-np.inf, np.inf, (4 * n,), np.float64)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._started = False

    scenario = property(lambda self: self.batch.scenario, doc="The scenario (template).")
    timing = property(lambda self: self.batch.timing, doc="Control period, delay, physics step.")
    torque_limit = property(lambda self: self.batch.torque_limit, doc="Axis limit, N m.")

    def nominal_models(self):
        """The nominal model of each controlled axis (the same for every sub-env)."""
        sim = self.batch.sims[0]
        return tuple(sim.nominal_model(a) for a in self.axes)

    def true_models(self, axis: str) -> list:
        """The true plant of each sub-env's episode on an axis (oracle studies only)."""
        return [sim.true_model(axis) for sim in self.batch.sims]

    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict | None = None):
        """Reset every sub-env: ``seed`` None, an integer >= 0 (sub-env i gets seed + i) or
        one seed (or None) per sub-env; ``options`` as the single env's (none yet)."""
        n = self.num_envs
        if seed is None or isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [None] * n if seed is None else [int(seed) + i for i in range(n)]
        elif isinstance(seed, (list, tuple)) and len(seed) == n:
            seeds = list(seed)
        else:
            raise ValueError(f"seed = {seed!r}: expected None, an integer >= 0 or {n} seeds")
        for s in seeds:
            if s is not None and (isinstance(s, (bool, np.bool_))
                                  or not isinstance(s, (int, np.integer)) or s < 0):
                raise ValueError(f"seed {s!r}: expected None or an integer >= 0")
        if options is not None:
            if not isinstance(options, Mapping):
                raise TypeError(f"options = {options!r}: expected a dict of reset options")
            unknown = sorted(map(str, set(options) - set(RESET_OPTIONS)))
            if unknown:
                raise ValueError(f"reset options {unknown} are not supported; allowed: "
                                 f"{', '.join(RESET_OPTIONS) or 'none'}")
        for i, s in enumerate(seeds):
            if s is not None or self._rngs[i] is None:
                self._rngs[i] = seeding.np_random(None if s is None else int(s))[0]
        self.batch.reset(self._rngs)
        self._autoreset[:] = False
        self._started = True
        return self.batch.observation(self._ax), self._info()

    def step(self, actions):
        if not self._started:
            raise RuntimeError("call reset() before step()")
        u = self._check_actions(actions)
        batch = self.batch
        batch.step(u)
        values = batch.values
        reward = np.zeros(self.num_envs)
        for i in self._ax:
            e = values["reference"][:, i] - values["angle"][:, i]
            reward -= e * e
        terminated, truncated = batch.terminated.copy(), batch.done.copy()
        again = np.flatnonzero(self._autoreset)
        if again.size:   # NEXT_STEP: those that ended last step start again instead
            batch.reset({int(i): self._rngs[i] for i in again})
            reward[again] = 0.0
            terminated[again] = truncated[again] = False
        self._autoreset = terminated | truncated
        return batch.observation(self._ax), reward, terminated, truncated, self._info()

    def _check_actions(self, actions) -> np.ndarray:
        n = len(self.axes)
        try:
            a = np.asarray(actions, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"actions {actions!r} are not numeric: expected ({self.num_envs}, "
                             f"{n}) torque demands in N m for {self.axes}") from None
        if a.shape != (self.num_envs, n):
            raise ValueError(f"actions have shape {a.shape}, expected ({self.num_envs}, {n}): "
                             f"one torque demand (N m) per sub-env and controlled axis "
                             f"{self.axes}")
        if not np.isfinite(a).all():
            i, j = np.argwhere(~np.isfinite(a))[0]
            raise ValueError(f"action of sub-env {i} for {self.axes[j]} = {a[i, j]!r}: torque "
                             f"demands must be finite, within +-{self.torque_limit:.3f} N m")
        u = np.zeros((self.num_envs, 2))
        u[:, self._ax] = a
        return u

    def _info(self) -> dict[str, Any]:
        return dict(self.batch.values)

    def close_extras(self, **kwargs: Any) -> None:
        self.batch.close()
