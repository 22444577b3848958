"""YADE-level tests of the anisotropic bond law (issue: foundation). Each case script
measures; the assertions and their tolerances are here."""


def test_two_particle_stiffness_matches_analytical(yade):
    r = yade("tests/yade/case_two_particles.py")
    # K reconstructed from forces vs A/L Q Gamma(Q^T n) Q^T (imposed), spheroid formula
    # (emergent) and the series grain-boundary rule; 1e-8 relative (issue requirement).
    assert r["imposed"] < 1e-8, r
    assert r["emergent"] < 1e-8, r
    assert r["grain_boundary"] < 1e-8, r
    # exchanging which body moves gives the same tensor (action = reaction)
    assert r["swap"] < 1e-8, r
    # a 90 degree crystal rotation about <100> is a symmetry of the cube: same forces
    assert r["cubic_symmetry"] < 1e-10, r


def test_rigid_rotation_is_force_free(yade):
    r = yade("tests/yade/case_rigid_rotation.py")
    for tag in ("", "vol_"):  # bonds alone; bonds + many-body volumetric term
        assert r[tag + "bonds"] >= 30 and r[tag + "bonds_after"] == r[tag + "bonds"], r
        for deg in (90, 180):
            assert r[f"{tag}force_err_{deg}"] < 1e-8, r
            assert r[f"{tag}torque_err_{deg}"] < 1e-8, r


def test_energy_is_conserved(yade):
    r = yade("tests/yade/case_energy.py")
    assert r["steps"] == 100000 and r["samples"] >= 4000
    assert r["drift"] < 1e-3, r
    assert r["dt"] <= r["crit"]


def test_hard_zener_ratios_stable_at_reported_dt_and_refused_above(yade):
    r = yade("tests/yade/case_timestep.py")
    for A in ("0.5", "8.0"):
        assert abs(r[f"A{A}_zener"] - float(A)) < 1e-12
        assert r[f"A{A}_growth"] < 3.0, r  # bounded energy at dt = criticalDt
        assert "exceeds the critical time step" in r[f"A{A}_refused"], r
        # the bound is safe (stable at it) but not uselessly small
        assert 1.0 <= r[f"A{A}_stable_up_to"] <= 3.0, r


def test_bad_input_gives_clear_errors(yade):
    r = yade("tests/yade/case_bad_input.py")
    for k in ("C12_above_C11", "negative_C44", "negative_bulk"):
        assert r[k].startswith("ValueError") and "not positive definite" in r[k], r[k]
    assert r["nan_constant"].startswith("ValueError") and "finite" in r["nan_constant"]
    assert r["bad_formulation"].startswith("ValueError") and "imposed" in r["bad_formulation"]
    assert r["bad_aspect"].startswith("ValueError")
    assert r["nan_orientation"].startswith("RuntimeError") and "quaternion" in r["nan_orientation"], r
    # the process survived and a valid bond still pulls back
    assert r["after_force_z"] < 0
