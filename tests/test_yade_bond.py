"""YADE-level tests of the anisotropic bond law (issue: foundation). Each case script
measures; the assertions and their tolerances are here."""


def test_two_particle_stiffness_matches_analytical(yade):
    r = yade("tests/yade/case_two_particles.py")
    # K reconstructed from forces vs A/L Q Gamma(Q^T n) Q^T (imposed), spheroid formula
    # (emergent) and the series grain-boundary rule (unequal radii). Measured 8.8e-11 (the
    # round-off of forces from 1e-9 m displacements), asserted at 1e-9.
    assert r["imposed"] < 1e-9, r
    assert r["emergent"] < 1e-9, r
    assert r["grain_boundary"] < 1e-9, r
    # exchanging which body moves gives the same tensor (action = reaction); measured 0
    assert r["swap"] < 1e-13, r
    # a 90 degree crystal rotation about <100> is a symmetry of the cube: same forces
    # (measured 1e-15)
    assert r["cubic_symmetry"] < 1e-13, r


def test_rigid_rotation_is_force_free(yade):
    r = yade("tests/yade/case_rigid_rotation.py")
    for tag in ("", "vol_"):  # bonds alone; bonds + many-body volumetric term
        assert r[tag + "bonds"] >= 30 and r[tag + "bonds_after"] == r[tag + "bonds"], r
        for deg in (90, 180):
            # objective to round-off: measured <= 4.7e-12 (2026-12-14), asserted at 3e-11
            assert r[f"{tag}force_err_{deg}"] < 3e-11, r
            assert r[f"{tag}torque_err_{deg}"] < 3e-11, r


def test_energy_is_conserved(yade):
    r = yade("tests/yade/case_energy.py")
    assert r["steps"] == 100000 and r["samples"] >= 4000
    # mean total energy of the last 5 % of the run against the first 5 %: measured 1.2e-4
    # (the fluctuation of the half-step kinetic energy is 3 %, it averages out), asserted
    # at 3e-4; a drifting integrator or a non-conservative force would exceed it
    assert r["drift"] < 3e-4, r
    assert r["dt"] <= r["crit"]


def test_hard_zener_ratios_stable_at_reported_dt_and_refused_above(yade):
    r = yade("tests/yade/case_timestep.py")
    for A in ("0.5", "8.0"):
        a = float(A)
        assert r[f"A{A}_bonds"] == 36, r  # 14-sphere FCC cell: 36 nearest-neighbour pairs
        # the crystal built is the one asked for: Zener ratio of the built <110> bonds
        # (measured to 4e-15)
        assert abs(r[f"A{A}_zener_min"] / a - 1) < 1e-12 and abs(r[f"A{A}_zener_max"] / a - 1) < 1e-12, r
        assert r[f"A{A}_hessian_asym"] < 1e-9, r  # forces are an energy gradient (measured 8e-11)
        # the guard's step is safe: below the exact limit 2/omega_max of the linearised
        # system, and stable for 20000 steps (energy bounded)
        assert r[f"A{A}_crit"] < r[f"A{A}_dt_exact"], r
        assert r[f"A{A}_stable_at_1"], r
        assert r[f"A{A}_growth"] < 1.05, r  # measured 0.95-0.98
        assert "exceeds the critical time step" in r[f"A{A}_refused"], r
        # the bisection found a real limit, and it is the eigenvalue limit of the system
        assert r[f"A{A}_first_unstable"] is not None, r
        limit_dt = r[f"A{A}_limit"] * r[f"A{A}_crit"]
        # (measured within 7e-5: the bisection's resolution and the 3000-step detection)
        assert abs(limit_dt / r[f"A{A}_dt_exact"] - 1) < 1e-3, r
        # the Gershgorin bound is not uselessly small: measured 2.6x (Zener 0.5) and 3.0x
        # (Zener 8) below the limit
        assert 1.0 < r[f"A{A}_limit"] < 4.0, r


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


def test_bad_parameters_are_value_errors(yade):
    r = yade("tests/yade/case_bad_input.py")
    for k in ("density_0.0", "density_-8400.0", "density_nan"):
        assert r[k].startswith("ValueError") and "density" in r[k], (k, r[k])
    for k in ("radius_factor_0.0", "radius_factor_-1.0", "radius_factor_nan", "radius_factor_set"):
        assert r[k].startswith("ValueError") and "radiusFactor" in r[k], (k, r[k])
    for k in ("lambdaV_-1000000000.0", "lambdaV_nan"):
        assert r[k].startswith("ValueError") and "lambdaV" in r[k], (k, r[k])
    for k in ("volumeFactor_0.0", "volumeFactor_-1.0"):
        assert r[k].startswith("ValueError") and "volumeFactor" in r[k], (k, r[k])


def test_guard_refuses_every_unstable_step_and_follows_the_bound(yade):
    r = yade("tests/yade/case_guard.py")
    # item 1: refused on every call, not just the first, and nothing was integrated
    for k in ("run1", "run2", "step3"):
        assert r[k].startswith("RuntimeError") and "exceeds the critical time step" in r[k], (k, r[k])
    assert r["moved_while_refused"] == 0.0, r
    assert r["run_below"] == "no error", r
    # item 3: a volumetric term added later, a changed lambdaV and changed masses all
    # recompute the bound
    assert r["crit_after_vol"] < 0.9 * r["crit_before_vol"], r
    assert r["crit_after_lambda"] < 0.95 * r["crit_after_vol"], r
    assert abs(r["crit_after_lambda"] / r["crit_fresh_lambda"] - 1) < 1e-12, r
    assert abs(r["crit_mass_ratio"] - 0.5) < 1e-12, r
    assert r["zero_mass"].startswith("RuntimeError") and "mass" in r["zero_mass"], r
    assert r["negative_inertia"].startswith("RuntimeError") and "inertia" in r["negative_inertia"], r
    assert r["crit_all_fixed"] > 1e300, r  # nothing moves: no limit (inf)
    # item 10: engine order
    assert r["guard_before_volumetric"].startswith("RuntimeError") and "after AnisoBondVolumetric" in r["guard_before_volumetric"], r
    assert r["default_order_ok"], r
    # item 4: unknown policy
    assert r["bad_policy"].startswith("ValueError") and "'error', 'warn' or 'off'" in r["bad_policy"], r
    assert r["policy_after_bad"] == "error", r  # the refused value is not kept
    # item 11: the second request (next step) forms the new bond; no request, no bond
    assert r["pending_before"] is True and r["pending_after"] is False, r
    assert (r["bonds_1"], r["bonds_2"], r["bonds_3"]) == (1, 2, 2), r
    assert r["interactions_3"] == 3, r
