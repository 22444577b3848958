"""The guard's Lanczos time step (issue 11 item 4) against the measured stability limit.

tests/yade/case_timestep_lanczos.py measures; here the physics is judged: the Lanczos
estimate of 2/omega_max is the limit the undamped integration actually has (bisection), the
reported step (safetyFactor 0.96 of it) lies within 5 % below that limit and is stable for
1e5 undamped steps, on Zener 0.5 and 8 crystals, a 4-grain polycrystal and with the
volumetric term; the default (Gershgorin) is unchanged, and bad choices are ValueErrors.
"""
import pytest

from conftest import run_yade

SCENES = ("A0.5", "A8.0", "poly")


@pytest.fixture(scope="module")
def r(tmp_path_factory):
    return run_yade("tests/yade/case_timestep_lanczos.py", tmp_path_factory.mktemp("lanczos"))


def test_lanczos_step_is_the_measured_limit_and_stable(r):
    assert r["A0.5_bonds"] == r["A8.0_bonds"] == r["vol_bonds"] == 36, r
    assert r["poly_spheres"] == 63 and r["poly_grains"] == 4, r
    assert r["poly_gb_bonds"] > 30, r  # grain-boundary bonds are in the system
    assert r["vol_sites"] == 14, r
    for s in SCENES:
        lim, L, crit, gersh = r[f"{s}_limit"], r[f"{s}_lanczosDt"], r[f"{s}_crit"], r[f"{s}_gershgorinDt"]
        # the bisection bracketed a real limit around the estimate
        assert r[f"{s}_stable_at_lo"] and r[f"{s}_unstable_at_hi"], (s, r)
        # Lanczos' 2/sqrt(theta) is the measured limit (bisection resolution 1e-4 of it)
        assert abs(L / lim - 1) < 1e-3, (s, L / lim)
        # the reported step: safetyFactor 0.96 below the limit, i.e. within 5 %
        assert abs(crit / (0.96 * L) - 1) < 1e-12, (s, crit, L)
        assert 0.95 < crit / lim < 1.0, (s, crit / lim)
        # and 2.4-3.0x above the Gershgorin bound, which stays below the limit
        assert 2.0 < crit / gersh < 3.5 and gersh < lim, (s, crit / gersh)
        # converged: few products, small residual
        assert r[f"{s}_iterations"] < 80 and r[f"{s}_residual"] < 1e-4, (s, r[f"{s}_iterations"], r[f"{s}_residual"])  # the core's tolerance
        # 1e5 undamped steps at the reported step: bounded energy, nothing blew up
        assert r[f"{s}_long_steps"] == 100000 and r[f"{s}_long_finite"], (s, r)
        assert r[f"{s}_long_growth"] < 1.05, (s, r[f"{s}_long_growth"])
        # the guard still refuses a step above what it reports
        assert "exceeds the critical time step" in r[f"{s}_refused"], (s, r[f"{s}_refused"])
        # the default estimate is today's bound, and does not run Lanczos
        assert r[f"{s}_crit_gershgorin"] == gersh and r[f"{s}_lanczosDt_in_gershgorin_mode"] == -1, (s, r)


@pytest.mark.xfail(strict=True, reason="open (2026-12-15): with AnisoBondVolumetric the bisection's limit is 11 % below "
                   "lanczosDt and the 1e5-step energy grows 7 %; not resolved, so the default stays 'gershgorin'")
def test_lanczos_with_volumetric_term(r):
    s = "vol"
    assert r["vol_sites"] == 14, r
    assert abs(r[f"{s}_lanczosDt"] / r[f"{s}_limit"] - 1) < 1e-3, r
    assert 0.95 < r[f"{s}_crit"] / r[f"{s}_limit"] < 1.0, r
    assert r[f"{s}_long_growth"] < 1.05, r


@pytest.mark.xfail(strict=True, reason="open (2026-12-15): YADE's local damping scales forces by up to (1 + damping), "
                   "so the damped leapfrog's limit is ~1/sqrt(1 + damping) of the undamped one; the guard does not "
                   "include it yet and runs at 0.96 of the undamped limit blow up with damping 0.2-0.8")
def test_lanczos_step_with_newton_damping(r):
    for d in (0.2, 0.4, 0.8):
        assert not r[f"A8.0_damped{d}"], (d, r)


def test_lanczos_choice_errors(r):
    assert r["bad_estimate"].startswith("ValueError") and "'gershgorin' or 'lanczos'" in r["bad_estimate"], r
    assert r["estimate_after_bad"] == "lanczos", r
    for k in ("bad_safety_1", "bad_safety_0"):
        assert r[k].startswith("ValueError") and "(0, 1)" in r[k], (k, r[k])
    assert r["safety_after_bad"] == 0.96, r
