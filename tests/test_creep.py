"""Creep (issue 10): the creep clock in YADE against the closed form of the law (analytic
limit of a single crystal), time-scaling convergence, an unloaded block over 1e6 clock
cycles, bad input; and the pure-Python analysis of creep curves."""
import math

import numpy as np
import pytest
from conftest import run_yade

from crystal_dem import creep


def test_calibration_reproduces_target_rate_and_norton_limits():
    law = creep.default_law()
    assert abs(creep.steady_rate_single_crystal(law, 160e6) / 1e-9 - 1) < 1e-12
    # the closed form is Norton's law with n = m p/(m+p) = 5 and the apparent Q of the law
    r1, r2 = creep.steady_rate_single_crystal(law, 160e6), creep.steady_rate_single_crystal(law, 200e6)
    assert abs(math.log(r2 / r1) / math.log(200 / 160) - 5) < 1e-9
    hot = dict(law, T=900.0)
    Qapp = -creep.R_GAS * math.log(creep.steady_rate_single_crystal(hot, 160e6) / r1) / (1 / 900.0 - 1 / law["T"])
    assert abs(Qapp / 276e3 - 1) < 1e-9
    with pytest.raises(ValueError, match="> 0 K"):
        creep.validate_law(dict(law, T=0))
    with pytest.raises(ValueError, match="activation energy"):
        creep.validate_law(dict(law, Q=-1))
    with pytest.raises(ValueError, match="rate constant"):
        creep.validate_law(dict(law, gamma0Dot=-1))


def test_curve_analysis_on_a_known_curve():
    # primary eps_p (1 - exp(-t/tp)) plus secondary rate: minimum rate -> rate, times to 2 %, 4 %
    t = np.linspace(0, 4e7, 40001)
    rate, ep, tp = 1e-9, 0.005, 1e6
    e = ep * (1 - np.exp(-t / tp)) + rate * t
    a = creep.analyse(t, e)
    assert abs(a["min_rate_per_s"] / rate - 1) < 1e-3  # resampled slope, the primary tail e^-40 is gone
    for lv in (0.02, 0.04):
        exact = (lv - ep) / rate  # primary saturated by then
        assert abs(a[f"time_to_{lv * 100:g}pct_s"] / exact - 1) < 1e-4
    # end of primary: rate within 10 % of the minimum, ep/tp exp(-t/tp) = 0.1 rate
    assert abs(a["end_of_primary_s"] / (tp * math.log(ep / tp / (0.1 * rate))) - 1) < 0.05
    with pytest.raises(ValueError):
        creep.analyse([0, 1], [0, 0])


@pytest.fixture(scope="module")
def creep_runs(tmp_path_factory):
    return run_yade("tests/yade/case_creep.py", tmp_path_factory.mktemp("creep"))


def test_single_crystal_minimum_rate_matches_closed_form(creep_runs):
    r = creep_runs
    for k in ("8e-05", "4e-05"):
        c = r[k]
        assert c["bonds"] == 192 and not c["nan"], c
        # the load held to 1e-5 of the stress at the end of each cycle (measured max 1.1e-5)
        assert c["servo_error_max"] < 3e-5, c
        # every bond at the applied stress: the mean inelastic strain creeps at the law's closed
        # form; measured +3.7e-5 here (at 1.2 % strain the approach to the steady state is not
        # quite over: +2e-6 .. +1e-5 at 1.6 %, calibration/creep_offset.py)
        cf = c["closed_form_min_rate_per_s"]
        assert abs(c["inelastic_min_rate_per_s"] / cf - 1) < 6e-5, c
        # the cell's total strain creeps slower by the elastic strain: the bonds' stiffness is
        # per displacement, so as creep lengthens them the specimen stiffens by (1 + creep
        # strain) and its elastic strain falls by elastic strain x creep strain (measured
        # (total - inelastic) / inelastic / elastic strain = -0.98 .. -1.01 at 120-200 MPa and
        # two clock bounds, calibration/creep_offset.py)
        assert abs((c["min_rate_per_s"] / c["inelastic_min_rate_per_s"] - 1) / c["elastic_strain"] + 1) < 0.05, c
        # primary then secondary: the end of primary is well inside the run
        assert 0 < c["end_of_primary_s"] < 0.8 * c["creep_time_s"], c


