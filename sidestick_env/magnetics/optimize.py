"""Design optimisation of the actuator, paper eq. (6)-(10), with scipy.

Problem (eq. 6): ``min f(x)`` subject to ``g_i(x) <= 0`` and ``h_j(x) = 0``, with the weighted,
normalised objective of eq. (7)-(8)

    f(x) = gamma_1 f_1(x) / ||f_1|| + gamma_2 f_2(x) / ||f_2||,   gamma_1 + gamma_2 = 1,

``f_1 = -T_m`` (eq. 9, the torque at rated current) and ``f_2 = -eta`` (eq. 10, the efficiency at
the operating point's speed; the paper writes ``f_2 = eta``, but a minimised efficiency is
meant to be maximised). ``||f_i||`` is ``|f_i|`` of the base design (the reference), so both
terms are about 1.

Variables x (continuous, scaled to [0, 1] inside): winding radius, winding thickness, magnet
thickness, active length, wire cross-section (:data:`VARIABLES`). The pole pitch and the number
of poles are discrete: each candidate (p, poles) satisfying eq. (2) exactly,
``alpha_s = alpha_r + 2 travel``, is searched in turn. Constraints: the box of eq. (3) with
``alpha_s = 2 arcsin(L_box / (2 r_f))`` as an equality (the stator arc spans the box length; set
``fill_box_length=False`` to keep only ``<=``), ``r_f <= H_box``, the depth, the fill factor, the
inner bore, the torque specification (3.2 N m at rated current), the 5-minute thermal check
(140 degC winding, 165 degC magnets), and an optional mass limit; each is imposed with a relative
margin of 1e-4 (:data:`MARGIN`) so that the result passes
:meth:`~.design.ActuatorDesign.violations` and the limits of :mod:`.performance`.

Search (DESIGN §3): SLSQP from Sobol multi-starts on the fast closed form of
:mod:`.closed_form`; the best candidates are then confirmed with the 3D model of :mod:`.field3d`,
and where the 3D torque breaks a constraint the local search is rerun with the closed form's Kt
scaled by the 3D/closed-form ratio (output space mapping) until the 3D model agrees.
"""

from __future__ import annotations

import dataclasses
import math
import time
import warnings
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy.optimize import minimize
from scipy.stats import qmc

from .design import DEG, ActuatorDesign
from .performance import OperatingPoint, Performance, closed_form_kt, evaluate
from .torque_map import TorqueMap

# name, lower bound, upper bound (SI: m, m^2)
VARIABLES = (
    ("winding_radius", 0.040, 0.150),
    ("winding_thickness", 0.002, 0.020),
    ("magnet_thickness", 0.001, 0.020),
    ("active_length", 0.010, 0.058),
    ("wire_area", 0.05e-6, 2.0e-6),
)
MARGIN = 1e-4  # relative margin kept on every constraint (SLSQP ends within ~1e-5 of them)
CHORD_KEY = "box: stator chord 2 r_f sin(alpha_s/2) <= L_box (eq. 3)"

# the paper's Table 2, as printed
TABLE2 = {"torque": 3.17, "mass": 0.95, "torque_per_mass": 3.65}


