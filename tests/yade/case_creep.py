# Creep clock in YADE (issue 10): a periodic [001] FCC single crystal (32 spheres) under a
# constant true stress of 160 MPa at 600 C, every bond carrying the default creep law. Every
# bond sees the applied stress, so the minimum creep rate has a closed form (the analytic
# limit of the law): the run is judged against it, at two creep clock bounds
# (maxStrainIncrement 8e-5 and half of it; run to 1.2 % creep strain, about 5 time constants of
# the approach to the steady state past the end of primary) for the time-scaling convergence.
import time

from common import *
from crystal_dem import creep

out = {}
law = creep.default_law()
for inc in (8e-5, 4e-5):
    t0 = time.time()
    r = creep.run_creep(stress=160e6, law=law, cells=2, mode="true", hours=1e9, max_strain=0.012,
                        max_strain_increment=inc, progress=lambda m: None)
    k = f"{inc:g}"
    out[k] = {key: r[key] for key in ("min_rate_per_s", "end_of_primary_s", "end_of_primary_strain", "cycles", "creep_time_s",
                                       "servo_error_max", "servo_error_mean", "closed_form_min_rate_per_s", "final_strain",
                                       "elastic_strain", "tensile_strength_specimen_Pa", "bonds")}
    t, e = r["curve"]
    out[k]["strain_at_1000h"] = float(np.interp(1000 * 3600.0, t, e))
    out[k]["inelastic_min_rate_per_s"] = r["inelastic"]["min_rate_per_s"]  # the mean inelastic strain's rate
    out[k]["wall_s"] = time.time() - t0
    out[k]["nan"] = bool(not np.all(np.isfinite(e)))
    print(k, out[k], flush=True)
write(out)
