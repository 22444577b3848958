# Polycrystal elasticity (issue 9.2) and grain-boundary bonds (9.1): a periodic RVE of
# Voronoi grains with the single-crystal calibration of Ni at 600 C. Measures only;
# tests/test_yade_poly.py judges.
import json
import os

import numpy as np
from common import write

from crystal_dem import packing, polycrystal, reference, rve

N = int(os.environ.get("CASE_N", "1000"))
GRAINS = int(os.environ.get("CASE_GRAINS", "50"))
RULE = os.environ.get("CASE_RULE", "dominant")
quiet = lambda *a: None
out = dict(n=N, grains=GRAINS)
params = json.load(open(os.path.join(reference.REPO_ROOT, "calibration", "params", "ni_600C_imposed.json")))
target = np.array(reference.elastic_target("ni_600C")) * 1e9
out["bounds"] = polycrystal.hill_average(*target)
pos, radii, box = packing.random_packing(N, seed=1)
pcx = polycrystal.voronoi_grains(pos, box, n_grains=GRAINS, seed=1, radii=radii)
out["stats"] = pcx.stats()


def run(rule, tol):
    r = rve.RVE(dict(params, grainBoundaryRule=rule), n=N, seed=1, orientations=pcx.quats, log=quiet)
    C, Ca, steps = r.stiffness(tol=tol, progress=False)
    return r, r.isotropic_constants(C), r.isotropic_constants(Ca), steps


# 1. relaxed, the model's rule
r, iso, aff, steps = run(RULE, 1e-4)
out["rule"] = RULE
out["relaxed"] = {k: iso[k] for k in ("K", "G", "E", "nu", "anisotropy")}
out["affine"] = {k: aff[k] for k in ("K", "G", "E")}
out["steps"] = steps
# the exact linear relaxation of the same network (crystal_dem.network, independent of the
# engine's damped dynamics): how far the engine's relaxation stops from the exact one
from crystal_dem import network
net = network.Network(N, seed=1)
Cx, Cxa = net.stiffness(dict(params, grainBoundaryRule=RULE), pcx.quats)
out["exact"] = {k: polycrystal.isotropic_projection(Cx)[k] for k in ("K", "G", "E", "anisotropy")}
out["exact_affine"] = {k: polycrystal.isotropic_projection(Cxa)[k] for k in ("K", "G", "E")}
# 2. per-bond misorientation against the builder's (an independent numpy/scipy computation)
bonds = rve.ys.bonds()
ids = np.array([(i.id1, i.id2) for i in bonds])
mis = np.array([i.phys.misorientation for i in bonds])
ref = polycrystal.misorientation(pcx.quats[ids[:, 0]], pcx.quats[ids[:, 1]])
gb = pcx.grain[ids[:, 0]] != pcx.grain[ids[:, 1]]
out["misorientation_max_diff_deg"] = float(np.abs(mis - ref).max())
out["misorientation_in_grain_max_deg"] = float(mis[~gb].max())
out["misorientation_gb_min_deg"] = float(mis[gb].min())
out["gb_fraction"] = float(gb.mean())
# 3. the series rule, affine only (the diagnosis: it lowers K even before relaxation)
_, _, aff_s, _ = run("series", None)
out["series_affine"] = {k: aff_s[k] for k in ("K", "G", "E")}
# single-crystal affine K of the same packing and parameters (orientation-free: the
# assembly's affine K does not depend on the crystal orientation)
r1 = rve.RVE(params, n=N, seed=1, log=quiet)
_, Ca1, _ = r1.stiffness(tol=None, progress=False)
out["single_affine_K"] = rve.RVE.isotropic_constants(r1, Ca1)["K"]

# 4. grain-boundary strength factor: strengths and tau0 of boundary bonds only
from yade import O
from crystal_dem import yadescene as ys
O.reset()
O.periodic = True
O.cell.setBox(box, box, box)
mat = O.materials.append(ys.material(params["C11"], params["C12"], params["C44"], tau0=100e6, hardening="voce",
                                     h0=1e9, tauSat=200e6, tensileStrength=1e9, bendingStrength=2e9,
                                     twistingStrength=3e9, grainBoundaryStrength=0.4))
from yade import utils, Quaternion
for p, rr, q in zip(pos, radii, pcx.quats):
    b = utils.sphere(tuple(p), rr, material=mat)
    b.state.ori = Quaternion(*[float(v) for v in q])
    O.bodies.append(b)
O.engines = ys.engines(detection=1.05)
O.dt = 1e-12
ys.bond_now()
st = {True: [], False: []}
for i in ys.bonds():
    g = bool(pcx.grain[i.id1] != pcx.grain[i.id2])
    st[g].append([i.phys.strengths[0], i.phys.strengths[1], i.phys.strengths[2], i.phys.hardeningParams[0],
                  i.phys.hardeningParams[1], i.phys.hardeningParams[2], i.phys.tauC])
out["strengths_in_grain"] = np.unique(np.array(st[False]), axis=0).tolist()
out["strengths_boundary"] = np.unique(np.array(st[True]), axis=0).tolist()
# a bad factor is refused
try:
    ys.material(221e9, 145e9, 102e9, grainBoundaryStrength=0.0)
    out["bad_factor_error"] = ""
except Exception as e:
    out["bad_factor_error"] = f"{type(e).__name__}: {e}"
try:
    ys.material(221e9, 145e9, 102e9, grainBoundaryRule="reuss")
    out["bad_rule_error"] = ""
except Exception as e:
    out["bad_rule_error"] = f"{type(e).__name__}: {e}"
write(out)
