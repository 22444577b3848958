# Cost of the tensile virtual test, measured on a short run and extrapolated (issue 9 speed goal:
# 10,000 spheres, 50 grains, 0.45 strain in under 15 minutes on the 2-core machine).
#   scripts/yade -j1 calibration/tensile_cost.py [--n 10000] [--seed 11] [--grains 50] [--dstrain 1.6e-5] [--strain 0.006]
# Runs scripts/tensile.py's procedure (crystal_dem.tensile, ni_rt, the plastic parameter file,
# rule dominant, no re-forming) to --strain (past yield, so most bonds are in the slip check),
# and prints CPU and wall seconds per step, the slipping fraction at the end, and the
# extrapolation to 0.45 engineering strain at the same increment per step:
# steps = ln(1.45) / dstrain. Writes results/tensile_cost-<n>.json.
import argparse
import json
import math
import os
import sys
import time

import numpy as np

from crystal_dem import packing, polycrystal, reference, tensile

ROOT = reference.REPO_ROOT
argv = sys.argv[1:] if sys.argv and sys.argv[0].endswith(".py") else sys.argv
ap = argparse.ArgumentParser(prog="tensile_cost.py")
ap.add_argument("--n", type=int, default=10000)
ap.add_argument("--seed", type=int, default=11)
ap.add_argument("--grains", type=int, default=50)
ap.add_argument("--material", default="ni_rt")
ap.add_argument("--dstrain", type=float, default=1.6e-5)
ap.add_argument("--strain", type=float, default=0.006)
a = ap.parse_args(argv)
from yade import Quaternion  # noqa: E402

t_setup = time.time()
crystal = np.array(reference.elastic_target(a.material)) * 1e9
contact = json.load(open(os.path.join(ROOT, "calibration", "params", f"{a.material}_imposed.json")))
pj = json.load(open(os.path.join(ROOT, "calibration", "params", f"{a.material}_plastic.json")))
plastic = {k: pj[k] for k in tensile.PLASTIC_KEYS if k in pj}
pos, radii, box = packing.random_packing(a.n, seed=a.seed, radius=1e-3)
pc = polycrystal.voronoi_grains(pos, box, n_grains=a.grains, seed=a.seed, radii=radii)
spec = tensile.Specimen(crystal, plastic, kind="packing", n=a.n, seed=a.seed, contact=contact,
                        orientations=[Quaternion(*map(float, q)) for q in pc.quats])
t_setup = time.time() - t_setup
c0, w0 = time.process_time(), time.time()
rec = tensile.run_tension(spec, strain=a.strain, dstrain=a.dstrain)
cpu, wall = time.process_time() - c0, time.time() - w0
steps = rec["steps"]
res = tensile.analyse(rec)
from yade import O  # noqa: E402
full = math.log(1.45) / a.dstrain
out = dict(n=spec.n, bonds=spec.nbonds0, grains=a.grains, dstrain=a.dstrain, strain=a.strain, steps=steps,
           cpu_s=cpu, wall_s=wall, setup_s=t_setup, cpu_per_step=cpu / steps, wall_per_step=wall / steps,
           slipping_at_end=rec["slipping"][-1], E=res["E"], Rp02=res["Rp02"],
           extrapolated_steps_045=full, extrapolated_cpu_min_045=full * cpu / steps / 60,
           extrapolated_wall_min_045=full * wall / steps / 60, load=os.getloadavg(), threads=O.numThreads,
           date=time.strftime("%Y-%m-%d %H:%M"))
print(f"{spec.n} spheres, {spec.nbonds0} bonds: {steps} steps in {cpu:.1f} s CPU / {wall:.1f} s wall "
      f"({1e3 * cpu / steps:.1f} / {1e3 * wall / steps:.1f} ms per step), {rec['slipping'][-1]} bonds slipping at the end; "
      f"setup {t_setup:.0f} s; load average {os.getloadavg()[0]:.1f}")
print(f"0.45 strain at dstrain {a.dstrain:g}: {full:.0f} steps, {out['extrapolated_cpu_min_045']:.1f} min CPU "
      f"({out['extrapolated_wall_min_045']:.1f} min wall at this load)")
os.makedirs(os.path.join(ROOT, "results"), exist_ok=True)
json.dump(out, open(os.path.join(ROOT, "results", f"tensile_cost-{a.n}.json"), "w"), indent=1)
