# YADE side of the cross-engine benchmark: the same periodic FCC scene as
# scripts/liggghts_decks/bench_pair.in (cells^3 unit cells, R = 0.5 mm, neighbours 2R(1-1e-4)
# apart, one crystal orientation, Ni 600 C contact constants), bonded, 300 steps.
#   scripts/yade [-jN] scripts/bench_fcc_yade.py [cells] [steps]   -> prints one JSON line
import json
import sys
import time

import numpy as np
from yade import O, Quaternion, InteractionLoop

from crystal_dem import yadescene as ys

args = [a for a in sys.argv[1:] if not a.endswith(".py")]
cells = int(args[0]) if args else 12
steps = int(args[1]) if len(args) > 1 else 300
R = 0.5e-3
a0 = 2 * np.sqrt(2) * R * (1 - 1e-4)
L = cells * a0
O.periodic = True
O.cell.setBox(L, L, L)
mat = O.materials.append(ys.material(221e9, 145e9, 102e9))
q = Quaternion(0.9238795325112867, 0, 0, 0.3826834323650898)
for i in ys.fcc_lattice(cells, a0, R, mat, orientation=q):
    O.bodies[i].state.vel = (0.01, -0.02, 0.015)
O.engines = ys.engines(detection=1.001)
O.dt = 1e-12
nb = ys.bond_now()
O.dt = 5e-9
O.run(20, True)
loop = next(e for e in O.engines if isinstance(e, InteractionLoop))
best_loop = best_step = np.inf
for _ in range(3):
    O.timingEnabled = True
    loop.execTime = 0
    t = time.perf_counter()
    for _ in range(steps):  # O.step() runs synchronously; O.run(n, True) waits by polling every 40 ms
        O.step()
    best_step = min(best_step, (time.perf_counter() - t) / steps)
    best_loop = min(best_loop, loop.execTime * 1e-9 / steps)
    O.timingEnabled = False
print("RESULT " + json.dumps(dict(spheres=len(O.bodies), bonds=nb, loop_ns_per_bond=1e9 * best_loop / nb,
                                  step_ns_per_bond=1e9 * best_step / nb)))
