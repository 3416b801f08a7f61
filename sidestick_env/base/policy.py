"""What a policy is: the protocol controllers follow, and per-axis composition.

A policy is reset with the nominal :class:`~.linear.PlantModel` of its axis and then maps the
observation of that axis (:data:`~.signals.OBSERVATION`: measured angle, measured rate,
reference, reference rate) to a torque demand in N m. It knows nothing of MuJoCo.

:class:`Policy` declares the protocol with the optional hooks and their defaults; controllers
subclass it. Any other object with ``reset(model)`` and ``__call__(obs)`` works too:
:func:`as_policy` gives it the defaults of the hooks it lacks.
"""

from __future__ import annotations

import copy
from typing import Any, Sequence

import numpy as np

from .linear import PlantModel
from .signals import OBSERVATION, Signal


class Policy:
    """A controller: ``reset(model)`` at the start of an episode, then ``policy(obs)`` every
    control period.

    Hooks (override as needed): :meth:`telemetry` (internal signals this step, recorded by the
    episode runner and described by :attr:`telemetry_signals`), :meth:`params` (the figures
    that shaped it, JSON-ready), :meth:`observe_truth` (told the true plant after the reset:
    for oracle studies only; a real controller does not know it), :meth:`reconfigure` (told
    mid-episode that its axis now has another model: after a lane failure, the halved torque
    limit).
    """

    name: str = "policy"          # a subclass without its own is named after its class
    telemetry_signals: tuple[Signal, ...] = ()

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if "name" not in cls.__dict__:
            cls.name = cls.__name__

    def reset(self, model: PlantModel) -> None:
        raise NotImplementedError

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def telemetry(self) -> dict[str, float]:
        return {}

    def params(self) -> dict[str, Any]:
        return {}

    def observe_truth(self, model: PlantModel) -> None:
        pass

    def reconfigure(self, model: PlantModel) -> None:
        """The axis changed mid-episode (a lane isolated: ``model.torque_limit`` halved):
        design against ``model`` from now on, keeping the episode's state. The default does
        nothing (a law that knows no limit)."""


class _Adapted(Policy):
    """Any object with ``reset(model)`` and ``__call__(obs)``, with the hooks it has."""

    def __init__(self, obj: Any):
        for needed in ("reset", "__call__"):
            if not callable(getattr(obj, needed, None)):
                raise TypeError(f"{obj!r} is not a policy: it needs reset(model) and "
                                f"__call__(obs)")
        self.obj = obj
        self.name = getattr(obj, "name", type(obj).__name__)
        self.telemetry_signals = tuple(getattr(obj, "telemetry_signals", ()))
        self.reset = obj.reset
        for hook in ("telemetry", "params", "observe_truth", "reconfigure"):
            if callable(getattr(obj, hook, None)):
                setattr(self, hook, getattr(obj, hook))

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return self.obj(obs)


def observation(obs: Any, who: str) -> tuple[float, float, float, float]:
    """One axis's observation as four floats (:data:`~.signals.OBSERVATION`), for a policy's
    first line: a ValueError naming ``who`` if it is not four finite numbers, raised before
    the policy's state is touched (one bad observation does not poison the next ones)."""
    try:
        theta, omega, ref, ref_rate = obs.tolist() if hasattr(obs, "tolist") else obs
        x = theta + omega + ref + ref_rate
        bad = x - x   # NaN for a NaN or an infinity, else 0.0
    except (TypeError, ValueError):
        raise ValueError(f"{who}: observation {obs!r} must be 4 numbers "
                         f"({', '.join(OBSERVATION)})") from None
    if bad:
        raise ValueError(f"{who}: observation {obs!r} is not finite: a policy takes finite "
                         f"{', '.join(OBSERVATION)}")
    return theta, omega, ref, ref_rate


class NotReset:
    """Stands for a policy's episode state before its first reset: any use raises a
    RuntimeError naming the policy (and costs nothing once it is reset)."""

    def __init__(self, who: str):
        self.who = who

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__") or name == "who":   # copy and pickle look for these
            raise AttributeError(name)
        raise RuntimeError(f"{self.who}: call reset(model) before the first call")


def check_model(model: Any, who: str) -> PlantModel:
    """``model`` if it is a PlantModel, else a TypeError naming ``who``."""
    if not isinstance(model, PlantModel):
        raise TypeError(f"{who}.reset: expected a PlantModel (env.unwrapped.nominal_model()), "
                        f"not {model!r}")
    return model


def as_policy(obj: Any) -> Policy:
    """``obj`` itself if it is a :class:`Policy`, else ``obj`` with the hooks' defaults."""
    return obj if isinstance(obj, Policy) else _Adapted(obj)


class PerAxis(Policy):
    """One independent copy of a single-axis policy per controlled axis.

    Telemetry names are prefixed with the axis (``pitch.sigma``); the truth hook reaches every
    copy with its own axis's model.
    """

    def __init__(self, policy: Any, n_axes: int):
        policy = as_policy(policy)
        self.policies = [copy.deepcopy(policy) for _ in range(n_axes)]
        self.name = policy.name
        self._axes: Sequence[str] = ()
        self.telemetry_signals = ()

    def reset(self, models: Sequence[PlantModel]) -> None:
        if len(models) != len(self.policies):
            raise ValueError(f"PerAxis holds {len(self.policies)} policies, got {len(models)} "
                             f"models")
        self._axes = [m.axis for m in models]
        for p, m in zip(self.policies, models):
            p.reset(m)
        self.telemetry_signals = tuple(
            Signal(**(s.row() | {"name": f"{axis}.{s.name}"}))
            for axis, p in zip(self._axes, self.policies) for s in p.telemetry_signals)

    def observe_truth(self, models: Sequence[PlantModel]) -> None:
        for p, m in zip(self.policies, models):
            p.observe_truth(m)

    def reconfigure(self, models: Sequence[PlantModel]) -> None:
        """Each copy told its axis's model (only the changed ones need to differ)."""
        for p, m in zip(self.policies, models):
            p.reconfigure(m)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        n = len(OBSERVATION)
        return np.concatenate([np.asarray(p(obs[n * i:n * i + n]), dtype=float).reshape(1)
                               for i, p in enumerate(self.policies)])

    def telemetry(self) -> dict[str, float]:
        out = {}
        for axis, p in zip(self._axes, self.policies):
            out.update({f"{axis}.{k}": v for k, v in p.telemetry().items()})
        return out

    def params(self) -> dict[str, Any]:
        return self.policies[0].params() if self.policies else {}
