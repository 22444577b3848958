# Polycrystal creep (issue 10): scripts/creep.py --grains through crystal_dem.creep.run_creep on
# a small periodic polycrystal (100 spheres, 5 Voronoi grains, grain-boundary bonds on both
# grains' systems, the volumetric term), constant true stress 160 MPa, at 600 C and at 625 C.
# Every rate of the law (glide, recovery) carries the same Arrhenius factor, so the run at
# 625 C must be the run at 600 C with its creep time divided by that factor, cycle for cycle,
# also in a polycrystal whose bonds see different stresses: the polycrystal's apparent
# activation energy is the law's Q.
import time

from common import *
from crystal_dem import creep

out = {}
law = creep.default_law()
for T in (873.15, 898.15):
    t0 = time.time()
    r = creep.run_creep(stress=160e6, law=dict(law, T=T), mode="true", hours=1e9, max_strain=0.002, max_strain_increment=8e-5,
                        grains=5, n=100, seed=3, progress=lambda m: None)
    t, e = r["curve"]
    out[f"{T:g}"] = dict(t=t, e=e, cycles=r["cycles"], bonds=r["bonds"], spheres=r["spheres"], servo_error_max=r["servo_error_max"],
                         arrhenius=creep.arrhenius(dict(law, T=T)), wall_s=time.time() - t0, grain_stats=r["grain_stats"],
                         rate_curve=r["rate_curve"][1])
    print(T, r["cycles"], out[f"{T:g}"]["wall_s"], flush=True)
write(out)
