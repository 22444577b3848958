# Time-scaling convergence of the creep clock on a polycrystal (issue 10 test: "halving dt_creep
# changes the minimum creep rate by less than the documented error"). A small periodic
# polycrystal (150 spheres, 8 Voronoi grains, seed 1; run_creep grains=, as scripts/creep.py, the
# calibrated polycrystal law and the tensile test's grain-boundary rule), constant true stress
# 160 MPa at 600 C, bonds unbreakable (the clock's own error, without the break cascade whose
# round-off sensitivity would hide it), to 1.2 % creep strain (past the end of primary), at three
# clock bounds, each half the one before; tests/test_creep.py judges the convergence.
# Settings can be overridden through the environment: CASE_N, CASE_GRAINS, CASE_SEED, CASE_BOUNDS, CASE_STRAIN.
import os
import time

import numpy as np

from common import *
from crystal_dem import creep

N = int(os.environ.get("CASE_N", 150))
G = int(os.environ.get("CASE_GRAINS", 8))
SEED = int(os.environ.get("CASE_SEED", 1))
BOUNDS = [float(b) for b in os.environ.get("CASE_BOUNDS", "1.28e-3,6.4e-4,3.2e-4").split(",")]
STRAIN = float(os.environ.get("CASE_STRAIN", 0.012))
HOURS_AT = (100.0, 300.0, 1000.0)
law = creep.default_law(polycrystal=True)
out = dict(n=N, grains=G, seed=SEED, bounds=BOUNDS, max_strain=STRAIN, hours_at=HOURS_AT, runs={})
for b in BOUNDS:
    t0, c0 = time.time(), time.process_time()
    r = creep.run_creep(stress=160e6, law=law, mode="true", hours=1e12, max_strain=STRAIN, max_strain_increment=b,
                        tensile_strength=1e12, grains=G, n=N, seed=SEED, progress=lambda m: None)
    t, e = (np.asarray(v) for v in r["curve"])
    out["runs"][f"{b:g}"] = dict(
        bound=b, min_rate=r["min_rate_per_s"], inelastic_min_rate=r["inelastic"]["min_rate_per_s"],
        min_rate_time_s=r["min_rate_time_s"], end_of_primary_s=r["end_of_primary_s"], creep_time_s=r["creep_time_s"],
        strain_at={f"{h:g}": float(np.interp(h * 3600, t, e)) for h in HOURS_AT},
        time_to_1pct_s=float(np.interp(0.01, e, t)), cycles=r["cycles"], bonds_broken=r["bonds_broken"],
        servo_error_max=r["servo_error_max"], servo_error_mean=r["servo_error_mean"], nan=not np.all(np.isfinite(e)),
        wall_s=time.time() - t0, cpu_s=time.process_time() - c0)
    print(b, r["min_rate_per_s"], r["cycles"], time.process_time() - c0, flush=True)
write(out)
