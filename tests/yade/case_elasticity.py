# Elasticity virtual test: affine bound, volumetric term, predictor, invariance, linearity,
# seeds, and the calibrated Ni 600 C target. Measures only; tests/test_elasticity.py judges.
import json
import os

import numpy as np
from common import write

from crystal_dem import calibrate, cubic, packing, reference, rve

N = int(os.environ.get("CASE_N", "1000"))
quiet = lambda *a: None
out = {}


def constants(params, tol=1e-4, seed=1, orientation=(1, 0, 0, 0), amp=1e-5, n=N):
    r = rve.RVE(params, n=n, seed=seed, orientation=orientation, log=quiet)
    C, Ca, _ = r.stiffness(amp=amp, tol=tol, progress=False)
    rho = rve.ys.bond_density()
    return r, C, Ca, r.crystal_constants(C), r.crystal_constants(Ca), rho


# 1. affine bound: pairwise bonds alone never give C12 > C44 (imposed incl. hard Zener, emergent)
bound = []
for p in [dict(C11=221e9, C12=145e9, C44=102e9), dict(C11=221e9, C12=61e9, C44=40e9), dict(C11=221e9, C12=191e9, C44=120e9),
          dict(C11=46e9, C12=0.0, C44=141e9), dict(C11=221e9, C12=0.0, C44=102e9, formulation="emergent", aspectN=10, aspectS=10)]:
    _, _, _, _, a, _ = constants(p, tol=None, n=500)
    bound.append((a["C12"] - a["C44"]) / a["C11"])
out["affine_bound_C12_minus_C44_over_C11"] = bound

# 2. the volumetric term adds exactly lambda_v to C11 and C12 (affine), nothing to C44
base = dict(C11=46e9, C12=0.0, C44=141e9)
_, _, _, _, a0, rho = constants(base, tol=None, n=500)
_, _, _, _, a1, _ = constants(dict(base, lambdaV=100e9), tol=None, n=500)
out["vol_dC11"] = (a1["C11"] - a0["C11"]) / 100e9
out["vol_dC12"] = (a1["C12"] - a0["C12"]) / 100e9
out["vol_dC44"] = (a1["C44"] - a0["C44"]) / 100e9
# 3. closed-form affine predictor against the DEM affine response, same packing
pred = calibrate.affine_imposed([46e9, 0.0, 141e9], rho, 100e9)
out["predictor_err"] = [float(a1[k] / v - 1) for k, v in zip(("C11", "C12", "C44"), pred)]

# 4.-7. calibrated Ni 600 C parameters, relaxed
params = json.load(open(os.path.join(reference.REPO_ROOT, "calibration", "params", "ni_600C_imposed.json")))
target = np.array(reference.elastic_target("ni_600C")) * 1e9
# seed 1 is one of the packings the parameters were calibrated on (in-sample), seed 4 is not
# (held out); record what the parameter file says so the test can check the labels
out["calibration"] = dict(seeds=params.get("seeds"), n=params.get("n"), packing=params.get("packing"),
                          packing_now=packing.ALGORITHM)
rI, CI, _, cI, _, _ = constants(params, seed=1)
out["target_err_seed1"] = [float(cI[k] / t - 1) for k, t in zip(("C11", "C12", "C44"), target)]
out["noncubic_seed1"] = cI["noncubic"]
_, _, _, c4, _, _ = constants(params, seed=4)  # held out: not used by the calibration (seeds 1-3)
out["target_err_seed4"] = [float(c4[k] / t - 1) for k, t in zip(("C11", "C12", "C44"), target)]
out["seed_diff"] = [float(c4[k] / cI[k] - 1) for k in ("C11", "C12", "C44")]
# rotation: crystal orientation Q gives the stiffness rotated by Q
q = np.array([0.8, 0.3, -0.4, 0.33]); q /= np.linalg.norm(q)
rQ, CQ, _, cQ, _, _ = constants(params, seed=1, orientation=tuple(q))
Q = cubic.quat_to_matrix(*q)
CIrot = cubic.rotate_voigt(0.5 * (CI + CI.T), Q)
out["rotation_6x6_diff"] = float(np.linalg.norm(0.5 * (CQ + CQ.T) - CIrot) / np.linalg.norm(CIrot))
out["rotation_const_diff"] = [float(cQ[k] / cI[k] - 1) for k in ("C11", "C12", "C44")]
# linearity: half the strain amplitude, same constants
_, _, _, ch, _, _ = constants(params, seed=1, amp=5e-6, tol=1e-6)
_, _, _, cf, _, _ = constants(params, seed=1, amp=1e-5, tol=1e-6)
out["linearity_diff"] = [float(ch[k] / cf[k] - 1) for k in ("C11", "C12", "C44")]
write(out)
