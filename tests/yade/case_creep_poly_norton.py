# Polycrystal Norton exponent (issue 10) and the polycrystal being the tensile test's solid.
# 1. A small periodic polycrystal (run_creep grains=, as scripts/creep.py --grains: the calibrated
#    polycrystal rate constant, the same grain-boundary rule as tensile.py), constant true stress
#    at 600 C, bonds unbreakable (the creep of the intact network, as the sweep of
#    docs/validation.md), each stress run to 1.2 % creep strain, past the end of primary, so the
#    last rate is the minimum; tests/test_creep.py fits n from the minimum rates.
# 2. The same packing and grains built by crystal_dem.creep.build_polycrystal and by
#    crystal_dem.tensile.Specimen (tensile.py --grains): their bonds' stiffness tensors, bond by
#    bond, and the grain-boundary rules; the same comparison with the creep specimen built on the
#    material's 'series' rule shows the check can fail. And the creep driver's answer to a step
#    the guard refuses (StressServo.step, as after a burst of breaks): half the new critical step.
# Settings can be overridden through the environment (the measurement of the bar's spread,
# docs/validation.md): CASE_N, CASE_GRAINS, CASE_SEEDS, CASE_STRESSES, CASE_BOUND, CASE_STRAIN, CASE_SOLID.
import json
import os
import time

import numpy as np

from common import *
from crystal_dem import creep, polycrystal, reference
from crystal_dem import yadescene as ys

N = int(os.environ.get("CASE_N", 150))
G = int(os.environ.get("CASE_GRAINS", 8))
SEEDS = [int(s) for s in os.environ.get("CASE_SEEDS", "1").split(",")]
STRESSES = [float(s) for s in os.environ.get("CASE_STRESSES", "130,160,200").split(",") if s.strip()]
BOUND = float(os.environ.get("CASE_BOUND", 6.4e-4))
STRAIN = float(os.environ.get("CASE_STRAIN", 0.012))
out = dict(n=N, grains=G, seeds=SEEDS, stresses_MPa=STRESSES, bound=BOUND, max_strain=STRAIN, runs={})
law = creep.default_law(polycrystal=True)
for seed in SEEDS:
    for s in STRESSES:
        t0, c0 = time.time(), time.process_time()
        r = creep.run_creep(stress=s * 1e6, law=law, mode="true", hours=1e12, max_strain=STRAIN, max_strain_increment=BOUND,
                            tensile_strength=1e12, grains=G, n=N, seed=seed, progress=lambda m: None)
        t, e = (np.asarray(v) for v in r["curve"])
        tg = np.linspace(0.8 * t[-1], t[-1], 3)
        eg = np.interp(tg, t, e)
        out["runs"][f"{seed}_{s:g}"] = dict(
            seed=seed, stress_MPa=s, min_rate=r["min_rate_per_s"], inelastic_min_rate=r["inelastic"]["min_rate_per_s"],
            min_rate_time_s=r["min_rate_time_s"], end_of_primary_s=r["end_of_primary_s"], creep_time_s=r["creep_time_s"],
            steadiness=float((eg[2] - eg[1]) / (eg[1] - eg[0]) - 1), cycles=r["cycles"], bonds=r["bonds"],
            bonds_broken=r["bonds_broken"], servo_error_max=r["servo_error_max"], rule=r["grain_boundary_rule"],
            grains_with_spheres=r["grain_stats"]["grains_with_spheres"], wall_s=time.time() - t0,
            cpu_s=time.process_time() - c0)
        print(seed, s, r["min_rate_per_s"], r["cycles"], time.time() - t0, flush=True)

if os.environ.get("CASE_SOLID", "1") == "1":
    from crystal_dem import packing, tensile
    from yade import O, Quaternion

    def stiffnesses():
        return {(i.id1, i.id2): np.array([[i.phys.stiffness[a, b] for b in range(3)] for a in range(3)])
                for i in O.interactions if i.isReal and i.phys.bonded}

    contact = json.load(open(os.path.join(reference.REPO_ROOT, "calibration", "params", "ni_600C_imposed.json")))
    n, seed = N, SEEDS[0]
    creep.build_polycrystal(n, G, seed, law=law, tensile_strength=1e12)
    K_creep, rule_creep = stiffnesses(), str(O.materials[0].grainBoundaryRule)
    gb = {k for k in K_creep if O.interactions[k[0], k[1]].phys.misorientation > np.degrees(1e-6)}
    # a step above the critical one (as after a burst of bond breaks) is refused by the guard;
    # the creep driver's step lowers O.dt to half the critical step and goes on
    crit = ys.guard().computeCriticalDt()
    O.dt = 4 * crit
    servo = creep.StressServo(modulus=150e9)
    servo.step()
    out["dt_refusal"] = dict(reductions=servo.dt_reductions, dt_over_critical=O.dt / ys.guard().criticalDt)
    O.dt = 4 * crit
    out["dt_refusal"]["plain_step_error"] = errtext(O.step)
    creep.build_polycrystal(n, G, seed, law=law, tensile_strength=1e12, gb_rule="series")
    K_series = stiffnesses()
    pos, radii, box = packing.random_packing(n, seed=seed, radius=1e-3)
    pc = polycrystal.voronoi_grains(pos, box, n_grains=G, seed=seed, radii=radii)
    spec = tensile.Specimen(NI600, dict(tau0=100e6), kind="packing", n=n, seed=seed, contact=contact,
                            orientations=[Quaternion(*map(float, q)) for q in pc.quats])
    K_tens = stiffnesses()
    scale = max(np.abs(K).max() for K in K_tens.values())

    def diff(Ka, Kb):
        if set(Ka) != set(Kb):
            return None
        return float(max(np.abs(Ka[k] - Kb[k]).max() for k in Ka) / scale)

    out["solid"] = dict(rule_creep=rule_creep, rule_tensile=spec.gb_rule, rule_tensile_default=tensile.DEFAULT_GB_RULE,
                        rule_virtual_tests=polycrystal.VIRTUAL_TEST_GB_RULE, bonds_creep=len(K_creep), bonds_tensile=len(K_tens),
                        gb_bonds=len(gb), same_pairs=set(K_creep) == set(K_tens), diff_creep_tensile=diff(K_creep, K_tens),
                        diff_series_tensile=diff(K_series, K_tens))
    print(out["solid"], flush=True)
write(out)
