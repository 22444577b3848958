# bench_slip's active scene (scripts/bench_slip.py: periodic FCC crystal, 864 spheres, 5184
# bonds, tau0 = 1 MPa, strained 0.2 % in 1000 steps, then loaded slowly), stepped N more steps,
# and every bond's force and plastic state written to a JSON: run it with two builds of the
# plugin and compare the files (--compare A B) to see how far a core change moves the results
# (docs/performance.md "Cheaper slip step in the core"). Options: --law voce (hardening:
# tau0 1 MPa, h0 12.5 MPa, tauSat 4.1 MPa, the 600 C polycrystal's ratios), --grains 2 (the
# half x < L/2 rotated by 30 degrees about [111]: grain-boundary bonds across the middle and at
# the periodic seam). A comparison tool, not a test.
#     scripts/yade -j1 tests/bench/yade_slip_compare.py [--law voce] [--grains 2] [--steps 200] --out a.json
#     /usr/bin/python3 tests/bench/yade_slip_compare.py --compare a.json b.json
import argparse
import json
import sys
import time

ap = argparse.ArgumentParser()
ap.add_argument("--law", default="perfect", choices=("perfect", "voce"))
ap.add_argument("--grains", type=int, default=1, choices=(1, 2))
ap.add_argument("--steps", type=int, default=200)
ap.add_argument("--cells", type=int, default=6)
ap.add_argument("--load-steps", type=int, default=1000, help="steps of the 0.2 %% loading (fewer: stop inside it)")
ap.add_argument("--ulp", action="store_true", help="time step one ulp larger (how far round-off alone moves this scene)")
ap.add_argument("--out")
ap.add_argument("--compare", nargs=2)
a = ap.parse_args()

if a.compare:
    import numpy as np

    A, B = (json.load(open(f)) for f in a.compare)
    assert A["keys"] == B["keys"], "different bond sets"
    out = {"bonds": len(A["keys"]), "iter": [A["iter"], B["iter"]]}
    for k in ("force", "plasticDisp", "slipGamma"):
        x, y = np.array(A[k]), np.array(B[k])
        out[k] = float(np.max(np.abs(x - y)) / np.max(np.abs(x)))
    out["slipping"] = [A["slipping"], B["slipping"]]
    out["cpu_ns_per_bond_step"] = [A.get("cpu_ns_per_bond_step"), B.get("cpu_ns_per_bond_step")]
    out["cpu_load_ns_per_bond_step"] = [A.get("cpu_load_ns_per_bond_step"), B.get("cpu_load_ns_per_bond_step")]
    print(json.dumps(out))
    sys.exit(0)

import numpy as np
from yade import O, Matrix3, Quaternion, Vector3, AnisoBondSlip
from crystal_dem import yadescene as ys

R = 1e-3
A0 = 2 * np.sqrt(2) * R
NI600 = (221e9, 145e9, 102e9)
O.periodic = True
L = a.cells * A0
O.cell.setBox(L, L, L)
kw = {"tau0": 1e6}
if a.law == "voce":
    kw.update(hardening="voce", h0=12.5e6, tauSat=4.14e6)
mat = O.materials.append(ys.material(*NI600, **kw))
ids = ys.fcc_lattice(a.cells, A0, R, mat)
if a.grains == 2:
    q = Quaternion(Vector3(1, 1, 1).normalized(), np.pi / 6)
    for i in ids:
        if O.bodies[i].state.pos[0] < L / 2:
            O.bodies[i].state.ori = q
O.engines = ys.engines(detection=1.01, extra=[AnisoBondSlip(volumeFactor=(A0 ** 3 / 4) / (4 / 3 * np.pi * R ** 3), label="slip")])
O.dt = 1e-12
nb = ys.bond_now()
ys.set_critical_dt(0.5)
if a.ulp:
    O.dt = float(np.nextafter(O.dt, 1.0))
O.cell.velGrad = Matrix3(0, 0, 0, 0, 0, 0, 0, 0, 2e-3 / (1000 * O.dt))
it0 = O.iter
c0 = time.process_time()
O.run(a.load_steps, True)
cpuLoad = time.process_time() - c0
O.cell.velGrad = Matrix3(0, 0, 0, 0, 0, 0, 0, 0, 1e-5 / (1000 * O.dt))
c0 = time.process_time()
if a.steps:
    O.run(a.steps, True)
cpu = time.process_time() - c0
assert O.iter == it0 + a.load_steps + a.steps, "the run stopped early (a worker thread threw?)"
rows = sorted((i.id1, i.id2, i) for i in O.interactions if i.isReal and i.phys.bonded)
res = {"iter": O.iter, "law": a.law, "grains": a.grains, "keys": [[r[0], r[1]] for r in rows],
       "force": [list(r[2].phys.normalForce + r[2].phys.shearForce) for r in rows],
       "plasticDisp": [list(r[2].phys.plasticDisp) for r in rows],
       "slipGamma": [r[2].phys.slipGamma for r in rows],
       "slipping": int(sum(r[2].phys.slipping for r in rows)),
       "gb": int(sum(r[2].phys.misorientation > 0 for r in rows)),
       "cpu_ns_per_bond_step": cpu / max(a.steps, 1) / len(rows) * 1e9,
       "cpu_load_ns_per_bond_step": cpuLoad / max(a.load_steps, 1) / len(rows) * 1e9}
print(f"{len(rows)} bonds ({res['gb']} grain-boundary), {res['slipping']} slipping at step {O.iter}; "
      f"{res['cpu_ns_per_bond_step']:.0f} ns CPU per bond-step over the last {a.steps} steps, "
      f"{res['cpu_load_ns_per_bond_step']:.0f} over the {a.load_steps} loading steps")
with open(a.out, "w") as f:
    json.dump(res, f)
