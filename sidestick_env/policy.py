"""What a policy is: the small protocol controllers follow, and per-axis composition.

A policy is reset with the nominal :class:`~sidestick_env.model.PlantModel` of its axis and then
maps an observation of that axis, ``(theta, omega, theta_ref, omega_ref)``, to a torque demand
(N m). It knows nothing of MuJoCo. ``telemetry()`` optionally returns internal signals by name
(floats), recorded every step by :func:`~sidestick_env.episode.run_episode`.
"""

from __future__ import annotations

import copy
from typing import Protocol, Sequence, runtime_checkable

import numpy as np

from .model import PlantModel


@runtime_checkable
class Policy(Protocol):
    def reset(self, model: PlantModel) -> None: ...

    def __call__(self, obs: np.ndarray) -> np.ndarray: ...


def telemetry(policy: object) -> dict[str, float]:
    """The policy's telemetry, or an empty dict if it has none."""
    fn = getattr(policy, "telemetry", None)
    return fn() if fn is not None else {}


class PerAxis:
    """One independent copy of a single-axis policy per controlled axis.

    Telemetry names are prefixed with the axis (``pitch.sigma``).
    """

    def __init__(self, policy: Policy, n_axes: int):
        self.policies = [copy.deepcopy(policy) for _ in range(n_axes)]
        self.name = getattr(policy, "name", type(policy).__name__)
        self._axes: Sequence[str] = ()

    def reset(self, models: Sequence[PlantModel]) -> None:
        if len(models) != len(self.policies):
            raise ValueError(f"PerAxis holds {len(self.policies)} policies, got {len(models)} models")
        self._axes = [m.axis for m in models]
        for p, m in zip(self.policies, models):
            p.reset(m)

    def observe_truth(self, models: Sequence[PlantModel]) -> None:
        for p, m in zip(self.policies, models):
            if hasattr(p, "observe_truth"):
                p.observe_truth(m)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return np.concatenate([np.asarray(p(obs[4 * i:4 * i + 4]), dtype=float).reshape(1)
                               for i, p in enumerate(self.policies)])

    def telemetry(self) -> dict[str, float]:
        out = {}
        for axis, p in zip(self._axes, self.policies):
            out.update({f"{axis}.{k}": v for k, v in telemetry(p).items()})
        return out