def test_time_scaling_convergence(creep_runs):
    a, b = creep_runs["8e-05"], creep_runs["4e-05"]
    # halving the clock's bound changes the minimum rate by less than the documented error,
    # 3e-5 (docs/validation.md "Creep clock", the default's paragraph: the study's differences from
    # the finest bound are at most 2.0e-5, the servo's 6e-6 stress error is 3e-5 on a rate);
    # measured -3.7e-6 on the minimum rate and 8.2e-5 on the strain at 1000 h (2026-12-15)
    assert abs(a["min_rate_per_s"] / b["min_rate_per_s"] - 1) < 3e-5, (a, b)
    assert abs(a["strain_at_1000h"] / b["strain_at_1000h"] - 1) < 2e-4, (a, b)
    assert b["cycles"] > 1.7 * a["cycles"], (a, b)  # the bound really halved the steps


def test_unloaded_block_one_million_clock_cycles(tmp_path):
    # tests/yade/case_creep_unloaded.py: a free tetrahedron bonded at rest (forces exactly 0),
    # its spheres then moved by ~1e-9 m and held (bond strains ~5e-7, tractions ~1e-2 of s0), 1e6
    # creep cycles of the clock with the default law (recovery on), forces re-evaluated before each
    r = run_yade("tests/yade/case_creep_unloaded.py", tmp_path)
    assert r["bonds"] == 6 and r["energy_at_rest"] == 0.0, r
    assert r["cycles"] == 1000000, r  # really 1e6 cycles, not a reduced count
    # the clock's steps grew to dtMax (1e6 s): 1e12 s of creep time, finite
    assert math.isfinite(r["creep_time_s"]) and r["creep_time_s"] > 0.99e12, r
    assert all(math.isfinite(v) for v in (r["energy_after"], r["max_plastic_disp"], r["mean_s_over_s0"])), r
    # a real elastic energy to drift from (measured 1.04e-8 J, 1.9 x a 1e-6 strain of every bond),
    # at tractions far below the slip resistance (measured 1.4e-2 of s0)
    assert r["energy_before"] > 0.5 * r["energy_scale"] and r["max_bond_stress_over_s0"] < 5e-2, r
    # no drift over the 1e6 cycles: the law's slip at this stress is (1.4e-2)^10 slow, so the
    # energy keeps its start value to round-off (measured -2.5e-15, 2026-12-15), the plastic
    # displacement stays ~1e-23 m (measured 9.7e-24; the perturbation is 1e-9 m), the accumulated
    # slip ~1e-21 (measured 2.9e-21) and the resistance at s0 (recovery may not soften below the
    # annealed state)
    assert abs(r["energy_drift_rel"]) < 1e-12, r
    assert r["max_plastic_disp"] < 1e-18, r
    assert r["mean_s_over_s0"] == 1.0 and r["mean_gamma"] < 1e-15, r
    # with dashpots the same clock relaxes the same energy: only decays, 10 relaxation times -> < 1e-3
    assert r["dashpot_monotone"], r
    assert r["dashpot_energy_end"] < 1e-3 * r["dashpot_energy_start"], r


def test_bad_input_is_refused(tmp_path):
    r = run_yade("tests/yade/case_creep_bad.py", tmp_path)
    for k in ("engine_T_zero", "engine_T_negative", "engine_T_set", "run_T_zero"):
        assert r[k].startswith("ValueError") and "> 0 K" in r[k], (k, r[k])
    for k in ("engine_Q_negative", "run_Q_negative"):
        assert r[k].startswith("ValueError") and "activation energy" in r[k], (k, r[k])
    for k in ("engine_rate_negative", "run_rate_negative"):
        assert r[k].startswith("ValueError") and "rate constant" in r[k], (k, r[k])
    assert r["engine_recovery_negative"].startswith("ValueError") and "recovery rate" in r["engine_recovery_negative"]
    assert r["run_above_strength"].startswith("ValueError") and "would fail at once" in r["run_above_strength"], r
    assert "elastic-only" in r["elastic_bonds"], r



