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
    # MEASURED-BALANCE
    assert abs(r["residual"]) < 1e-9, r["residual"]
    assert r["max_abs_residual_curve"] < 1e-9, r["max_abs_residual_curve"]


def test_the_term_does_not_jump_where_bonds_re_form(shear):
    r = shear
    assert r["steps_after_reform"] > 100, r
    # MEASURED-JUMP
    assert r["d2_after_reform_max"] < 3 * r["d2_other_max"], r
    # rebuilt from the re-formed bonds' arms (the former refusal's reason) the term would lose most
    # of its energy
    assert r["naive_energy_end"] < 0.5 * r["vol_energy_end"], r


def test_new_neighbours_re_base_the_sites_and_book_their_energy(neighbours):
    r = neighbours
    assert r["new_bonds"] > 0 and r["released"] > 0, r
    assert r["site_changes"] > 0 and r["swap_energy"] != 0, r
    # MEASURED-NEIGHBOURS
    assert abs(r["residual"]) < 1e-5, r["residual"]


def test_save_load_with_re_formed_bonds_and_the_term_is_bit_for_bit(yade):
    r = yade("tests/yade/case_reform_volumetric.py", args=("saveload",))
    assert r["reformed_at_save"] > 0 and r["reformed_total"] > r["reformed_at_save"], r
    assert r["bond_count"][0] == r["bond_count"][1] > 500, r
    for k in ("pos", "ori", "vel", "angvel", "bonds", "forces", "vol_energy", "vol_stress"):
        assert r[k] == 0.0, (k, r)
