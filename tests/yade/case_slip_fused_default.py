# AnisoBondSlip's order by default (the fused order since 2026-12-15; CRYSTAL_DEM_SLIP_FUSED=0
# in the environment makes the default order the default): a small slipping crystal (the
# re-forming crystal of case_slip_fused, 2^3 cells, 32 spheres) built with AnisoBondSlip() as
# a user writes it, sheared 20 steps in one O.run(20, True). Written: the engine's `fused`, its
# deferred steps (fused: every step of the run but its last) and the bonds that slipped.
import numpy as np
from common import *
from yade import AnisoBondSlip, Matrix3, Vector3

a0 = 2 * np.sqrt(2) * R
mat, spheres = perturbed_fcc_crystal(60e6, 0.02, a0, cells=2)
for b in O.bodies:
    b.state.pos = Vector3(*spheres[b.id][0])
slip = AnisoBondSlip(volumeFactor=(a0 ** 3 / 4) / (4.0 / 3.0 * np.pi * R ** 3))
O.engines = ys.engines(detection=1.05, extra=[slip])
O.dt = 1e-12
nb = ys.bond_now()
ys.set_critical_dt(0.3)
O.cell.velGrad = Matrix3(0, 0.02 / (20 * O.dt), 0, 0, 0, 0, 0, 0, 0)  # gamma_xy = 0.02 in 20 steps: slip on most bonds
it0 = O.iter  # bond_now stepped once
O.run(20, True)
assert O.iter == it0 + 20, O.iter
bonds = [i.phys for i in O.interactions if i.isReal and getattr(i.phys, "bonded", False)]
write({"fused": bool(slip.fused), "deferred": slip.deferredCount, "bonds": nb,
       "slipped": sum(1 for p in bonds if p.slipGamma > 0)})
