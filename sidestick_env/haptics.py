"""The inceptor's local loop: the feel law rendered beside the flight computer's slow path.

A real active inceptor renders its feel in a local loop (little latency) and takes the flight
computer's commands (a back-drive position, law changes) over a slower path (DESIGN §7). Each
control period T_s the :class:`Renderer` of a :class:`LocalLoop` computes, from the measured
angle and rate, ``T = -F(theta - theta_c, omega - omega_c)`` per axis (the feel law
:class:`~.base.feel.FeelLaw`), centred on the back-drive command theta_c (the scenario's
reference after the t_d path, when ``backdrive``; else 0), and sends it to the actuators after
``latency`` (whole control periods); the policy's torque through the t_d path adds to it.

Passivity observer (per axis, on what the loop knows: the torque it sent and the measured
rate relative to the command, and the law's stored energy U):
``E(n) = T sum_{k<n} tau(k) (w(k) + w(k+1)) / 2 + U(x_n) - U(x_0)``, the energy the rendering
generated beyond the ideal law (an ideal rendering gives E = -(its virtual damping's loss)
<= 0). The mechanism's own damping b is not counted, so E > 0 may still be absorbed by it:
the device as a whole is judged offline with b (:mod:`~.experiments.feel`). With
``passivity_controller`` (Ryu and Hannaford's time-domain passivity controller) the loop adds
the damping ``alpha = E+ / (T w^2)`` (capped) while E+ > 0, which dissipates the excess;
E+ is the observer that keeps no credit (``E+(n) = max(0, E+(n-1) + dE(n))``): energy the
law's damping dissipated earlier does not license the rendering to generate it later (with
credit, a limit cycle runs for seconds before the plain observer turns positive).

Override: with back-drive, the autopilot is overridden on an axis when the pilot's torque
(the grip force sensor, last period) exceeds ``override.threshold`` for ``override.persistence``;
the command then drops to the centre for the rest of the episode. The back-drive command is
rate limited (``backdrive_rate``) before it moves the feel's centre.

May import: base.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .base.feel import FeelLaw
from .base.params import check_range, describe, figure, whole_ratio
from .base.units import AXES


@dataclass(frozen=True)
class Override:
    """When the pilot's force disengages the autopilot (as active inceptors do)."""

    threshold: float = figure(1.5, "N m", "assumed",
                              "pilot torque beyond which the back-drive is overridden "
                              "(9.4 N at the 0.16 m grip)")
    persistence: float = figure(0.2, "s", "assumed", "how long it must be exceeded")

    def __post_init__(self) -> None:
        check_range("override.threshold", self.threshold, 0.0, 20.0, "N m")
        check_range("override.persistence", self.persistence, 0.0, 10.0, "s")


@dataclass(frozen=True)
class LocalLoop:
    """The local loop of the inceptor: which law, with what latency, what else."""

    feel: FeelLaw = field(default_factory=FeelLaw)
    latency: float = figure(1e-3, "s", "assumed",
                            "from the sensor sample to the torque reaching the actuators")
    backdrive: bool = False            # centre the feel on the flight computer's command
    backdrive_rate: float = figure(0.35, "rad/s", "assumed",
                                   "rate limit of the back-drive command (20 deg/s)")
    passivity_controller: bool = False
    max_damping: float = figure(1.0, "N m s/rad", "assumed",
                                "cap of the passivity controller's added damping")
    override: Override = field(default_factory=Override)

    def __post_init__(self) -> None:
        check_range("local_loop.latency", self.latency, 0.0, 1.0, "s")
        check_range("local_loop.max_damping", self.max_damping, 0.0, 100.0, "N m s/rad")
        check_range("local_loop.backdrive_rate", self.backdrive_rate, 1e-3, 100.0, "rad/s")
        if not isinstance(self.feel, FeelLaw):
            raise ValueError("local_loop.feel must be a FeelLaw")

    def rows(self) -> list[dict]:
        """Every figure of the loop, its switches, the override and the law."""
        own = [r for r in describe(self, "local_loop.")
               if r["unit"] or isinstance(r["value"], bool)]
        return own + describe(self.override, "override.") + self.feel.rows()


