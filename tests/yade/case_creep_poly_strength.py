# Polycrystal creep specimen strength (issue 10, bond breakage at 160 MPa): the default
# polycrystal of scripts/creep.py --grains 30 (500 spheres, seed 1) with its default bond
# tensile strength (crystal_dem.creep.default_tensile_strength(polycrystal=True), from
# calibration/params/creep_polycrystal.json) must first break a bond at the 600 C Rm band
# centre of [tensile.nimonic75_600C], 585 MPa: loaded elastically 1 % below it, it holds (no
# bond lost, two creep cycles) and reports that strength; 1 % above it, the virtual test
# refuses ("would fail at once").
import time

from common import *
from crystal_dem import creep, reference

band = reference.load()["tensile"]["nimonic75_600C"]["Rm_range"]
target = 0.5 * (band[0] + band[1]) * 1e6
law = creep.default_law(polycrystal=True)
strength = creep.default_tensile_strength(polycrystal=True)
kw = dict(law=law, mode="engineering", hours=1e9, max_cycles=2, grains=30, n=500, seed=1, tensile_strength=strength,
          progress=lambda m: None)
out = dict(target_Pa=target, bond_strength_Pa=strength)
t0 = time.time()
r = creep.run_creep(stress=0.99 * target, **kw)
out.update(below=dict(specimen_strength_Pa=r["tensile_strength_specimen_Pa"], bonds_broken=r["bonds_broken"],
                      bonds=r["bonds_curve"][0], cycles=r["cycles"], wall_s=time.time() - t0))
out["above_error"] = errtext(lambda: creep.run_creep(stress=1.01 * target, **kw))
write(out)
