# Creep clock error against its step bound (issue 10): the [001] single crystal at 600 C /
# 160 MPa (true stress, default law) run to a fixed creep strain with maxStrainIncrement
# halved from --coarse down to --fine; the minimum creep rate and the creep strain at a
# fixed time against the finest run (and the rate against the law's closed form), with the
# wall time of each: a speed-against-error plot.
#   scripts/yade calibration/creep_timestep.py [--cells 2] [--levels 6] [--coarse 3.2e-4]
#        [--max-strain 0.008] [--out results/creep_timestep.json] [--plot docs/figures/creep_timestep.png]
import argparse
import json
import os
import sys
import time

import numpy as np

from crystal_dem import creep, reference

ROOT = reference.REPO_ROOT
argv = sys.argv[1:] if sys.argv and sys.argv[0].endswith(".py") else sys.argv
ap = argparse.ArgumentParser(prog="creep_timestep.py")
ap.add_argument("--cells", type=int, default=2)
ap.add_argument("--levels", type=int, default=6)
ap.add_argument("--coarse", type=float, default=3.2e-4)
ap.add_argument("--max-strain", type=float, default=0.012)
ap.add_argument("--hours-at", type=float, default=300.0, help="time of the strain comparison [h] (in primary creep)")
ap.add_argument("--out", default=os.path.join(ROOT, "results", "creep_timestep.json"))
ap.add_argument("--plot", default=os.path.join(ROOT, "docs", "figures", "creep_timestep.png"))
args = ap.parse_args(argv)

law = creep.default_law()
closed = creep.steady_rate_single_crystal(law, 160e6)
runs = []
for k in range(args.levels):
    inc = args.coarse / 2 ** k
    t0 = time.time()
    r = creep.run_creep(stress=160e6, law=law, cells=args.cells, mode="true", hours=1e9, max_strain=args.max_strain,
                        max_strain_increment=inc, progress=lambda m: None)
    t, e = r["curve"]
    runs.append(dict(inc=inc, wall_s=time.time() - t0, cycles=r["cycles"], min_rate=r["min_rate_per_s"],
                     strain_at=float(np.interp(args.hours_at * 3600, t, e)), end_of_primary_s=r["end_of_primary_s"],
                     servo_error_max=r["servo_error_max"]))
    print(f"maxStrainIncrement {inc:.3g}: {r['cycles']} cycles, {runs[-1]['wall_s']:.1f} s, min rate {r['min_rate_per_s']:.5e} "
          f"(closed form {closed:.5e}), strain at {args.hours_at:g} h {runs[-1]['strain_at']:.6e}", flush=True)
ref = runs[-1]
for r in runs:
    r["min_rate_err_vs_finest"] = r["min_rate"] / ref["min_rate"] - 1
    r["min_rate_err_vs_closed_form"] = r["min_rate"] / closed - 1
    r["strain_err_vs_finest"] = r["strain_at"] / ref["strain_at"] - 1
os.makedirs(os.path.dirname(args.out), exist_ok=True)
json.dump(dict(runs=runs, closed_form_min_rate=closed, cells=args.cells, hours_at=args.hours_at), open(args.out, "w"), indent=1)
print(f"wrote {args.out}")
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
fig, ax = plt.subplots(figsize=(6.5, 4.5))
w = [r["wall_s"] for r in runs]
ax.loglog(w, [max(abs(r["min_rate_err_vs_closed_form"]), 1e-6) for r in runs], "o-", label="minimum rate vs closed form")
ax.loglog(w[:-1], [max(abs(r["min_rate_err_vs_finest"]), 1e-7) for r in runs[:-1]], "^-", label="minimum rate vs finest")
ax.loglog(w[:-1], [max(abs(r["strain_err_vs_finest"]), 1e-7) for r in runs[:-1]], "s-", label=f"strain at {args.hours_at:g} h vs finest")
for r in runs:
    ax.annotate(f"{r['inc']:.2g}", (r["wall_s"], max(abs(r["min_rate_err_vs_closed_form"]), 1e-6)), fontsize=7)
ax.set_xlabel("wall time [s] (to %.1f %% creep strain, %d spheres)" % (args.max_strain * 100, 4 * args.cells ** 3))
ax.set_ylabel("relative error")
ax.set_title("creep clock: error against speed (labels: maxStrainIncrement)")
ax.legend()
fig.tight_layout()
fig.savefig(args.plot, dpi=120)
print(f"wrote {args.plot}")
