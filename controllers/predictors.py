"""Delay-ahead predictors: the state d = t_d / T_s samples ahead, from measurements and the
inputs already sent (DESIGN §5). All run on Python floats, O(1) per step.

* ``exact``: ``x(k+d) = G^d x(k) + sum_{j=1}^{d} G^{j-1} H u(k-j)``, from the measured state;
  the sum is kept recursively, ``z(k+1) = G z(k) + H u(k) - G^d H u(k-d)``.
* ``smith``: the paper's eq. 19-20: a delay-free model x* driven by u, corrected by the measured
  angle minus the delayed model angle; the rate is the model's.
* ``filtered_smith``: the Smith predictor whose correction ``y - x1*(k-d)`` passes through
  ``F(s) = (1 + beta s) / (1 + T_f s)^2``, ``beta = 2 T_f + t_d`` (Normey-Rico and Camacho; plus
  T_s / 2 for the zero-order hold of its discretisation), so
  that a constant load torque on the integrating plant leaves no steady offset; the rate is
  corrected by the filtered derivative of the same error.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from sidestick_env.base.linear import PlantModel, zoh


class _Ring:
    """Fixed-length delay line of floats (length 0 passes straight through)."""

    def __init__(self, n: int, fill: float = 0.0):
        self.buf = [fill] * n
        self.n = n
        self.head = 0

    def shift(self, value: float) -> float:
        """Store value, return the one stored n shifts ago."""
        if self.n == 0:
            return value
        h = self.head
        old = self.buf[h]
        self.buf[h] = value
        self.head = h + 1 if h + 1 < self.n else 0
        return old

    def oldest(self, default: float) -> float:
        return self.buf[self.head] if self.n else default


@functools.lru_cache(maxsize=256)
def _exact_constants(model: PlantModel) -> tuple[tuple[float, ...], ...]:
    """G, H, G^d, G^d H and sum_{j<d} G^j H of the model, as flat tuples (once per model)."""
    dm = model.discrete()
    gd = np.linalg.matrix_power(dm.G, dm.d)
    zsum = sum((np.linalg.matrix_power(dm.G, j) @ dm.H for j in range(dm.d)), np.zeros((2, 1)))
    return tuple(tuple(m.ravel().tolist()) for m in (dm.G, dm.H, gd, gd @ dm.H, zsum))


class ExactPredictor:
    name = "exact"

    def __init__(self, model: PlantModel):
        self.g, self.h, self.gd, self.gdh, self._zsum = _exact_constants(model)
        self.u = _Ring(model.d)
        self.z0 = self.z1 = 0.0

    def predict(self, theta: float, omega: float) -> tuple[float, float]:
        g = self.gd
        return (g[0] * theta + g[1] * omega + self.z0, g[2] * theta + g[3] * omega + self.z1)

    def bias_at_rest(self, w: float) -> tuple[float, float]:
        """x_hat(k+d) - x(k) with the plant at rest holding a constant load w (input u = w):
        the model's response to w over the delay, sum_j G^{j-1} H w."""
        return self._zsum[0] * w, self._zsum[1] * w

    def push(self, u: float) -> None:
        old = self.u.shift(u)
        g, h, b = self.g, self.h, self.gdh
        z0, z1 = self.z0, self.z1
        self.z0 = g[0] * z0 + g[1] * z1 + h[0] * u - b[0] * old
        self.z1 = g[2] * z0 + g[3] * z1 + h[1] * u - b[1] * old


class SmithPredictor:
    name = "smith"

    def __init__(self, model: PlantModel):
        dm = model.discrete()
        self.g = dm.G.ravel().tolist()
        self.h = dm.H.ravel().tolist()
        self.d, self.dt, self.B = dm.d, dm.dt, model.B
        self.s = None  # delay-free model state x*, set from the first measurement

    def bias_at_rest(self, w: float) -> tuple[float, float]:
        """At rest under a constant load w the delay-free model runs at w/B, so the prediction
        leads the measured angle by t_d w/B and its rate is w/B (eq. 19-20)."""
        return self.d * self.dt * w / self.B, w / self.B

    def _start(self, theta: float, omega: float) -> None:
        self.s = [theta, omega]
        self.hist = _Ring(self.d, theta)

    def correction(self, theta: float) -> float:
        """Measured angle minus the delayed model's angle."""
        return theta - self.hist.oldest(self.s[0])

    def predict(self, theta: float, omega: float) -> tuple[float, float]:
        if self.s is None:
            self._start(theta, omega)
        return self.s[0] + self.correction(theta), self.s[1]

    def push(self, u: float) -> None:
        s0, s1 = self.s
        self.hist.shift(s0)
        g, h = self.g, self.h
        self.s = [g[0] * s0 + g[1] * s1 + h[0] * u, g[2] * s0 + g[3] * s1 + h[1] * u]


class FilteredSmithPredictor(SmithPredictor):
    name = "filtered_smith"

    def __init__(self, model: PlantModel, filter_time: float | None = None):
        super().__init__(model)
        # T_f: default t_d / 2, a common choice that keeps the filter inside the delay's bandwidth
        tf = model.delay / 2 if filter_time is None else filter_time
        if not (tf > 0 and math.isfinite(tf)):
            raise ValueError(f"filter_time = {tf!r} s must be > 0")
        self.filter_time = tf
        # beta = 2 T_f + t_d gives F a DC lead of t_d; the zero-order hold below lags by half a
        # period, which beta makes up too, so the lead is exactly d samples in discrete time
        beta = 2 * tf + model.delay + model.dt / 2
        # F(s) = (1 + beta s)/(1 + tf s)^2 as a state space, exact ZOH discretisation
        fa, fb = zoh(np.array([[0.0, 1.0], [-1.0 / tf ** 2, -2.0 / tf]]),
                     np.array([[0.0], [1.0 / tf ** 2]]), model.dt)
        self.fa = fa.ravel().tolist()
        self.fb = fb.ravel().tolist()
        self.beta = beta
        self.f = [0.0, 0.0]  # filter state (output, its derivative) of 1/(1 + tf s)^2

    def bias_at_rest(self, w: float) -> tuple[float, float]:
        """The filter's unit DC gain and its lead beta = 2 T_f + t_d cancel both biases."""
        return 0.0, 0.0

    def predict(self, theta: float, omega: float) -> tuple[float, float]:
        if self.s is None:
            self._start(theta, omega)
        self._e = self.correction(theta)
        f0, f1 = self.f
        # F = (1 + beta s) * 1/(1 + tf s)^2: output f0 + beta f1; rate correction f1
        return self.s[0] + f0 + self.beta * f1, self.s[1] + f1

    def push(self, u: float) -> None:
        super().push(u)
        f0, f1 = self.f
        a, b, e = self.fa, self.fb, self._e
        self.f = [a[0] * f0 + a[1] * f1 + b[0] * e, a[2] * f0 + a[3] * f1 + b[1] * e]


PREDICTORS = {p.name: p for p in (ExactPredictor, SmithPredictor, FilteredSmithPredictor)}


def make_predictor(name: str, model: PlantModel):
    try:
        cls = PREDICTORS[name]
    except KeyError:
        raise ValueError(f"unknown predictor {name!r}; available: {', '.join(PREDICTORS)}") from None
    return cls(model)
