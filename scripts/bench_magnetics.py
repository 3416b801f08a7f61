"""Benchmark: the magnetics' speed goals (issues 4 and 14), each against its goal.

* a 3D torque map of the reference design (``field3d.torque_map``), median of repeats: < 5 s;
* the 2D FEM correction of the map (``fem.correction``: two solves, air and iron), default mesh
  and the coarse one the optimiser and the tests use, median of repeats: < 5 s;
* one closed-form evaluation (``closed_form.torque`` at one angle and current), median of
  blocks: < 100 us; also the optimiser's inner evaluation (closed-form Kt, thermal rating and
  every performance figure) and one 1 ms step of the thermal network, for reference;
* each objective's default optimisation (``sidestick design optimize --objective ...`` without
  writing files), once: < 60 s.

``--checks`` also prints the accuracy figures behind the models: Cuboid against CylinderSegment
and the closed form on a full ring, getFT against the Lorentz quadrature on a coil, the 3D phase
torque against a filament model, the 3D quadrature doubled, the end turns' share, the FEM at
mu_r = 1 against the closed form and its mesh convergence.

    python scripts/bench_magnetics.py [--repeats 3] [--checks] [--objectives paper min-mass ...]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from sidestick_env.base import assets
from sidestick_env.magnetics import ActuatorDesign, closed_form, fem, field3d, optimize, thermal


def median_seconds(fn, repeats: int, calls: int = 1) -> float:
    """Median over ``repeats`` blocks of the mean cost of one of ``calls`` calls, s."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        times.append((time.perf_counter() - t0) / calls)
    return statistics.median(times)


def line(what: str, seconds: float, goal: float, unit: str = "s") -> str:
    scale = {"s": 1.0, "us": 1e6}[unit]
    verdict = "meets" if seconds < goal else "MISSES"
    return (f"{what:<58} {seconds * scale:10.3f} {unit}   goal < {goal * scale:g} {unit}   "
            f"ratio {seconds / goal:.3f}  {verdict}")


