"""The guard's Lanczos time step (issue 11 item 4) against the measured stability limit.

tests/yade/case_timestep_lanczos.py measures; here the physics is judged: the Lanczos
estimate of 2/omega_max is the limit the undamped integration actually has (bisection), the
reported step (safetyFactor 0.96 of it) lies within 5 % below that limit and is stable for
1e5 undamped steps, on Zener 0.5 and 8 crystals, a 4-grain polycrystal and with the
volumetric term; with NewtonIntegrator damping both estimates are divided by
sqrt(1 + damping), the bisected damped limit; bad choices are ValueErrors.
"""
import pytest

from conftest import run_yade

SCENES = ("A0.5", "A8.0", "poly", "vol")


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
        # 1e5 undamped steps at the reported step: nothing blew up, and the leapfrog's
        # conserved energy (1/2 v_(n-1/2) M v_(n+1/2) + U(x_n)) stays constant (measured
        # drift 0.9-8.9e-6; an unstable mode would grow it exponentially)
        assert r[f"{s}_long_steps"] == 100000 and r[f"{s}_long_finite"], (s, r)
        assert r[f"{s}_long_drift"] < 1e-4, (s, r[f"{s}_long_drift"])
        # the guard still refuses a step above what it reports
        assert "exceeds the critical time step" in r[f"{s}_refused"], (s, r[f"{s}_refused"])
        # the default estimate is today's bound, and does not run Lanczos
        assert r[f"{s}_crit_gershgorin"] == gersh and r[f"{s}_lanczosDt_in_gershgorin_mode"] == -1, (s, r)


def test_lanczos_after_a_blow_up_nothing_is_left_behind(r):
    # a trial that blew up (with the volumetric term an inverted site raises inside the
    # engine) leaves no force to the next step: the formation state's forces are round-off
    # (measured 3e-10 N with the volumetric term, 1e-12 N without; 5e7 N before the fix)
    for s in SCENES + ("vol",):
        assert r[f"{s}_force_after_blowup"] < 1e-8, (s, r[f"{s}_force_after_blowup"])


def test_lanczos_step_with_newton_damping(r):
    """YADE's local damping scales accelerations by 1 -+ damping, by 1 + damping in the fastest
    (period-2) mode: the limit is 2/(omega_max sqrt(1 + damping)) (docs/theory.md)."""
    s = "A8.0"
    for d in (0.2, 0.4, 0.8):
        assert r[f"{s}_damping{d}_seen"] == d, r
        # both estimates carry the factor exactly
        for k in ("lanczos", "gershgorin"):
            assert abs(r[f"{s}_damping{d}_{k}_ratio"] * (1 + d) ** 0.5 - 1) < 1e-12, (d, k, r[f"{s}_damping{d}_{k}_ratio"])
        # 20000 damped steps at the reported step: no blow-up, the energy decays
        assert not r[f"{s}_damped{d}"] and r[f"{s}_damped{d}_energy_ratio"] < 1, (d, r[f"{s}_damped{d}_energy_ratio"])
    for d in (0.2, 0.4):
        # the bisected limit of the damped integration lies just above the derived
        # 2/(omega_max sqrt(1 + damping)) (measured 1.035 and 1.029: near the limit the sign
        # of v + a dt/2 in the fastest mode is set by the other modes, so the factor 1 + damping
        # is not applied on every step): the estimate is safe and within 5 % of the limit
        assert r[f"{s}_damping{d}_bracketed"], (d, r)
        assert 1.0 < r[f"{s}_damping{d}_limit_over_pred"] < 1.05, (d, r[f"{s}_damping{d}_limit_over_pred"])
    assert abs(r[f"{s}_damping_reset"] - 1) < 1e-12, r  # back to undamped: recomputed


def test_refused_step_leaves_no_forces(r):
    # a step the guard refused must not add its forces to the next one (YADE keeps them in
    # per-thread buffers that ForceResetter does not clear; the guard syncs before raising)
    assert "exceeds the critical time step" in r["A8.0_refused_strained"], r
    assert r["A8.0_force_scale"] > 0 and r["A8.0_force_after_refusal"] < 1e-12, r


def test_lanczos_choice_errors(r):
    assert r["bad_estimate"].startswith("ValueError") and "'gershgorin' or 'lanczos'" in r["bad_estimate"], r
    assert r["estimate_after_bad"] == "lanczos", r
    for k in ("bad_safety_1", "bad_safety_0"):
        assert r[k].startswith("ValueError") and "(0, 1)" in r[k], (k, r[k])
    assert r["safety_after_bad"] == 0.96, r
