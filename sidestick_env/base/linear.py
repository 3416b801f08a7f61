"""The nominal linear model a controller designs against (paper eq. 14-18).

``J theta'' + B theta' = u(t - t_d) - T_load``, state x = (theta, omega):
``A = [[0, 1], [0, -B/J]]``, ``B_u = [[0], [1/J]]``, ``C = [1, 0]``; zero-order hold at T_s gives
``x(k+1) = G x(k) + H u(k - d)`` with ``G = e^{A T_s}``, ``H = int_0^{T_s} e^{A tau} d tau B_u`` and
``d = t_d / T_s``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
import scipy.linalg

from .params import check_fields, whole_ratio

if TYPE_CHECKING:
    import control


def zoh(a: np.ndarray, b: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold discretisation of x' = a x + b u: (e^{a dt}, int_0^dt e^{a t} dt b)."""
    n, m = a.shape[0], b.shape[1]
    aug = np.zeros((n + m, n + m))
    aug[:n, :n] = a
    aug[:n, n:] = b
    e = scipy.linalg.expm(aug * dt)
    return e[:n, :n], e[:n, n:]


class DiscreteModel(NamedTuple):
    """ZOH discretisation: x(k+1) = G x(k) + H u(k - d), y = C x."""

    G: np.ndarray
    H: np.ndarray
    C: np.ndarray
    d: int
    dt: float


@dataclass(frozen=True)
class PlantModel:
    """Nominal model of one axis, SI units (what a controller is reset with)."""

    J: float              # inertia about the axis, kg m^2
    B: float              # viscous damping, N m s/rad
    delay: float          # t_d, s
    dt: float             # control period T_s, s
    torque_limit: float   # |u| limit of the axis, N m
    axis: str = "pitch"

    def __post_init__(self) -> None:
        check_fields(self, {"J": (1e-6, 10.0, "kg m^2"), "B": (0.0, 100.0, "N m s/rad"),
                            "delay": (0.0, 1.0, "s"), "dt": (1e-6, 0.1, "s"),
                            "torque_limit": (1e-6, 1e3, "N m")})
        whole_ratio("delay", self.delay, "dt", self.dt)

    @property
    def d(self) -> int:
        """Delay in control periods."""
        return whole_ratio("delay", self.delay, "dt", self.dt)

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(A, B_u, C) of the continuous model, eq. 16."""
        a = np.array([[0.0, 1.0], [0.0, -self.B / self.J]])
        b = np.array([[0.0], [1.0 / self.J]])
        c = np.array([[1.0, 0.0]])
        return a, b, c

    def continuous(self) -> "control.StateSpace":
        """The delay-free continuous state space (the delay is e^{-t_d s} on the input)."""
        import control   # ~1.5 s to import: only when asked for

        a, b, c = self.matrices()
        return control.ss(a, b, c, [[0.0]])

    @functools.lru_cache(maxsize=256)
    def discrete(self) -> DiscreteModel:
        """ZOH discretisation (G, H) at T_s and the delay in samples, eq. 17-18 (computed once
        per model: the arrays are read-only)."""
        a, b, c = self.matrices()
        g, h = zoh(a, b, self.dt)
        for m in (g, h, c):
            m.setflags(write=False)
        return DiscreteModel(G=g, H=h, C=c, d=self.d, dt=self.dt)