def test_sweeps_recover_norton_exponent_and_activation_energy(tmp_path):
    # every bond with the same law on a single crystal: the analytic limit, n = m p/(m+p) = 5
    # and Q = 276 kJ/mol must come back within 2 % (issue bar). Measured n = 5.0010 +- 0.0009
    # (the -5e-4 .. +1e-4 offsets of the points from the closed form) and Q = 276.00 kJ/mol
    # (exact: the Arrhenius factor is common to every rate, so a temperature only rescales the
    # creep time of an otherwise identical run); asserted at 2e-3
    r = run_yade("tests/yade/case_creep_sweep.py", tmp_path)
    assert abs(r["n"] / r["law_n"] - 1) < 2e-3, r
    assert r["n_stderr"] < 5e-3, r
    assert abs(r["Q_J_per_mol"] / r["law_Q"] - 1) < 2e-3, r
    assert len(r["points"]) == 5, r  # the shared centre point runs once


def test_save_load_continues_a_creep_run_bit_for_bit(tmp_path):
    # O.save / O.load mid-creep (32 spheres, creep slip with hardening and recovery and both
    # dashpots, a creep step every 5 dynamic steps): the loaded run continues bit for bit,
    # bodies, bonds, every bond's creep state and the clock
    r = run_yade("tests/yade/case_creep_save_load.py", tmp_path)
    assert r["bond_count"][0] == r["bond_count"][1] == 182, r  # 10 of the 192 lattice bonds lost to the perturbation
    assert r["states_after_load"] == 182, r  # every bond's creep state came back with the file
    for k in ("pos", "ori", "vel", "bonds", "creep_states", "clock"):
        assert r[k] == 0.0, (k, r)
    # the run really creeps across the save: the clock ran on both sides of it, the bonds
    # hardened, slipped and their dashpots moved
    assert 0 < r["mid"]["cycles"] < r["end"]["cycles"], r
    assert r["end"]["s_over_s0_max"] > 1.01 and r["end"]["gamma_max"] > 1e-5 and r["end"]["viscous_max"] > 0, r


def test_polycrystal_creeps_with_the_law_activation_energy(tmp_path):
    # 100 spheres in 5 Voronoi grains (run_creep grains=, as scripts/creep.py --grains), 160 MPa
    # true stress at 600 C and 625 C to 0.2 % creep strain: the same run with the creep time
    # divided by the Arrhenius factor of the law, cycle for cycle, so the polycrystal's apparent
    # activation energy is the law's Q. Not bit for bit: the servo's early exit (stress within
    # tolerance) can fall one block apart between the two runs; measured 7.1e-5 on the times and
    # 1.7e-5 of the final strain on the strains
    r = run_yade("tests/yade/case_creep_poly.py", tmp_path)
    a, b = r["873.15"], r["898.15"]
    assert a["spheres"] == 100 and a["grain_stats"]["grains_with_spheres"] == 5 and a["bonds"] > 300, a
    assert a["cycles"] == b["cycles"], (a["cycles"], b["cycles"])
    k = b["arrhenius"] / a["arrhenius"]
    t1, t2, e1, e2 = (np.array(v) for v in (a["t"], b["t"], a["e"], b["e"]))
    assert np.abs(t1[1:] / k / t2[1:] - 1).max() < 3e-4
    assert np.abs(e1 - e2).max() < 1e-4 * e1.max()
    # apparent Q from the time to the final strain at the two temperatures
    Qapp = creep.R_GAS * math.log(t1[-1] / t2[-1]) / (1 / 873.15 - 1 / 898.15)
    assert abs(Qapp / 276e3 - 1) < 1e-4, Qapp  # measured -1.1e-5
    # primary creep emerges in the polycrystal too: the rate falls 20x (measured) over the run
    rc = np.array(a["rate_curve"])
    assert rc[1] > 10 * rc[-1], (rc[1], rc[-1])