class Renderer:
    """The running local loop of one episode (Python floats: it runs every period)."""

    def __init__(self, spec: LocalLoop, dt: float):
        self.spec = spec
        self.dt = dt
        self.n = whole_ratio("local_loop.latency", spec.latency, "control_period", dt)
        self.persist = max(1, round(spec.override.persistence / dt))   # periods
        self.laws = [spec.feel.axes.get(a) for a in AXES]
        self.reset()

    def reset(self) -> None:
        self.line = [(0.0, 0.0)] * self.n
        self.head = 0
        self.energy = [0.0, 0.0]        # E(n) per axis, without the stored energy
        self.excess = [0.0, 0.0]        # E+(n) per axis, J
        self.stored = [0.0, 0.0]        # U(x) of the last period
        self.observed = (0.0, 0.0)      # E(n) per axis, J
        self.x0: list[float | None] = [None, None]
        self.last_rate = [0.0, 0.0]
        self.applied = (0.0, 0.0)       # what reaches the actuators this period
        self.timer = [0, 0]            # periods the pilot's torque has exceeded the threshold
        self.overridden = (False, False)
        self.command = (0.0, 0.0)

    def step(self, angle, rate, command, pilot_torque) -> tuple[float, float]:
        """The local torques (N m per axis) reaching the actuators this period, from the
        measured angle and rate now, the command (theta_c, omega_c) per axis (rad, rad/s)
        and the pilot torque measured over the last period."""
        spec, dt = self.spec, self.dt
        demand = [0.0, 0.0]
        cmd = [0.0, 0.0]
        observed = [0.0, 0.0]
        prev = self.applied
        for i, law in enumerate(self.laws):
            if law is None:
                continue
            if spec.backdrive and not self.overridden[i]:
                over = abs(pilot_torque[i]) > spec.override.threshold
                self.timer[i] = self.timer[i] + 1 if over else 0
                if over and self.timer[i] >= self.persist:
                    self.overridden = tuple(o or a == i for a, o in enumerate(self.overridden))
            if spec.backdrive and not self.overridden[i]:
                # the command, rate limited: the stick is moved, not kicked
                step = spec.backdrive_rate * dt
                c = min(max(command[2 * i], self.command[i] - step), self.command[i] + step)
                wc = (c - self.command[i]) / dt
            else:
                c = wc = 0.0
            cmd[i] = c
            x, w = angle[i] - c, rate[i] - wc
            feel, u_x = law.evaluate(x, w)
            if self.x0[i] is None:
                self.x0[i] = self.stored[i] = u_x
            # the observer: the torque applied last period against the rate over it
            work = dt * prev[i] * (self.last_rate[i] + w) / 2
            self.energy[i] += work
            excess = self.excess[i] + work + u_x - self.stored[i]
            self.excess[i] = excess if excess > 0.0 else 0.0
            self.stored[i] = u_x
            self.last_rate[i] = w
            e = self.energy[i] + u_x - self.x0[i]
            tau = -feel
            if spec.passivity_controller and excess > 0.0 and w != 0.0:
                alpha = min(excess / (dt * w * w), spec.max_damping)
                tau -= alpha * w
                self.excess[i] = max(0.0, excess - alpha * w * w * dt)
            demand[i] = tau
            observed[i] = e
        self.command = (cmd[0], cmd[1])
        self.observed = (observed[0], observed[1])
        if self.n:
            h = self.head
            out = self.line[h]
            self.line[h] = (demand[0], demand[1])
            self.head = h + 1 if h + 1 < self.n else 0
        else:
            out = (demand[0], demand[1])
        self.applied = out
        return out
