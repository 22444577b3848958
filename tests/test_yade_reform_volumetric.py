"""Re-forming together with the volumetric term in YADE (issue 8; docs/theory.md "Re-forming with
the volumetric term"): the sites keep their own references across re-formings, so a sheared crystal
with slip, re-forming and the term closes its energy balance and the term's stress does not jump
where bonds re-form; a change of neighbours (new neighbours on) re-bases the sites and books the
energy it moves; O.save / O.load mid-run continues bit for bit. Case: tests/yade/case_reform_volumetric.py."""
import pytest
from conftest import run_yade


@pytest.fixture(scope="module")
def shear(tmp_path_factory):
    return run_yade("tests/yade/case_reform_volumetric.py", tmp_path_factory.mktemp("rv_shear"), args=("shear",))


@pytest.fixture(scope="module")
def neighbours(tmp_path_factory):
    return run_yade("tests/yade/case_reform_volumetric.py", tmp_path_factory.mktemp("rv_nb"), args=("neighbours",))


def test_shear_with_re_forming_and_the_term_closes_the_energy_balance(shear):
    r = shear
    assert r["bonds"] == r["bonds_end"] == 648, r
    assert r["reformed"] > 500, r["reformed"]
    # re-formings keep every pair: no site changes, and the term stores a real share of the energy
    assert r["site_changes"] == 0 and r["sites"] == 108, r
    assert r["vol_energy_end"] > 1e-3 * r["stored_end"], r
    assert r["slipDissip"] > 0.5 * r["W"], r
    # work of the cell = stored + kinetic + dissipated, during the shear at constant volume:
    # measured 3.4e-9 of the work at the end, 7.2e-9 at worst along the path (2026-12-15). The same
    # run without re-forming: 3.8e-11 at the end, 1.1e-9 at worst; the bonds alone with re-forming
    # (test_yade_energy): 3e-11. What is left is the trapezoid's error on the term's non-quadratic
    # energy, larger where re-formings kink the motion; a site rebuilt at each re-forming would move
    # most of the term's 0.27 J (below), 0.4 of the work
    assert abs(r["residual"]) < 2e-8, r["residual"]
    assert r["max_abs_residual_curve"] < 2e-8, r["max_abs_residual_curve"]


def test_the_term_does_not_jump_where_bonds_re_form(shear):
    r = shear
    assert r["steps_after_reform"] > 100, r
    # second difference of the term's stress from step to step, relative to the stress: in the 747
    # steps that follow a re-forming at most 4.4e-8, in the others at most 1.4e-7 (the kinks of the
    # shear's start); a re-forming is no event for the term
    assert r["d2_after_reform_max"] < 1e-6, r
    assert r["d2_after_reform_max"] < 3 * r["d2_other_max"], r
    # rebuilt from the re-formed bonds' arms (the former refusal's reason) the term would lose 98 %
    # of its energy at once (0.0053 J left of 0.2746 J at the end, every bond re-formed)
    assert r["reformed_bonds_end"] == 648, r
    assert r["naive_energy_end"] < 0.1 * r["vol_energy_end"], r


def test_new_neighbours_re_base_the_sites_and_book_their_energy(neighbours):
    r = neighbours
    # to gamma = 0.2: 108 bonds released (no new bond yet), 212 site changes, -8.0e-5 J booked
    assert r["released"] > 50 and r["site_changes"] > 100 and r["sites"] == 108, r
    assert abs(r["swap_energy"]) > 1e-5, r
    # balance (sampled before AnisoBondSlip): measured 1.0e-8 of the work at the end, 1.9e-7 at
    # worst along the path (case_reform_neighbours.py without the term: 1.3e-7 up to gamma 0.55);
    # without the sites' swap energy it would be 2.8e-6 at worst
    assert r["max_abs_residual_curve"] < 5e-7, r["max_abs_residual_curve"]
    assert r["max_abs_residual_unbooked"] > 5 * r["max_abs_residual_curve"], r


def test_save_load_with_re_formed_bonds_and_the_term_is_bit_for_bit(yade):
    r = yade("tests/yade/case_reform_volumetric.py", args=("saveload",))
    assert r["reformed_at_save"] > 0 and r["reformed_total"] > r["reformed_at_save"], r
    assert r["bond_count"][0] == r["bond_count"][1] > 500, r
    # 492 re-formings before the save, 1545 in all (measured)
    for k in ("pos", "ori", "vel", "angvel", "bonds", "forces", "vol_energy", "vol_stress"):
        assert r[k] == 0.0, (k, r)
    # the check can fail: the same load with the references taken from the bonds' arms again
    assert r["reset_forces"] > 1e-6 * r["force_scale"], r
