# The offset of the bonded single crystal's minimum creep rate from the law's closed form
# (issue 10; docs/validation.md "Creep", the offset). The [001] single crystal under a constant
# true stress, every bond at the applied stress: the closed form is exact for the law, and the
# mean inelastic strain the clock moves the bonds by (the sum of AnisoBondCreep.strainIncrement)
# creeps at it, while the cell's total strain also carries the change of the specimen's elastic
# strain as the creep deforms the bond network (its stiffness is that of the formation geometry).
# Prints, per stress and clock bound, the minimum rate of the total and of the inelastic strain
# against the closed form, and the elastic strain, whose ratio to the offset must be constant if
# the offset is the elastic strain's drift (it scales with the stress, not with the clock).
#   scripts/yade calibration/creep_offset.py [--stresses 120,160,200] [--incs 8e-5,4e-5] [--cells 2]
#        [--max-strain 0.02] [--out results/creep_offset.json]
import argparse
import json
import os
import sys

import numpy as np

from crystal_dem import creep, reference

ROOT = reference.REPO_ROOT
argv = sys.argv[1:] if sys.argv and sys.argv[0].endswith(".py") else sys.argv
ap = argparse.ArgumentParser(prog="creep_offset.py")
ap.add_argument("--stresses", default="120,160,200", help="MPa")
ap.add_argument("--incs", default="8e-5,4e-5", help="maxStrainIncrement values (at the middle stress)")
ap.add_argument("--cells", type=int, default=2)
ap.add_argument("--max-strain", type=float, default=0.02)
ap.add_argument("--out", default=os.path.join(ROOT, "results", "creep_offset.json"))
args = ap.parse_args(argv)

law = creep.default_law()
S = [float(v) for v in args.stresses.split(",")]
incs = [float(v) for v in args.incs.split(",")]
runs = []
for sig, inc in [(s, incs[0]) for s in S] + [(S[len(S) // 2], i) for i in incs[1:]]:
    r = creep.run_creep(stress=sig * 1e6, law=law, cells=args.cells, mode="true", hours=1e12, max_strain=args.max_strain,
                        max_strain_increment=inc, progress=lambda m: None)
    cf = r["closed_form_min_rate_per_s"]
    t, e = (np.asarray(v) for v in r["curve"])
    ep = np.asarray(r["inelastic_curve"])
    # the elastic strain's drift (total minus inelastic) against the inelastic strain, fitted over
    # the secondary stage (the last half of the run)
    half = ep >= 0.5 * ep[-1]
    slope = float(np.polyfit(ep[half], (e - ep)[half], 1)[0])
    row = dict(stress_MPa=sig, inc=inc, cycles=r["cycles"], wall_s=r["wall_s"], closed_form=cf,
               total_min_rate=r["min_rate_per_s"], total_vs_closed=r["min_rate_per_s"] / cf - 1,
               inelastic_min_rate=r["inelastic"]["min_rate_per_s"], inelastic_vs_closed=r["inelastic"]["min_rate_per_s"] / cf - 1,
               elastic_strain=r["elastic_strain"], elastic_drift_per_inelastic=slope,
               drift_over_elastic_strain=slope / r["elastic_strain"], servo_error_max=r["servo_error_max"])
    runs.append(row)
    print(f"{sig:g} MPa, inc {inc:g}: total {row['total_vs_closed']:+.2e}, inelastic {row['inelastic_vs_closed']:+.2e} vs closed form; "
          f"elastic strain {row['elastic_strain']:.3e}, d(elastic)/d(inelastic) {slope:+.3e} "
          f"({row['drift_over_elastic_strain']:+.3f} x elastic strain); {r['cycles']} cycles, {r['wall_s']:.0f} s", flush=True)
os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
json.dump(dict(runs=runs, cells=args.cells, max_strain=args.max_strain), open(args.out, "w"), indent=1)
print(f"wrote {args.out}")
