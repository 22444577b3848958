"""Energy bookkeeping in YADE (issue 8, item 6): O.energy closes the balance of a quasi-static
simple shear with slip, and of a break cascade (hard case)."""
import pytest
from conftest import run_yade



@pytest.fixture(scope="module")
def shear(tmp_path_factory):
    return run_yade("tests/yade/case_energy_balance.py", tmp_path_factory.mktemp("energy"))  # 18 s measured (2 cores shared)


@pytest.fixture(scope="module")
def shear_reform(tmp_path_factory):
    return run_yade("tests/yade/case_energy_balance.py", tmp_path_factory.mktemp("energy_reform"), args=("reform",))  # 20 s


@pytest.fixture(scope="module")
def cascade(tmp_path_factory):
    return run_yade("tests/yade/case_cascade.py", tmp_path_factory.mktemp("cascade"))  # 8 s


def test_simple_shear_with_slip_closes_the_energy_balance(shear):
    r = shear
    assert r["bonds"] == 648, r["bonds"]  # 108 spheres, 12 nearest neighbours each
    # the crystal yields and every bond slips on the plateau; some moments turn plastic
    assert r["slipping_end"] == 648 and r["gamma_max"] > 5e-3, r
    d = r["diss"]
    assert d["slipDissip"] > 0.5 * r["W"], r  # mostly plastic work (measured 0.93 of W)
    assert d["bendingDissip"] > 0 and d["twistingDissip"] > 0 and r["plastic_rot_max"] > 0, r
    assert d["breakageRelease"] == 0 and d["frictionDissip"] == 0, r
    for name in ("bondElastic", "slipDissip", "bendingDissip", "twistingDissip"):
        assert name in r["energy_names"], r["energy_names"]
    # work of the cell = stored + kinetic + dissipated: measured -5e-11 of the work (the
    # bookkeeping is exact for the leapfrog; what is left is round-off and the trapezoid of the
    # bonds' nonlinear kinematics). The issue's bar is 1e-3; a first-order formula for any one
    # mode would show at 1e-5 and more (tests/core/test_energy.cpp: 5.9e-4).
    assert abs(r["residual"]) < 1e-9, r["residual"]
    assert r["max_abs_residual_curve"] < 1e-9, r["max_abs_residual_curve"]  # at every sample, not only the end
    # kinetic energy from the half-step velocities (YADE's "kinetic") next to positions at the
    # step: measured 1e-7 here (quasi-static: K is 5e-6 of W); the average of the two
    # half-step velocities 1e-8. Both are O(dt^2) offsets of K, the time-centred form is not.
    assert abs(r["residual_naive"]) > 10 * abs(r["residual"]), r
    assert r["dt"] <= 0.31 * r["crit"], r


def test_simple_shear_with_re_forming_closes_the_energy_balance(shear_reform):
    # the same shear with slipped bonds re-formed past 0.3 % of the bond radius: each swap of a
    # bond for one that carries its force changes the stored energy a little (reformDissip,
    # either sign) and the step's slip is charged to the new bond (energy.hpp)
    r = shear_reform
    assert r["reformed"] > 500, r["reformed"]  # measured 864 re-formings of the 648 bonds
    assert "reformDissip" in r["energy_names"], r["energy_names"]
    assert r["diss"]["slipDissip"] > 0.5 * r["W"], r
    # measured -3.0e-11 of the work (at most 4.7e-11 along the path); charging the slip of a
    # re-forming step at the end-of-step geometry instead (first order) gave 3.9e-6
    assert abs(r["residual"]) < 1e-9, r["residual"]
    assert r["max_abs_residual_curve"] < 1e-9, r["max_abs_residual_curve"]


def test_break_cascade(cascade):
    r = cascade
    assert r["bonds"] == 1536 and not r["nan"], r
    # the cut runs as a cascade: 422 of the 1536 bonds break (all of them within 2000 steps)
    assert r["broken"] > 300, r["broken"]
    assert r["D"]["breakageRelease"] > 0.3 * r["released"], r["D"]
    # released stored energy = dissipated (breakage, friction) + kinetic: measured 1.5e-4 of the
    # released energy at 0.1 of the critical step (1.7e-3 at 0.3 over the same time: the
    # leapfrog's O(dt^2) error at the kinks of contact forces switching on, not the bookkeeping)
    assert abs(r["residual"]) < 5e-4, r["residual"]
    assert r["residual_worst"] < 5e-4, r["residual_worst"]
    # the pieces do not pass through each other: contacts form (measured up to 266 at once)
    # and the largest overlap (1.1e-5 m, 1.1 % of R) is below the energy bound
    # sqrt(2 K_max / k_n) = 1.2e-4 m: no pair stores more than the kinetic energy there is
    assert r["contacts_max"] > 10, r
    assert 0 < r["max_overlap"] <= r["overlap_bound"], r
    assert r["max_overlap"] < 0.02 * r["R"], r
    assert r["D"]["frictionDissip"] > 0, r["D"]


@pytest.fixture(scope="module")
def free_breakage(tmp_path_factory):
    return run_yade("tests/yade/case_energy_breakage.py", tmp_path_factory.mktemp("energy_breakage"))  # 4 s


def test_free_cluster_with_breakage_closes_the_energy_balance(free_breakage):
    # the LIGGGHTS energy test's free cluster (tests/test_liggghts_energy.py) in YADE: slip,
    # re-forming, plastic bending and twisting, breaks with overlapping faces, friction
    r = free_breakage
    d = r["diss"]
    assert r["breaks"] > 20 and r["reformed"] > 0, r  # measured 53 breaks, 8 re-formings, as LIGGGHTS
    for n in ("slipDissip", "bendingDissip", "breakageRelease", "frictionDissip"):
        assert d[n] > 0, (n, d)
    # stored + time-centred kinetic + dissipated is conserved (no external work), judged
    # against the dissipated energy. Measured 2026-12-15: 9.6e-6 at worst along the run (LIGGGHTS
    # on the same cluster: 9.6e-6); -4.6e-2 before the contact's take-over of a bond broken with
    # overlapping faces was subtracted from breakageRelease (energy.hpp, contactTakeover), the
    # contact's share of 4.9e-4 J counted twice. The rest falls with dt (LIGGGHTS test)
    assert r["max_abs_residual"] < 3e-5, r["max_abs_residual"]
