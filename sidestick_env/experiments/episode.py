"""Run one episode of a policy and keep everything that happened as arrays.

Sample k of a :class:`Trajectory` is the control period [t_k, t_k + T_s): the signals declared
"at t_k" (state, measurement, reference) at its start, the others (the policy's demand, the
delayed torque, currents, temperatures, load, reward) over it; the columns are the declared
:data:`~sidestick_env.base.signals.SIGNALS`, per controlled axis, per actuator or one value.
The trajectory carries the realized scenario (for ``random``: the draw), which metrics, plots,
recordings and its JSON read.
"""

from __future__ import annotations

import operator
from dataclasses import dataclass, field
from itertools import chain
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..base import files
from ..base.policy import PerAxis, as_policy
from ..base.signals import ACTUATOR, AXIS, BY_NAME, SIMULATED, STATE, Signal
from ..base.units import AXES
from ..scenarios import Scenario


@dataclass
class Trajectory:
    """Arrays of one episode (sample k = control period k), SI units, and what produced them.

    ``signals``: name -> (N, n) per axis or actuator, (N,) for one value; ``telemetry``: the
    policy's, name -> (N,); ``scenario``: the realized scenario; ``meta``: policy, seed,
    timing, assumptions and the description of every column (``meta["signals"]``).
    """

    time: np.ndarray
    signals: dict[str, np.ndarray]
    scenario: Scenario
    telemetry: dict[str, np.ndarray] = field(default_factory=dict)
    meta: dict[str, Any] = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        if name == "time":
            return self.time
        if name in self.signals:
            return self.signals[name]
        if name in self.telemetry:
            return self.telemetry[name]
        raise KeyError(f"no signal {name!r}; have time, {', '.join(self.signals)}, "
                       f"{', '.join(self.telemetry)}")

    def __len__(self) -> int:
        return len(self.time)

    @property
    def axes(self) -> tuple[str, ...]:
        """The controlled axes (the columns of per-axis signals)."""
        return self.scenario.axes

    def signal(self, name: str) -> Signal:
        """The description of a column (its unit, shape, meaning, drawing)."""
        row = self.meta.get("signals", {}).get(name)
        return Signal.from_row(row) if row else BY_NAME.get(name, Signal(name, ""))

    def to_dict(self) -> dict[str, Any]:
        return {"meta": self.meta, "scenario": self.scenario.to_dict(),
                "time": self.time.tolist(),
                "signals": {k: v.tolist() for k, v in self.signals.items()},
                "telemetry": {k: v.tolist() for k, v in self.telemetry.items()}}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "Trajectory":
        if "scenario" not in data:
            raise ValueError("trajectory: no realized scenario (written by sidestick_env "
                             "< 0.2?); run the episode again")
        return cls(time=np.asarray(data["time"], dtype=float),
                   signals={k: np.asarray(v, dtype=float) for k, v in data["signals"].items()},
                   scenario=Scenario.from_dict(data["scenario"]),
                   telemetry={k: np.asarray(v, dtype=float)
                              for k, v in data.get("telemetry", {}).items()},
                   meta=data.get("meta", {}))

    def save(self, path: str | Path) -> Path:
        return files.write(path, self.to_dict())

    @classmethod
    def load(cls, path: str | Path) -> "Trajectory":
        try:
            return cls.from_dict(files.read(path, "trajectory"))
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"trajectory file {path}: {exc}") from None


def run_episode(env, policy, seed: int | None = None,
                progress: Callable[[int, int], None] | None = None) -> Trajectory:
    """Run ``policy`` on ``env`` (``Sidestick-v0``, wrapped or not) for one whole episode.

    ``policy`` follows :class:`~sidestick_env.base.policy.Policy` (or just has ``reset`` and
    ``__call__``). A single-axis policy on a multi-axis scenario gets one copy per axis
    (:class:`PerAxis`). After its reset the policy is told the true plant
    (``observe_truth``, a no-op unless it is an oracle). ``progress(k, n)`` is called every
    100 steps.
    """
    base = env.unwrapped
    obs, info = env.reset(seed=seed)
    models = base.nominal_models()
    truth = tuple(base.true_model(a) for a in base.axes)
    if len(models) == 1:
        policy = as_policy(policy)
        policy.reset(models[0])
        policy.observe_truth(truth[0])
    else:
        if not isinstance(policy, PerAxis):
            policy = PerAxis(policy, len(models))
        policy.reset(models)
        policy.observe_truth(truth)
    sim = base.sim
    n = sim.n_steps
    records = [sim.values]
    rewards, tel = [], []
    for k in range(n):
        u = policy(obs)
        tel.append(policy.telemetry())
        obs, reward, terminated, truncated, info = env.step(u)
        rewards.append(reward)
        records.append(sim.values)
        if progress is not None and k % 100 == 0:
            progress(k, n)
        if terminated or truncated:
            break
    return _trajectory(base, policy, seed, records, rewards, tel, truth)


def column(values: list[dict], signal: Signal, axes: list[int]) -> np.ndarray:
    """One signal over a list of :attr:`Simulation.values <sidestick_env.sim.Simulation.values>`
    (or ``info``) dicts: (N,) for one value, (N, n) per actuator or per axis (the axes given by
    index) (``np.fromiter``: about twice as fast as ``np.array`` on a list of tuples)."""
    n = len(values)
    items = map(operator.itemgetter(signal.name), values)
    if signal.per == AXIS or signal.per == ACTUATOR:
        width = len(signal.columns)
        rows = np.fromiter(chain.from_iterable(items), np.float64, n * width).reshape(n, width)
        return rows[:, axes] if signal.per == AXIS else rows
    return np.fromiter(items, np.float64, n)


def _trajectory(base, policy, seed, records, rewards, tel, truth) -> Trajectory:
    n = len(rewards)
    ax = [AXES.index(a) for a in base.axes]
    states, periods = records[:n], records[1:n + 1]
    signals = {s.name: column(states if s.at == STATE else periods, s, ax) for s in SIMULATED}
    signals["reward"] = np.asarray(rewards, dtype=float)
    time = signals.pop("time")
    names = list(dict.fromkeys(key for row in tel for key in row))
    telemetry = {key: np.array([row.get(key, np.nan) for row in tel], dtype=float) for key in names}
    declared = {s.name: s for s in policy.telemetry_signals}
    described = {name: BY_NAME[name] for name in signals}
    described |= {name: declared.get(name, Signal(name, "", group="telemetry")) for name in names}
    meta = {
        "policy": policy.name,
        "policy_params": policy.params(),
        "seed": seed,
        "dt": base.timing.control_period,
        "delay": base.timing.delay,
        "torque_limit": base.torque_limit,
        "grip_arm": base.plant.grip_arm,
        "true_inertia": {m.axis: m.J for m in truth},
        "saturation_count": int(signals["saturation_count"][-1]),
        "current_limited": int(signals["current_limited"][-1]),
        "voltage_limited": int(signals["voltage_limited"][-1]),
        "assumptions": base.assumptions(),
        "signals": {name: s.row() for name, s in described.items()},
    }
    return Trajectory(time=time, signals=signals, scenario=base.realized_scenario,
                      telemetry=telemetry, meta=meta)