def checks(d: ActuatorDesign) -> None:
    import magpylib as magpy

    print("\naccuracy checks")
    n = 512
    phi = np.arange(n) / n * 2 * np.pi
    r = d.winding_radius
    pts = np.stack([r * np.cos(phi), r * np.sin(phi), np.zeros(n)], axis=1)
    for arc in ("inner", "outer"):
        ring = field3d.halbach_magnets(d, arc, full_ring=True, length=4.0)
        t0 = time.perf_counter()
        b = field3d.radial_component(magpy.getB(ring, pts), pts)
        t_cub = time.perf_counter() - t0
        a_cub = -np.fft.rfft(b)[d.pole_pairs].imag * 2 / n
        # the same ring of exact CylinderSegments
        cyl = magpy.Collection()
        w = field3d.segment_width(d)
        r1, r2 = field3d.arc_radii(d, arc)
        br = closed_form.remanence(d)
        for c, (mr, mt) in zip(field3d.segment_centres(d, True),
                               field3d.polarisation(d, arc, field3d.segment_centres(d, True))):
            pol = br * np.array([mr * np.cos(c) - mt * np.sin(c), mr * np.sin(c) + mt * np.cos(c),
                                 0.0])
            cyl.add(magpy.magnet.CylinderSegment(
                dimension=(r1, r2, 4.0, np.degrees(c - w / 2), np.degrees(c + w / 2)),
                polarization=pol))
        t0 = time.perf_counter()
        b = field3d.radial_component(magpy.getB(cyl, pts), pts)
        t_cyl = time.perf_counter() - t0
        a_cyl = -np.fft.rfft(b)[d.pole_pairs].imag * 2 / n
        a_cf = closed_form.radial_field(d, np.array([r]), arc)[0]
        print(f"  full ring, {arc} arc, fundamental at r = {r * 1e3:g} mm: closed form "
              f"{a_cf:.5f} T, Cuboid {a_cub:.5f} T ({100 * (a_cub / a_cf - 1):+.3f} %), "
              f"CylinderSegment {a_cyl:.5f} T ({100 * (a_cyl / a_cf - 1):+.1e} %); "
              f"CylinderSegment/Cuboid time {t_cyl / t_cub:.0f}x")
    mags = field3d.halbach_magnets(d, theta=0.03)
    v = field3d.coil_vertices(d, band=12)
    coil = magpy.current.Polyline(vertices=v, current=1.0)
    _, t_ft = magpy.getFT(mags, coil, pivot=(0.0, 0.0, 0.0), meshing=4000)
    t_lz = field3d.polyline_torque(mags, v, 1.0, n_gauss=8)
    print(f"  coil torque: getFT {t_ft[2]:.6e} N m, Lorentz quadrature {t_lz[2]:.6e} N m, "
          f"difference {abs(t_ft[2] / t_lz[2] - 1):.1e}")
    theta = 0.05
    grid = field3d.phase_torques(d, np.array([theta]))[0]
    for k in range(3):
        fil = field3d.filament_phase_torque(d, k, theta)
        print(f"  phase {'ABC'[k]} at {np.degrees(theta):.2f} deg: 3D grid {grid[k]:.5f} N m/A, "
              f"filaments (3 x 4 per band) {fil:.5f} N m/A ({100 * (fil / grid[k] - 1):+.3f} %)")
    nq = field3d.torque_map(d, quad=field3d.Quadrature(end_windings=False))
    full = field3d.torque_map(d)
    t0 = time.perf_counter()
    fine = field3d.torque_map(d, quad=field3d.Quadrature().finer())
    t_fine = time.perf_counter() - t0
    print(f"  end turns as built: Kt {full.kt_nominal:.4f} N m/A with, {nq.kt_nominal:.4f} with "
          f"the straight parts only ({100 * (nq.kt_nominal / full.kt_nominal - 1):+.2f} %)")
    print(f"  3D quadrature doubled: Kt {fine.kt_nominal:.5f} vs {full.kt_nominal:.5f} N m/A "
          f"({fine.kt_nominal / full.kt_nominal - 1:+.1e}), ripple +-{100 * fine.ripple:.3f} vs "
          f"+-{100 * full.ripple:.3f} % ({t_fine:.1f} s)")
    r = np.array([d.winding_radii[0], d.winding_radius, d.winding_radii[1]])
    for k in (4, 8):
        dk = d.replace_unchecked(segments_per_pole=k)
        sec = fem.solve(dk, iron=False, magnet_mu_r=1.0, periodic=True)
        rel = sec.fundamental(r) / closed_form.radial_field(dk, r) - 1
        print(f"  FEM, full ring, mu_r = 1, no iron, {k} segments per pole: fundamental / closed "
              f"form - 1 = {', '.join(f'{x:+.1e}' for x in rel)} (inner edge, middle, outer edge)")
    theta = full.theta
    for name, st in (("coarse", fem.FemSettings.coarse()), ("default", fem.FemSettings()),
                     ("fine", fem.FemSettings(per_segment=12, radial_step=0.25e-3,
                                              air_elements=10, outer_growth=1.03))):
        corr = fem.correction(d, theta, st)
        f = corr.figures
        print(f"  FEM {name} mesh ({f['elements']} elements, {corr.seconds:.2f} s): Kt ratio "
              f"{f['kt_ratio']:.5f}, 2D ripple +-{100 * f['ripple_2d_air']:.3f} % (air) -> "
              f"+-{100 * f['ripple_2d_iron']:.3f} % (iron), yoke peak "
              f"{f['yoke_local_peak']:.3f} T (local), {f['yoke_flux_density']:.3f} T through the "
              f"thickness")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--checks", action="store_true", help="also print the accuracy checks")
    ap.add_argument("--objectives", nargs="*", default=list(optimize.OBJECTIVES),
                    choices=optimize.OBJECTIVES, help="optimisations to time (default: all)")
    args = ap.parse_args()
    d = ActuatorDesign.load(assets.REFERENCE_DESIGN)

    field3d.torque_map(d)  # warm up imports and caches
    t_map = median_seconds(lambda: field3d.torque_map(d), args.repeats)
    tm = field3d.torque_map(d)
    fem.correction(d, tm.theta, fem.FemSettings.coarse())
    t_fem = median_seconds(lambda: fem.correction(d, tm.theta), args.repeats)
    t_fem_c = median_seconds(lambda: fem.correction(d, tm.theta, fem.FemSettings.coarse()),
                             args.repeats)
    corrected = fem.apply(tm, fem.correction(d, tm.theta))
    i = d.rated_current
    closed_form.torque(d, 0.1, i)
    t_cf = median_seconds(lambda: closed_form.torque(d, 0.1, i), 15, 200)
    t_kt = median_seconds(lambda: closed_form.torque(d, np.linspace(-0.26, 0.26, 121), i), 15, 100)
    settings = optimize.Settings(objective="min-mass")
    norms = optimize.norms_of(d, settings)
    prob = optimize._Problem(d, optimize.Candidate(24, 6, 4), settings, norms)
    us = np.random.default_rng(0).uniform(size=(200, len(optimize.VARIABLES)))
    it = iter(np.tile(us, (40, 1)))
    t_inner = median_seconds(lambda: prob._eval(next(it)), 15, 200)
    state = thermal.ThermalState(thermal.ThermalNetwork.of(d), 55.0)
    t_step = median_seconds(lambda: state.step_current(4.0, 1e-3), 15, 2000)

    print(f"reference design: 3D map Kt {tm.kt_nominal:.4f} N m/A, ripple +-{100 * tm.ripple:.3f} "
          f"%; with the FEM correction Kt {corrected.kt_nominal:.4f} N m/A, ripple "
          f"+-{100 * corrected.ripple:.3f} %, rated torque {corrected.rated_torque:.4f} N m")
    print(line("3D torque map of the reference design (161 angles)", t_map, 5.0))
    print(line("FEM correction, default mesh (air + iron solves)", t_fem, 5.0))
    print(f"{'  FEM correction, coarse mesh (optimiser, tests)':<58} {t_fem_c:10.3f} s")
    print(line("one closed-form evaluation (torque at one angle)", t_cf, 100e-6, "us"))
    print(f"{'  closed-form torque at 121 angles (one call)':<58} {t_kt * 1e6:10.1f} us")
    print(f"{'  optimiser inner evaluation (min-mass: rating + figures)':<58} "
          f"{t_inner * 1e6:10.1f} us")
    print(f"{'  thermal network, one 1 ms step at a current':<58} {t_step * 1e6:10.3f} us")
    for objective in args.objectives:
        t0 = time.perf_counter()
        result = optimize.optimize(optimize.Settings(objective=objective))
        t_opt = time.perf_counter() - t0
        print(line(f"default optimisation, --objective {objective}", t_opt, 60.0))
        p, r = result.model3d or result.closed_form, result.design
        print(f"  optimum: p = {r.pole_pairs}, {r.poles} poles, {r.segments_per_pole} segments, "
              f"rated torque {p.torque:.3f} N m, 5-minute torque {p.five_minute_torque:.3f} N m, "
              f"efficiency {p.efficiency:.4f}, mass {r.mass:.3f} kg, "
              f"{len(result.candidates)} candidates, {result.evaluations} closed-form "
              f"evaluations")
    if args.checks:
        checks(d)


if __name__ == "__main__":
    main()
