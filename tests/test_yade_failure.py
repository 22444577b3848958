"""Bond failure and contact after failure in YADE (issue 8)."""


def test_tension_breakage_contact_bending_and_friction(yade):
    r = yade("tests/yade/case_failure.py")
    # tension: the bond carries up to its strength (the last step before is within one
    # step's force increment, 5e-4 of it) and breaks in the step that passes it, mode 1
    assert r["mode"] == 1 and r["break_step"] == 2000, r
    assert 1 - r["step_force_over_strength"] <= r["peak_over_strength"] <= 1, r
    assert r["force_after_break"] == 0.0, r
    # pushed back together: an unbonded contact, repulsive, k_n * overlap exactly
    assert r["contact_bonded"] is False and r["contact_repulsive"], r
    assert r["min_gap_over_R"] < -1e-3, r  # the pieces really were pressed together
    assert r["contact_force_err"] < 1e-9, r
    # bending: elastic k_bend * theta, then exactly the yield moment, breakage in the step
    # whose plastic rotation passes the limit (0.01 rad), mode 2
    assert r["moment_elastic_err"] < 1e-9, r
    assert r["moment_plateau_err"] < 1e-9, r
    assert r["bend_mode"] == 2, r
    assert 0.01 <= r["bend_break_rot"] <= 0.01 + 2 * r["rot_step"], r
    # unbonded spheres sliding: |F_t| / F_n reaches the Coulomb coefficient 0.3, never above
    assert r["friction_bonds"] == 0, r
    assert r["friction_ratio_max"] <= 0.3 * (1 + 1e-9) and r["friction_ratio_end"] > 0.29, r
    # bad strengths are ValueErrors that name the parameter
    assert r["bad_tensile"].startswith("ValueError") and "tensileStrength" in r["bad_tensile"], r
    assert r["bad_friction"].startswith("ValueError") and "friction" in r["bad_friction"], r
    assert r["bad_rotlim"].startswith("ValueError") and "rotationLimit" in r["bad_rotlim"], r