@dataclass(frozen=True)
class Settings:
    """What the optimisation searches and how hard (the defaults are ``sidestick design
    optimize``'s)."""

    weights: tuple[float, float] = (0.5, 0.5)  # gamma_1 (torque), gamma_2 (efficiency), eq. 8
    starts: int = 8                  # Sobol starts per pole candidate
    seed: int = 0                    # Sobol scrambling
    maxiter: int = 100               # SLSQP iterations per start
    pole_pairs: tuple[int, ...] = (12, 24, 36, 48)  # p of the virtual machine to try
    max_rotor_arc: float = 60 * DEG  # rad, largest alpha_r tried
    fill_box_length: bool = True     # eq. 3 as an equality: the stator arc spans L_box
    max_mass: float | None = None    # kg, optional limit on the active mass
    confirm: int = 3                 # best candidates confirmed with the 3D model (0: none)
    op: OperatingPoint = field(default_factory=OperatingPoint)

    def __post_init__(self) -> None:
        w = tuple(float(x) for x in self.weights)
        if len(w) != 2 or any(not math.isfinite(x) or x < 0 for x in w):
            raise ValueError(f"weights = {self.weights!r}: two non-negative numbers "
                             f"(gamma_1 torque, gamma_2 efficiency) are needed")
        if abs(sum(w) - 1.0) > 1e-9:
            raise ValueError(f"weights = {self.weights!r}: they must sum to 1 (paper eq. 8), "
                             f"they sum to {sum(w):g}")
        object.__setattr__(self, "weights", w)
        for name in ("starts", "maxiter"):
            v = getattr(self, name)
            if not isinstance(v, int) or v < 1:
                raise ValueError(f"{name} = {v!r} must be a whole number >= 1")
        if self.max_mass is not None and not (math.isfinite(self.max_mass)
                                              and self.max_mass > 0):
            raise ValueError(f"max_mass = {self.max_mass!r} kg must be > 0")


@dataclass
class Candidate:
    """The best start of one (p, poles) candidate."""

    pole_pairs: int
    poles: int
    objective: float = math.inf
    x: np.ndarray | None = None
    feasible_starts: int = 0
    design: ActuatorDesign | None = None
    performance: Performance | None = None

    @property
    def label(self) -> str:
        arc = self.poles * 180 / self.pole_pairs
        return f"p={self.pole_pairs}, {self.poles} poles ({arc:g} deg)"


@dataclass
class Result:
    """The optimum and how it was found."""

    design: ActuatorDesign
    closed_form: Performance           # of the optimum
    model3d: Performance | None        # of the optimum, from its 3D map (None: not confirmed)
    torque_map: TorqueMap              # 3D if confirmed, closed form otherwise
    objective: float                   # eq. 7 under the model that confirmed it
    kt_correction: float               # 3D / closed-form Kt applied in the last local search
    settings: Settings
    candidates: list[Candidate]
    evaluations: int
    seconds: float
    norms: tuple[float, float]         # ||f_1|| (N m), ||f_2||


