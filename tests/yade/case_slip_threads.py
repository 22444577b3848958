# AnisoBondSlip with 1 and 2 OpenMP threads (issue 8 speed work): with more than one thread and
# at least 1024 bonds the particles' Love-Weber stresses are summed in parallel (each bond's
# dipole, then each particle's bonds in the list's order: Engines.cpp). A periodic FCC crystal
# (4^3 cells, 256 spheres, 1536 bonds), tau0 = 1 MPa, strained along z into the plastic range
# so that almost every bond slips every step. Written: positions, every bond's plastic
# displacement and accumulated slip (sorted by ids), slipping count of every step.
# Kept short (argv[1] steps, 30 in the test): at this tiny strength the undamped crystal
# alternates between all and almost no bonds slipping from step to step, and that amplifies a
# round-off difference about 1e7-fold in 40 steps (measured 2026-12-15: the same build, -j1
# against -j2 before the parallel sum, bit for bit equal after 20 steps, 4e-4 apart after 150).
import sys

import numpy as np
from common import *
from yade import AnisoBondSlip, Matrix3

CELLS = 4
a0 = 2 * np.sqrt(2) * R
O.periodic = True
O.cell.setBox(CELLS * a0, CELLS * a0, CELLS * a0)
mat = O.materials.append(ys.material(*NI600, tau0=1e6))
ys.fcc_lattice(CELLS, a0, R, mat)
slip = AnisoBondSlip(volumeFactor=(a0 ** 3 / 4) / (4 / 3 * np.pi * R ** 3), label="slip")
O.engines = ys.engines(detection=1.01, extra=[slip])
O.dt = 1e-12
nb = ys.bond_now()
# the bars of test_yade_slip_threads.py were measured at half the Gershgorin step; at half the
# (2x larger) Lanczos step the round-off amplification above is stronger (force difference
# 2.0e-13 against 3-6e-15, CI of 2026-12-15), so the case keeps the step it was measured at
ys.guard().estimate = "gershgorin"
ys.set_critical_dt(0.5)
O.cell.velGrad = Matrix3(0, 0, 0, 0, 0, 0, 0, 0, 2e-3 / (1000 * O.dt))
counts = []
it0 = O.iter
STEPS = int(sys.argv[1]) if len(sys.argv) > 1 else 300  # steps after bonding
for _ in range(STEPS):
    O.step()
    counts.append(slip.slippingCount)
assert O.iter == it0 + STEPS, (O.iter, it0)
bonds = sorted((i.id1, i.id2, i.phys) for i in O.interactions if i.isReal and getattr(i.phys, "bonded", False))
write({
    "bonds": nb,
    "pos": [list(b.state.pos) for b in O.bodies],
    "plasticDisp": [list(p.plasticDisp) for _, _, p in bonds],
    "slipGamma": [p.slipGamma for _, _, p in bonds],
    "force": [list(p.normalForce + p.shearForce) for _, _, p in bonds],
    "slipping": counts,
})