def test_polycrystal_default_bond_strength_gives_the_600C_tensile_strength(tmp_path):
    # bond breakage at 160 MPa (docs/validation.md "Polycrystal creep: which bonds break"): the
    # single crystal's 270 MPa bond strength gave the 500-sphere polycrystal a specimen strength
    # of 240 MPa (its most loaded bond carries 1.108 x the applied stress at load with the
    # 'dominant' rule, 1.127 x with 'series', the lattice's 0.36 x), so bonds broke from 269 h of a
    # 160 MPa test. The polycrystal's default strength is calibrated so that its first bond breaks
    # at the 600 C Rm band centre, 585 MPa: loaded 1 % below it, it holds and reports its strength
    # (measured 584.6 MPa, -0.07 %, 'dominant'; 584.5 with 'series': the elastic estimate is not
    # exactly linear in the load); 1 % above it, bonds break while loading and the test refuses
    r = run_yade("tests/yade/case_creep_poly_strength.py", tmp_path)
    b = r["below"]
    assert b["bonds"] == 2048 and b["bonds_broken"] == 0 and b["cycles"] == 2, r
    assert abs(b["specimen_strength_Pa"] / r["target_Pa"] - 1) < 3e-3, r
    assert "would fail at once" in r["above_error"], r
    assert 600e6 < r["bond_strength_Pa"] < 720e6, r  # 648 MPa (calibration/params/creep_polycrystal.json; 659 with the series rule)


def test_polycrystal_norton_exponent_and_it_is_the_tensile_solid(tmp_path):
    # tests/yade/case_creep_poly_norton.py: 150 spheres in 8 Voronoi grains (seed 1), the default
    # polycrystal law (calibrated rate constant), bonds unbreakable, constant true stress
    # 130 / 160 / 200 MPa at 600 C, each to 1.2 % creep strain (past the end of primary, 240-1540
    # h), clock bound 6.4e-4 (16 x the default, to stay cheap: about 15 s of CPU; at 3.2e-4 the
    # same seed gives n 4.9778 against 4.9780, so the bound does not enter the bar).
    r = run_yade("tests/yade/case_creep_poly_norton.py", tmp_path)
    # the same solid as scripts/tensile.py --grains: one rule for the polycrystal virtual tests,
    # and bond by bond the same stiffness tensors as tensile.Specimen on the same packing and
    # grains (measured 0.0: the same code path); on the material's 'series' rule the
    # grain-boundary bonds differ by 0.59 of the largest stiffness (so the check can fail)
    s = r["solid"]
    assert s["rule_creep"] == s["rule_tensile"] == s["rule_tensile_default"] == s["rule_virtual_tests"] == "dominant", s
    assert s["same_pairs"] and s["bonds_creep"] == s["bonds_tensile"] > 500 and s["gb_bonds"] > 100, s
    assert s["diff_creep_tensile"] == 0.0, s
    assert s["diff_series_tensile"] > 0.1, s
    # a step 4 x the critical one (as after a burst of bond breaks): refused by a plain O.step,
    # taken by the creep driver at half the critical step, once
    d = r["dt_refusal"]
    assert "exceeds the critical time step" in d["plain_step_error"], d
    assert d["reductions"] == 1 and abs(d["dt_over_critical"] - 0.5) < 1e-12, d
    runs = sorted(r["runs"].values(), key=lambda v: v["stress_MPa"])
    for v in runs:
        assert v["bonds_broken"] == 0 and v["grains_with_spheres"] == 8 and v["rule"] == "dominant", v
        # the minimum is established: the rate changed by -3.1e-3 .. +5.4e-3 over the last tenth
        # of the run (15 runs: 5 seeds x 3 stresses)
        assert abs(v["steadiness"]) < 1e-2, v
    S, R = np.log([v["stress_MPa"] for v in runs]), np.log([v["min_rate"] for v in runs])
    n = np.polyfit(S, R, 1)[0]
    # the law's n = m p/(m+p) = 5 carries over to the polycrystal: 5 seeds of this specimen gave
    # n = 4.967 .. 4.990 (deficit 0.022 +- 0.009, mean +- standard deviation; seed 1, the one run
    # here, 4.978; the 500-sphere specimen: docs/validation.md); bar: deficit within mean + 2
    # standard deviations
    assert abs(n - 5) < 0.04, (n, runs)
    # a power law: the local exponents 130-160 and 160-200 MPa agree (measured 0.007 .. 0.014 apart)
    n1, n2 = (R[1] - R[0]) / (S[1] - S[0]), (R[2] - R[1]) / (S[2] - S[1])
    assert abs(n1 - n2) < 0.03, (n1, n2)


