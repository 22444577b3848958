"""Elasticity virtual test (issue: elasticity and calibration)."""
import numpy as np


def test_elasticity_rve(yade):
    r = yade("tests/yade/case_elasticity.py", timeout=1800)
    # pairwise bonds under affine strain: C12 - C44 <= 0 always (docs/theory.md, "The affine bound on the Cauchy pressure")
    assert all(b < 0 for b in r["affine_bound_C12_minus_C44_over_C11"]), r
    # the many-body term adds lambda_v (times sum V_i / V = 1) to C11 and C12 only
    assert abs(r["vol_dC11"] - 1) < 2e-3 and abs(r["vol_dC12"] - 1) < 2e-3, r
    assert abs(r["vol_dC44"]) < 2e-3, r
    # closed-form affine predictor vs the DEM affine response (fabric not exactly isotropic)
    assert max(abs(e) for e in r["predictor_err"]) < 0.03, r
    # calibrated Ni 600 C: seed 1 is in-sample (one of the calibration packings), seed 4 held
    # out; check that the parameter file says so, for packings of the current generator
    cal = r["calibration"]
    assert 1 in cal["seeds"] and 4 not in cal["seeds"] and cal["n"] == 1000, cal
    assert cal["packing"] == cal["packing_now"], cal
    # within 2 % on both (the seed scatter at 1000 spheres is 0.3-0.8 %, docs/validation.md)
    assert max(abs(e) for e in r["target_err_seed1"]) < 0.02, r
    assert max(abs(e) for e in r["target_err_seed4"]) < 0.02, r
    assert r["noncubic_seed1"] < 0.02, r
    # two packings agree within the seed scatter: measured std over 5 seeds at 1000 spheres
    # is 0.4/0.5/0.4 % (C11/C12/C44; 0.6/0.8/0.3 % with the previous packing generator,
    # docs/validation.md); 3 sigma of a difference with the larger std: 3 sqrt(2) 0.8 % ~ 3.4 %
    assert max(abs(e) for e in r["seed_diff"]) < 0.034, r
    # orientation Q rotates the 6x6 stiffness by Q, within the packing's statistical anisotropy
    # (the fabric stays put while the crystal turns): measured 1.9 % on seed 1, whose non-cubic
    # remainder is 1.2 % (1.0 % with the previous packing generator, remainder 0.5 %); an
    # orientation that were ignored gives 30 %
    assert r["rotation_6x6_diff"] < 0.03, r
    assert max(abs(e) for e in r["rotation_const_diff"]) < 0.015, r
    # linear response: half the strain gives the same constants
    assert max(abs(e) for e in r["linearity_diff"]) < 1e-4, r
