"""The 2D FEM model of the section: the mu_r = 1 limit against the closed form, what iron and
permeability do, the yokes' saturation check, the correction the torque map applies and records.
Coarse meshes (FemSettings.coarse) keep it quick."""

import numpy as np
import pytest

from sidestick_env.base import assets
from sidestick_env.magnetics import ActuatorDesign, TorqueMap, closed_form, fem
from sidestick_env.magnetics.torque_map import MAP_RANGE

COARSE = fem.FemSettings.coarse()


@pytest.fixture(scope="module")
def reference():
    return ActuatorDesign.load(assets.REFERENCE_DESIGN)


@pytest.fixture(scope="module")
def correction(reference):
    theta = np.linspace(-MAP_RANGE, MAP_RANGE, 41)
    return fem.correction(reference, theta, COARSE)


@pytest.mark.parametrize("segments", [4, 8])
def test_mu_r_1_without_iron_equals_the_closed_form(reference, segments):
    """One quarter wave of the full ring, magnets at mu_r = 1, yokes as air: the fundamental of
    B_r across the winding (inner edge, middle, outer edge) within 0.5 % of the closed form,
    segmentation factor included."""
    d = reference.replace_unchecked(segments_per_pole=segments)
    sec = fem.solve(d, iron=False, magnet_mu_r=1.0, periodic=True, settings=COARSE)
    r = np.array([d.winding_radii[0], d.winding_radius, d.winding_radii[1]])
    rel = sec.fundamental(r) / closed_form.radial_field(d, r) - 1
    print(f"\n{segments} segments per pole: FEM / closed form - 1 = {rel}")
    assert np.all(np.abs(rel) < 0.005)


def test_arc_model_without_iron_is_the_closed_form_with_ends(reference, correction):
    """The real section (non-entire arc) at mu_r = 1 without iron: mean Kt within 1 % of the
    closed form's (the ends cost a little), and a ripple the closed form (sharp ends) lacks."""
    th = correction.theta
    inside = np.abs(th) <= reference.travel + 1e-12
    kq_air = fem.kq_kd(reference, th, correction.air.phase_torques(th))[0][inside]
    kq_cf = fem.kq_kd(reference, th, closed_form.phase_torques(reference, th))[0][inside]
    assert kq_air.mean() == pytest.approx(kq_cf.mean(), rel=0.01)
    assert np.ptp(kq_air) / kq_air.mean() > 10 * np.ptp(kq_cf) / kq_cf.mean()


def test_iron_raises_kt_and_cuts_the_ripple_and_mu_r_costs_torque(reference, correction):
    """What the section's FeCo yokes and SmCo's mu_r do in 2D: the yokes add Kt and cut the
    arc-end ripple at least threefold; mu_r = 1.05 alone costs Kt."""
    f = correction.figures
    print(f"\n2D: Kt x {f['kt_ratio']:.4f}, ripple +-{100 * f['ripple_2d_air']:.2f} % -> "
          f"+-{100 * f['ripple_2d_iron']:.2f} %, yoke {f['yoke_flux_density']:.3f} T through its "
          f"thickness, local peak {f['yoke_local_peak']:.3f} T")
    assert f["kt_ratio"] > 1.0
    assert f["ripple_2d_iron"] < f["ripple_2d_air"] / 3
    mu_only = fem.solve(reference, iron=False, settings=COARSE)
    th = correction.theta
    kq_mu = fem.kq_kd(reference, th, mu_only.phase_torques(th))[0]
    kq_air = fem.kq_kd(reference, th, correction.air.phase_torques(th))[0]
    assert kq_mu.mean() < kq_air.mean()
    assert correction.iron.newton_iterations < COARSE.newton_iterations


def test_saturation_check_flags_a_too_thin_yoke(reference):
    """The flux density through a yoke's thickness (mesh-converged, unlike a local peak): the
    reference's 2 mm yokes stay under the 2.1 T knee; 1 mm ones do not."""
    peak, ok = fem.yoke_check(reference, COARSE)
    thin_peak, thin_ok = fem.yoke_check(reference.replace_unchecked(yoke_thickness=0.001),
                                        COARSE)
    print(f"\nflux density through the yokes: {peak:.3f} T at 2 mm, {thin_peak:.3f} T at 1 mm")
    assert ok and not thin_ok and thin_peak > peak
    fine = fem.solve(reference, settings=fem.FemSettings())
    assert fine.yoke_flux == pytest.approx(peak, rel=0.01)  # converged with the mesh


def test_the_map_applies_and_records_the_correction(reference, correction, tmp_path):
    """A flat 3D-like map corrected per angle: kq times the ratio, the figures in the file,
    which round-trips; a correction made on other angles is refused."""
    th = correction.theta
    kq = fem.kq_kd(reference, th, closed_form.phase_torques(reference, th))[0]
    i_q = np.linspace(-8.0, 8.0, 5)
    base = TorqueMap(theta=th, i_q=i_q, torque=np.outer(kq, i_q), rated_current=5.0,
                     kd=np.zeros_like(th), design=reference.to_dict(), method="test")
    out = fem.apply(base, correction)
    np.testing.assert_allclose(out.kq, kq * correction.kq_ratio, rtol=1e-12)
    (entry,) = out.corrections
    assert entry["method"] == fem.METHOD
    assert entry["figures"]["kt_before"] == pytest.approx(base.kt_nominal)
    assert entry["figures"]["kt_after"] == pytest.approx(out.kt_nominal)
    assert entry["bh_curve"]["B_T"][-1] == fem.BHCurve().flux_density[-1]
    back = TorqueMap.load(out.save(tmp_path / "map.json"))
    assert back.corrections[0]["figures"]["kt_ratio"] == pytest.approx(
        correction.figures["kt_ratio"])
    np.testing.assert_allclose(back.torque, out.torque, rtol=1e-12)
    other = TorqueMap(theta=th[::2], i_q=i_q, torque=np.outer(kq[::2], i_q), rated_current=5.0)
    with pytest.raises(ValueError, match="computed on other angles"):
        fem.apply(other, correction)


def test_bh_curve_and_settings_refuse_bad_figures():
    with pytest.raises(ValueError, match="must both increase"):
        fem.BHCurve(field_strength=(0.0, 100.0, 50.0), flux_density=(0.0, 1.0, 1.5))
    with pytest.raises(ValueError, match="dB/dH must stay >= mu0"):
        fem.BHCurve(field_strength=(0.0, 100.0, 1e7), flux_density=(0.0, 1.0, 1.1))
    with pytest.raises(ValueError, match="per_segment = 0 must be a whole number"):
        fem.FemSettings(per_segment=0)
    nu, dnu = fem.BHCurve().reluctivity(np.array([0.5, 2.0, 2.6]))
    assert np.all(np.diff(nu) > 0) and np.all(dnu >= 0)  # softer at low B, harder saturated