def test_creep_script_default_specimen_is_the_polycrystal(tmp_path):
    # scripts/creep.py with no specimen flag (the issue: "on a polycrystal when available"), a
    # short run (0.5 h of creep, a few cycles): the default specimen is crystal_dem.creep.POLY_SPECIMEN,
    # the 500-sphere, 30-grain polycrystal on which the polycrystal's rate constant and bond
    # strength were calibrated, built as the tensile test's solid; --single-crystal gives the
    # [001] crystal that ./run main runs
    from crystal_dem import polycrystal, reference
    runs = {}
    for name, extra in (("default", ()), ("single", ("--single-crystal",))):
        d = tmp_path / name
        d.mkdir()
        runs[name] = run_yade("scripts/creep.py", d, args=(*extra, "--hours", "0.5", "--no-plot",
                                                           "--out", str(d / "creep.py.json")))
    p, s = runs["default"], runs["single"]
    assert (p["grains"], p["spheres"], p["seed"]) == (creep.POLY_SPECIMEN["grains"], creep.POLY_SPECIMEN["n"], 1), p["grains"]
    assert p["grain_stats"]["grains_with_spheres"] == 30 and p["bonds"] == 2048, p["grain_stats"]
    # the tensile test's solid: the one grain-boundary rule of the polycrystal virtual tests
    # (bond by bond the same stiffness tensors as tensile.Specimen: test_polycrystal_norton_exponent_and_it_is_the_tensile_solid)
    assert p["grain_boundary_rule"] == polycrystal.VIRTUAL_TEST_GB_RULE == "dominant", p["grain_boundary_rule"]
    # and its Young's modulus at the creep load is the polycrystal's: near the Hill average of
    # the 600 C crystal (measured -0.65 %; scripts/tensile.py's 50-grain specimen -0.6 %; the
    # 'series' rule gave -8.8 %, the [001] crystal below +56 %)
    el = reference.load()["elastic"]["ni_600C"]
    hill = polycrystal.hill_average(el["C11"] * 1e9, el["C12"] * 1e9, el["C44"] * 1e9)["hill"]["E"]
    E = p["stress_Pa"] / p["elastic_strain"]
    assert abs(E / hill - 1) < 0.015, (E, hill)
    # the polycrystal's own calibrated law and bond strength (calibration/params/creep_polycrystal.json):
    # the rate constant x 2.193 (fitted on the mean of seeds 1-6), the specimen strength at the 600 C Rm band centre, 585 MPa
    # (fitted on this specimen at this load: measured 585.0000 MPa). The bar is its round-off
    # spread, not 1e-6: the estimate is read where the load servo stops (stress within 1e-4 of
    # the target), and a change of summation order moves that stopping point. Measured
    # 2026-12-15 (calibration/creep_strength_roundoff.py, the same scene with the collider's
    # Verlet margin 0.05 / 0.2 / 1 r instead of YADE's 0.5 r, the bodies' order permuted twice,
    # and -j2): +2.4e-6 (0.05 r and 0.2 r), -4e-10 (1 r), -1.3e-5 and -5.2e-5 (permuted), -j2 in
    # docs/validation.md "Issue 10 checklist"; largest 5.2e-5, so asserted 2e-4 (4 x that, 2 x the
    # servo's tolerance). A real change of the specimen moves it by 1e-3 or more (the 'series'
    # rule 1.7 %, seed 2 -10 %, the bond strength 1:1).
    assert abs(p["law"]["gamma0Dot"] / creep.default_law(polycrystal=True)["gamma0Dot"] - 1) < 1e-12
    assert creep.polycrystal_factor() > 2, creep.polycrystal_factor()
    assert abs(p["tensile_strength_specimen_Pa"] / 585e6 - 1) < 2e-4, p["tensile_strength_specimen_Pa"]
    assert p["max_strain_increment"] == creep.DEFAULT_MAX_STRAIN_INCREMENT["polycrystal"], p["max_strain_increment"]
    assert p["cycles"] >= 2 and p["final_strain"] > 0, p["cycles"]
    # --single-crystal: the [001] crystal of 108 spheres, the single crystal's law and clock bound
    assert s["grains"] is None and s["spheres"] == 108 and s["axis"] == [0.0, 0.0, 1.0], s["spheres"]
    assert abs(s["law"]["gamma0Dot"] / creep.default_law()["gamma0Dot"] - 1) < 1e-12
    assert s["max_strain_increment"] == creep.DEFAULT_MAX_STRAIN_INCREMENT["single_crystal"] == 4e-5
    assert s["stress_Pa"] / s["elastic_strain"] > 1.3 * hill  # a [001] crystal of this lattice, not the polycrystal


