"""Run one episode of a policy and keep everything that happened as arrays.

Sample k of a :class:`Trajectory` is the control period [t_k, t_k + T_s): the true and measured
state and the reference at t_k, the policy's demand u_k, and what the plant did with it during
the period (delayed demand, delivered torque, currents, temperatures, load).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from . import jsonfile
from .plant import AXES
from .policy import PerAxis

UNITS = {"time": "s", "angle": "rad", "rate": "rad/s", "reference": "rad",
         "reference_rate": "rad/s", "measured_angle": "rad", "demand": "N m", "applied": "N m",
         "delivered_torque": "N m", "actuator_torque": "N m", "i_q": "A",
         "temperature": "degC", "load_torque": "N m", "reward": "rad^2"}
# columns: per controlled axis, except per actuator (pitch_a, pitch_b, roll_a, roll_b)
PER_ACTUATOR = ("actuator_torque", "i_q", "temperature")
STATE = ("angle", "rate", "reference", "reference_rate")  # at t_k; the rest over [t_k, t_k+1)


@dataclass
class Trajectory:
    """Arrays of one episode (sample k = control period k), SI units, and what produced them."""

    time: np.ndarray                      # (N,) s
    signals: dict[str, np.ndarray]        # name -> (N, n) arrays, see SIGNALS and below
    telemetry: dict[str, np.ndarray] = field(default_factory=dict)   # name -> (N,)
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

    def to_dict(self) -> dict[str, Any]:
        return {"meta": self.meta, "time": self.time.tolist(),
                "signals": {k: v.tolist() for k, v in self.signals.items()},
                "telemetry": {k: v.tolist() for k, v in self.telemetry.items()}}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "Trajectory":
        return cls(time=np.asarray(data["time"], dtype=float),
                   signals={k: np.asarray(v, dtype=float) for k, v in data["signals"].items()},
                   telemetry={k: np.asarray(v, dtype=float)
                              for k, v in data.get("telemetry", {}).items()},
                   meta=data.get("meta", {}))

    def save(self, path: str | Path) -> Path:
        return jsonfile.write(path, self.to_dict())

    @classmethod
    def load(cls, path: str | Path) -> "Trajectory":
        return cls.from_dict(jsonfile.read(path, "trajectory"))


def run_episode(env, policy, seed: int | None = None,
                progress: Callable[[int, int], None] | None = None) -> Trajectory:
    """Run ``policy`` on ``env`` (``Sidestick-v0``, wrapped or not) for one whole episode.

    A single-axis policy on a multi-axis scenario gets one copy per axis (:class:`PerAxis`). A
    policy with an ``observe_truth(model)`` method is told the true plant after its reset (the
    oracle hook of the paper's literal adaptive law).
    ``progress(k, n)`` is called every 100 steps.
    """
    base = env.unwrapped
    obs, info = env.reset(seed=seed)
    models = base.nominal_models()
    if len(models) == 1:
        policy.reset(models[0])
    else:
        if not isinstance(policy, PerAxis):
            policy = PerAxis(policy, len(models))
        policy.reset(models)
    if hasattr(policy, "observe_truth"):  # oracle studies only (see AdaptiveOptimalSMC)
        truth = tuple(base.true_model(a) for a in base.axes)
        policy.observe_truth(truth[0] if len(truth) == 1 else truth)
    n = base._n_steps
    snaps = [base.snapshot()]
    demand, observed, rewards, tel = [], [], [], []
    telemetry_of = getattr(policy, "telemetry", None)
    for k in range(n):
        u = policy(obs)
        if telemetry_of is not None:
            tel.append(telemetry_of())
        observed.append(obs)
        obs, reward, terminated, truncated, info = env.step(u)
        demand.append(u)
        rewards.append(reward)
        snaps.append(base.snapshot())
        if progress is not None and k % 100 == 0:
            progress(k, n)
        if terminated or truncated:
            n = k + 1
            break
    return _trajectory(base, policy, seed, np.array(snaps), demand, observed, rewards, tel, info)


def _trajectory(base, policy, seed, snaps, demand, observed, rewards, tel, info) -> Trajectory:
    n = len(rewards)
    cols, at = {}, 0
    for name, width in base.SNAPSHOT:
        cols[name] = snaps[:, at:at + width]
        at += width
    ax = [AXES.index(a) for a in base.axes]
    signals = {}
    for name, block in cols.items():
        rows = block[:n] if name in STATE or name == "time" else block[1:n + 1]
        if name == "time":
            continue
        signals[name] = rows if name in PER_ACTUATOR else rows[:, ax]
    torque = cols["actuator_torque"][1:n + 1]
    signals["delivered_torque"] = (torque[:, 0::2] + torque[:, 1::2])[:, ax]
    signals["demand"] = np.asarray(demand, dtype=float).reshape(n, -1)
    signals["measured_angle"] = np.asarray(observed, dtype=float).reshape(n, -1)[:, 0::4]
    signals["reward"] = np.asarray(rewards, dtype=float)
    scenario = base.realized_scenario
    meta = {
        "scenario": scenario.name,
        "scenario_figures": scenario.summary(),
        "policy": getattr(policy, "name", type(policy).__name__),
        "policy_params": getattr(policy, "params", lambda: {})(),
        "axes": list(base.axes),
        "seed": seed,
        "dt": base.timing.control_period,
        "delay": base.timing.delay,
        "torque_limit": base.torque_limit,
        "saturation_count": info["saturation_count"],
        "current_limited": info["current_limited"],
        "voltage_limited": info["voltage_limited"],
        "assumptions": base.assumptions(),
        "units": UNITS,
    }
    names = list(dict.fromkeys(key for row in tel for key in row))
    telemetry = {key: np.array([row.get(key, np.nan) for row in tel], dtype=float) for key in names}
    return Trajectory(time=cols["time"][:n, 0].copy(), signals=signals, telemetry=telemetry,
                      meta=meta)