class _Problem:
    """Objective and constraints of one (p, poles) candidate on the scaled variables."""

    def __init__(self, base: ActuatorDesign, p: int, poles: int, settings: Settings,
                 norms: tuple[float, float], kt_scale: float = 1.0):
        self.base = base.replace_unchecked(pole_pitch=math.pi / p, poles=poles)
        self.s = settings
        self.norms = norms
        self.kt_scale = kt_scale
        self.lo = np.array([v[1] for v in VARIABLES])
        self.span = np.array([v[2] - v[1] for v in VARIABLES])
        self.evaluations = 0
        self._cache: dict[bytes, tuple[float, np.ndarray, np.ndarray]] = {}

    def design(self, u: np.ndarray) -> ActuatorDesign:
        x = self.lo + self.span * np.clip(u, 0.0, 1.0)
        return self.base.replace_unchecked(**{v[0]: float(xi) for v, xi in zip(VARIABLES, x)})

    def performance(self, design: ActuatorDesign, kt: float | None = None, ripple: float = 0.0,
                    model: str = "closed form") -> Performance:
        kt = closed_form_kt(design) * self.kt_scale if kt is None else kt
        return evaluate(design, kt, ripple, model, self.s.op)

    def objective_of(self, perf: Performance) -> float:
        g1, g2 = self.s.weights
        return -g1 * perf.torque / self.norms[0] - g2 * perf.efficiency / self.norms[1]

    def constraints_of(self, design: ActuatorDesign, perf: Performance
                       ) -> tuple[np.ndarray, np.ndarray]:
        ineq = [lim.margin - MARGIN for k, lim in perf.limits.items()
                if not (self.s.fill_box_length and k == CHORD_KEY)]
        if self.s.max_mass is not None:
            ineq.append((self.s.max_mass - design.mass) / self.s.max_mass - MARGIN)
        eq = ([(design.box_length - design.chord) / design.box_length - MARGIN]
              if self.s.fill_box_length else [])
        return np.array(ineq), np.array(eq)

    def _eval(self, u: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        key = u.tobytes()
        hit = self._cache.get(key)
        if hit is None:
            self.evaluations += 1
            d = self.design(u)
            perf = self.performance(d)
            hit = (self.objective_of(perf), *self.constraints_of(d, perf))
            if len(self._cache) > 64:
                self._cache.clear()
            self._cache[key] = hit
        return hit

    def solve(self, u0: np.ndarray) -> tuple[np.ndarray, float, bool]:
        """SLSQP from u0, polished once more from where it stopped if that is infeasible."""
        cons = [{"type": "ineq", "fun": lambda u: self._eval(u)[1]}]
        if self.s.fill_box_length:
            cons.append({"type": "eq", "fun": lambda u: self._eval(u)[2]})
        u = u0
        for _ in range(2):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                res = minimize(lambda u: self._eval(u)[0], u, method="SLSQP",
                               bounds=[(0.0, 1.0)] * len(VARIABLES), constraints=cons,
                               options={"maxiter": self.s.maxiter, "ftol": 1e-10})
            u = np.clip(res.x, 0.0, 1.0)
            if self.feasible(u):
                return u, float(self._eval(u)[0]), True
        return u, float(self._eval(u)[0]), False

    def feasible(self, u: np.ndarray) -> bool:
        """Within half the margin of every imposed constraint (so strictly inside the real
        ones), which the design's own check and the limits confirm."""
        f, ineq, eq = self._eval(u)
        d = self.design(u)
        return (math.isfinite(f) and bool(np.all(ineq >= -0.5 * MARGIN))
                and bool(np.all(np.abs(eq) <= 0.5 * MARGIN))
                and not d.violations() and self.performance(d).ok)


def pole_candidates(base: ActuatorDesign, settings: Settings) -> list[tuple[int, int]]:
    """(p, poles) pairs for which eq. (2) holds exactly (alpha_s = alpha_r + 2 travel) and the
    box can hold the stator arc, with alpha_r <= max_rotor_arc."""
    out = []
    for p in settings.pole_pairs:
        for poles in range(2, 4 * p, 2):
            d = base.replace_unchecked(pole_pitch=math.pi / p, poles=poles)
            if d.rotor_arc > settings.max_rotor_arc + 1e-12:
                break
            if abs(d.stator_arc - d.rotor_arc - 2 * d.travel) > 1e-9 or d.stator_arc >= math.pi:
                continue
            r_f = d.box_length / (2 * math.sin(d.stator_arc / 2))
            if settings.fill_box_length and r_f > d.box_height:
                continue
            out.append((p, poles))
    if not out:
        raise ValueError("no (pole pairs, poles) candidate satisfies alpha_s = alpha_r + 2 travel "
                         "(eq. 2) within the box: widen pole_pairs or max_rotor_arc")
    return out


def norms_of(base: ActuatorDesign, op: OperatingPoint) -> tuple[float, float]:
    """||f_1|| (N m) and ||f_2||: the base design's closed-form torque and efficiency."""
    perf = evaluate(base, closed_form_kt(base), op=op)
    return perf.torque, perf.efficiency


def _sobol(n: int, seed: int) -> np.ndarray:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # n not a power of 2: still well spread
        return qmc.Sobol(len(VARIABLES), scramble=True, seed=seed).random(n)


def optimize(settings: Settings = Settings(), base: ActuatorDesign | None = None,
             progress: Callable[[str, bool], None] | None = None) -> Result:
    """Run the optimisation; ``base`` gives every figure that is not a variable (default: the
    reference design); ``progress(line, milestone)`` receives the status after every start
    (``milestone`` True at the end of a candidate, for each 3D check and at the end)."""
    from . import field3d

    t0 = time.perf_counter()
    base = base or ActuatorDesign()
    say = progress or (lambda msg, milestone=False: None)
    norms = norms_of(base, settings.op)
    pairs = pole_candidates(base, settings)
    starts = _sobol(settings.starts, settings.seed)
    candidates, problems, evals = [], {}, 0
    for ci, (p, poles) in enumerate(pairs):
        prob = _Problem(base, p, poles, settings, norms)
        problems[(p, poles)] = prob
        cand = Candidate(p, poles)
        for si, u0 in enumerate(starts):
            u, f, ok = prob.solve(u0)
            if ok:
                cand.feasible_starts += 1
                if f < cand.objective:
                    cand.objective, cand.x = f, u
            best = min((c.objective for c in candidates + [cand]), default=math.inf)
            say(f"candidate {ci + 1}/{len(pairs)} ({cand.label}), start {si + 1}/{len(starts)}: "
                f"best f = {best:.4f}, {evals + prob.evaluations} evaluations, "
                f"{time.perf_counter() - t0:.1f} s", si + 1 == len(starts))
        evals += prob.evaluations
        if cand.x is not None:
            cand.design = prob.design(cand.x).checked()
            cand.performance = prob.performance(cand.design)
        candidates.append(cand)
    ranked = sorted((c for c in candidates if c.x is not None), key=lambda c: c.objective)
    if not ranked:
        raise ValueError("no feasible design found: loosen the limits or add starts")

    confirmed: list[tuple[float, Candidate, ActuatorDesign, Performance, TorqueMap, float]] = []
    for cand in ranked[:settings.confirm]:
        prob = problems[(cand.pole_pairs, cand.poles)]
        u, scale = cand.x, 1.0
        for attempt in range(4):
            design = prob.design(u).checked()
            say(f"3D check of {cand.label} (attempt {attempt + 1}), "
                f"{time.perf_counter() - t0:.1f} s", True)
            tmap = field3d.torque_map(design)
            perf3 = prob.performance(design, tmap.kt_nominal, tmap.ripple, tmap.method)
            if perf3.ok and (settings.max_mass is None or design.mass <= settings.max_mass):
                confirmed.append((prob.objective_of(perf3), cand, design, perf3, tmap, scale))
                break
            scale = tmap.kt_nominal / closed_form_kt(design)
            prob = _Problem(base, cand.pole_pairs, cand.poles, settings, norms, kt_scale=scale)
            u, _, ok = prob.solve(u)
            evals += prob.evaluations
            if not ok:
                break
    if settings.confirm and not confirmed:
        raise ValueError("the 3D model confirms none of the closed-form optima: add starts or "
                         "candidates")
    if confirmed:
        f, cand, design, perf3, tmap, scale = min(confirmed, key=lambda c: c[0])
        perf_cf = evaluate(design, closed_form_kt(design), 0.0, "closed form", settings.op)
    else:
        cand = ranked[0]
        design, perf_cf, perf3, scale, f = cand.design, cand.performance, None, 1.0, cand.objective
        tmap = TorqueMap.closed_form(design)
    say(f"done: {cand.label}, f = {f:.4f}, {time.perf_counter() - t0:.1f} s", True)
    return Result(design=design, closed_form=perf_cf, model3d=perf3, torque_map=tmap,
                  objective=f, kt_correction=scale, settings=settings, candidates=candidates,
                  evaluations=evals, seconds=time.perf_counter() - t0, norms=norms)


def sweep(weights: list[float], settings: Settings = Settings(), base: ActuatorDesign | None = None,
          progress: Callable[[str, bool], None] | None = None) -> list[Result]:
    """Optima for gamma_1 in ``weights`` (gamma_2 = 1 - gamma_1), closed form only (no 3D
    confirmation), for the torque/efficiency trade-off."""
    out = []
    for k, g in enumerate(weights):
        def say(msg: str, milestone: bool = False, k: int = k, g: float = g) -> None:
            if progress is not None:
                progress(f"sweep {k + 1}/{len(weights)} (gamma_1 = {g:g}): {msg}", milestone)

        point = dataclasses.replace(settings, weights=(g, 1.0 - g), confirm=0)
        out.append(optimize(point, base, say))
    return out


def summary(result: Result) -> str:
    """The optimum next to the paper's Table 2, the candidates, and the figures assumed."""
    from ..base.tables import table
    from .performance import report

    d = result.design
    cols = {"closed form": result.closed_form}
    if result.model3d is not None:
        cols["3D"] = result.model3d
    ps = list(cols.values())
    t2 = TABLE2
    lines = [
        f"optimum: p = {d.pole_pairs}, {d.poles} poles, alpha_r = {d.rotor_arc / DEG:g} deg, "
        f"alpha_s = {d.stator_arc / DEG:g} deg; r_w = {d.winding_radius * 1e3:.2f} mm, "
        f"winding {d.winding_thickness * 1e3:.2f} mm, magnets {d.magnet_thickness * 1e3:.2f} mm, "
        f"L = {d.active_length * 1e3:.2f} mm, wire {d.wire_area * 1e6:.4f} mm^2, "
        f"r_f = {d.outer_radius * 1e3:.2f} mm",
        f"objective eq. 7 = {result.objective:.4f} with gamma = {result.settings.weights}, "
        f"||f_1|| = {result.norms[0]:.4f} N m, ||f_2|| = {result.norms[1]:.4f} (reference "
        f"design, closed form); 3D/closed-form Kt correction in the last local search "
        f"{result.kt_correction:.4f}",
        "variables (bounds): " + ", ".join(f"{n} [{lo:g}, {hi:g}]" for n, lo, hi in VARIABLES)
        + f" (SI); every constraint imposed with a relative margin of {MARGIN:g}",
        f"fixed, from the base design: rated current density {d.rated_current_density / 1e6:g} "
        f"A/mm^2 peak (assumed), max fill factor {d.max_fill_factor:g} (assumed), gaps "
        f"{d.gap * 1e3:g} mm, yokes {d.yoke_thickness * 1e3:g} mm, {d.turns_per_phase} turns per "
        f"phase, {d.segments_per_pole} segments per pole, remanence {d.materials.remanence:g} T",
        "",
        table(["figure", "unit", "paper Table 2", *(f"this optimum, {k}" for k in cols)],
              [["torque", "N m", f"{t2['torque']:.2f}", *(f"{p.torque:.3f}" for p in ps)],
               ["mass", "kg", f"{t2['mass']:.2f}", *(f"{p.mass:.3f}" for p in ps)],
               ["torque per mass", "N m/kg",
                f"{t2['torque_per_mass']:.2f} as printed ({t2['torque'] / t2['mass']:.2f} = "
                f"3.17/0.95: the table is inconsistent)",
                *(f"{p.torque_per_mass:.3f}" for p in ps)]]),
        "",
        report(cols, result.settings.op),
        "",
        table(["candidate", "feasible starts", "best f (closed form)", "torque N m", "eta",
               "mass kg"],
              [[c.label, f"{c.feasible_starts}/{result.settings.starts}",
                f"{c.objective:.4f}" if c.x is not None else "-",
                f"{c.performance.torque:.3f}" if c.performance else "-",
                f"{c.performance.efficiency:.4f}" if c.performance else "-",
                f"{c.design.mass:.3f}" if c.design else "-"] for c in result.candidates]),
        "",
        f"{result.evaluations} closed-form evaluations in {result.seconds:.1f} s "
        f"(SLSQP from {result.settings.starts} Sobol starts per candidate, seed "
        f"{result.settings.seed}; the optimum confirmed with "
        f"{'the 3D model' if result.model3d is not None else 'the closed form only'})",
    ]
    if result.settings.max_mass is not None:
        lines.append(f"mass limit {result.settings.max_mass:g} kg")
    return "\n".join(lines)