def test_polycrystal_time_scaling_convergence(tmp_path):
    # tests/yade/case_creep_poly_timestep.py: 150 spheres in 8 Voronoi grains (seed 1), the default
    # polycrystal law, bonds unbreakable, constant true stress 160 MPa at 600 C, to 1.2 % creep
    # strain, clock bound 1.28e-3, 6.4e-4, 3.2e-4. Measured against 3.2e-4: minimum rate -6.1e-4
    # and +2.0e-5, strain at 100 h (primary) +1.15e-2 and +7.1e-4, at 300 h +1.0e-2 and +3.2e-4,
    # time to 1 % -9.1e-3 and -7.2e-4 (2.2, 4.1, 9.2 s of CPU)
    r = run_yade("tests/yade/case_creep_poly_timestep.py", tmp_path)
    a, b, c = (r["runs"][k] for k in ("0.00128", "0.00064", "0.00032"))
    for v in (a, b, c):
        assert v["bonds_broken"] == 0 and not v["nan"], v
        # primary then secondary within the run: the end of primary (540-560 h) well before its end (2030-2040 h)
        assert 0 < v["end_of_primary_s"] < 0.5 * v["creep_time_s"], v
    # the bound really halved the steps (measured 77, 129, 254 cycles: x1.68, x1.97; at the coarsest
    # bound the clock's other limit, at most twice the last step, takes some steps)
    assert b["cycles"] > 1.5 * a["cycles"] and c["cycles"] > 1.8 * b["cycles"], (a["cycles"], b["cycles"], c["cycles"])
    # halving the bound from 6.4e-4 changes the minimum rate by less than 6e-4, below the 500-sphere
    # default specimen's documented 1.1e-3 (docs/validation.md "The polycrystal as the default
    # specimen"). The bar is the noise of the estimator, not the clock: the minimum of this flat
    # curve (its time moves between 1536 and 1693 h) measured at bounds 1.28e-3 ... 8e-5 with the
    # rate constant on the mean of six seeds (lead, 2026-12-15) is 1.00170, 1.00229, 1.00200,
    # 1.00202, 1.00217e-9 1/s: no trend, spread 5.9e-4, b/c +2.9e-4 (with the single-seed constant
    # +4.6e-5, before the Verlet default +2.0e-5). The inelastic strain's minimum rate is smoother
    # (1.00861-1.00869e-9 over the same five bounds) and keeps the tight bar below.
    assert abs(b["min_rate"] / c["min_rate"] - 1) < 6e-4, (b["min_rate"], c["min_rate"])
    assert abs(b["inelastic_min_rate"] / c["inelastic_min_rate"] - 1) < 1e-4, (b, c)
    # the strain curve converges: the second halving changes it much less than the first
    # (measured 15 x less at 100 h, 30 x at 300 h; first order, as the single crystal's primary
    # strain, would be 2 x: the coarse bound also leaves a larger servo error, 8.8e-4 of the stress
    # on average against 5.0e-4 and 2.5e-4), and at 6.4e-4 the strain in primary and the time to
    # 1 % are within 1.5e-3 of the finest
    for h in ("100", "300"):
        d1 = a["strain_at"][h] - b["strain_at"][h]
        d2 = b["strain_at"][h] - c["strain_at"][h]
        assert abs(d2) < 0.25 * abs(d1), (h, d1, d2)
        assert abs(b["strain_at"][h] / c["strain_at"][h] - 1) < 1.5e-3, (h, b["strain_at"], c["strain_at"])
    assert abs(b["time_to_1pct_s"] / c["time_to_1pct_s"] - 1) < 1.5e-3, (b["time_to_1pct_s"], c["time_to_1pct_s"])
