"""Controllers for ``Sidestick-v0``, as policies (see :mod:`sidestick_env.policy`).

Each is reset with the nominal :class:`~sidestick_env.model.PlantModel` of its axis and maps
``(theta, omega, theta_ref, omega_ref)`` to a torque demand in N m. They know nothing of MuJoCo.
:func:`make` builds one by name: ``make("lqr", predictor="smith")``.
"""

from __future__ import annotations

from typing import Any, Callable

from .lqr import LQR, dlqr_gain
from .predictors import PREDICTORS, ExactPredictor, FilteredSmithPredictor, SmithPredictor

REGISTRY: dict[str, Callable[..., Any]] = {
    "lqr": LQR,
}


def make(name: str, **options: Any):
    """A controller by registry name, with options passed to its constructor."""
    try:
        factory = REGISTRY[name]
    except KeyError:
        raise ValueError(f"unknown controller {name!r}; available: {', '.join(REGISTRY)}") from None
    return factory(**options)


__all__ = ["LQR", "REGISTRY", "make", "dlqr_gain", "PREDICTORS", "ExactPredictor",
           "SmithPredictor", "FilteredSmithPredictor"]
