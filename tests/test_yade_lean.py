"""The lean YADE bond path (issue 11 item 2, AnisoBondArray + the collider's per-pair veto):
the same results as the default InteractionLoop path, bonded pairs kept out of O.interactions
(also across a forced collider re-initialisation and O.save/O.load), and unsupported engines
refused. Scenes and figures: tests/yade/case_lean.py."""
import pytest
from conftest import run_yade

# Measured 2026-12-15 (serial, one run, tests/yade/case_lean.py). The two paths add the same
# bond forces in another order; that round-off grows along the trajectory (300 and 800 steps).
# elastic: positions 4.3e-12 of the largest displacement, bond stress 4.2e-14, energies 1.5e-13,
# net forces 1.6e-10 and torques 5.1e-11 of the largest bond force (and times R): the force of
# the positions' 4.3e-12 difference through the bond stiffness, not a different law; failure:
# positions 6.0e-13, forces 2.0e-11, stress 1.7e-12, energies 2.8e-14. Bars about 5x measured.
# Again at main's tight collider margin (0.05 r) with deferred forces and per-body sums
# (2026-12-15 17:00, branch leanb): elastic positions 4.7e-12, forces 1.6e-10, torques 6.2e-11,
# stress 3.8e-14, energies 4.1e-14, elasticEnergy 4.9e-14; failure positions 6.4e-13, forces
# 1.6e-11, stress 1.5e-12, energies 4.0e-14: within the same bars (elastic positions 4.3x under).
BAR = dict(elastic_pos=2e-11, elastic_force=1e-9, elastic_torque=3e-10, elastic_stress=1e-12, elastic_energy=1e-12,
           failure_pos=5e-12, failure_force=1e-10, failure_stress=1e-11, failure_energy=1e-12)


@pytest.fixture(scope="module")
def lean(tmp_path_factory):
    r = run_yade("tests/yade/case_lean.py", tmp_path_factory.mktemp("lean"))
    if "unavailable" in r:  # a plugin built against the unpatched YADE (the default install)
        pytest.skip(r["unavailable"])
    return r


def test_lean_elastic_equals_default_path(lean):
    r = lean
    nb_d, nb_l, d_end, l_end, held = r["elastic_bonds"]
    assert nb_d == nb_l == d_end == l_end == held == 648, r  # 108-sphere periodic FCC, all held by the engine
    assert r["elastic_disp"] > 1e-7, r  # the bodies did move (sheared cell, random velocities)
    # only the order of the force sums differs: round-off (measured: see the bars)
    assert r["elastic_pos"] < BAR["elastic_pos"], r
    assert r["elastic_force"] < BAR["elastic_force"], r
    assert r["elastic_torque"] < BAR["elastic_torque"], r
    assert r["elastic_stress"] < BAR["elastic_stress"], r
    assert r["elastic_energy_keys"] and r["elastic_energy"] < BAR["elastic_energy"], r
    assert r["elastic_elasticEnergy"] < BAR["elastic_energy"], r


def test_lean_guard_sees_the_bonds(lean):
    r = lean
    assert r["guard_bonds"] == [648, 648], r
    assert r["elastic_criticalDt"] < 1e-12, r
    assert "exceeds the critical time step" in r["too_large_dt"], r


def test_collider_does_not_recreate_vetoed_pairs(lean):
    c = lean["container"]
    # the bonds left the container: the lean scene holds exactly 648 interactions fewer
    assert c["bond_pairs_in_container"] == 0 and c["lean"] == c["default"] - 648, c
    # a forced re-initialisation offers every overlapping pair to the collider again: none of
    # the 648 bonded pairs comes back, and no other pair is missing
    assert c["after_resort_in_container"] == 0 and c["after_resort_lean"] == c["after_resort_default"] - 648, c
    assert c["vetoed"] == 0, c  # nothing had to be removed after the fact


def test_lean_failure_equals_default_path(lean):
    r = lean
    nb_d, nb_l, d_end, l_end = r["failure_bonds"]
    assert nb_d == nb_l and d_end == l_end < nb_d, r  # bonds broke, the same number in both paths
    b_d, b_l, handed = r["failure_broken"]
    assert b_d == b_l and handed == nb_l - l_end, r  # every break went back into O.interactions
    assert r["failure_contacts"][0] == r["failure_contacts"][1] > 0, r  # broken pairs act as contacts
    assert r["failure_bond_pairs_in_container"] == 0, r
    assert r["failure_pos"] < BAR["failure_pos"], r
    assert r["failure_force"] < BAR["failure_force"], r
    assert r["failure_stress"] < BAR["failure_stress"], r
    assert r["failure_energy_keys"][0] == r["failure_energy_keys"][1], r
    assert "breakageRelease" in r["failure_energy_keys"][0], r
    assert r["failure_energy"] < BAR["failure_energy"], r


def test_lean_save_load_continues_bit_for_bit(lean):
    s = lean["save_load"]
    assert s["held_saved"] == s["held_loaded"] == 648, s
    # after O.load the bonds are not in O.interactions, and the new collider (re-initialised)
    # did not re-create them: the engine set the veto before the collider's first run
    assert s["in_container_loaded"] == 0 and s["in_container_after"] == 0 and s["vetoed"] == 0, s
    assert s["max_diff"] == 0.0, s


def test_lean_refuses_slip(lean):
    assert "does not support AnisoBondSlip" in lean["slip_refused"], lean["slip_refused"]


def test_lean_deferred_forces_equal_the_write_every_step(lean):
    # The engine writes elastic bonds' forces into the phys only when read, evaluating them again
    # from the last step's inputs (AnisoBondArray.deferForces), and sums forces per body before
    # the force container (perBodySums). Against the leanyade path (phys written every step, one
    # force call per bond): the same arithmetic, so the same trajectory and phys forces bit for
    # bit (measured 0.0 for all four, 648 bonds).
    d = lean["deferred"]
    assert d["bonds"] == 648, d
    assert d["pos_diff"] == 0.0, d
    # deferral is active (the unflushed phys still hold the forces of the bonds' first step, in
    # the InteractionLoop, on the undeformed lattice: 0; measured 1.0 of the largest force), so
    # the equalities below test the flushes
    assert d["stale_before_flush"] > 1e-3, d
    assert d["saved_diff"] == 0.0, d   # O.save flushed (preSave) without help from Python
    assert d["loaded_diff"] == 0.0, d  # and O.load gives them back
    assert d["flushed_diff"] == 0.0, d  # ys.bonds() flushes
