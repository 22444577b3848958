# Energy balance with breakage in YADE (issue 8, item 6): the free two-grain cluster of the
# LIGGGHTS energy test (scripts/crosscheck.py fail_dynamic_path, FAIL_MAT: 108 spheres of
# R = 0.5 mm touching at formation, started with an axial velocity field that pulls the cluster
# apart, random spins and a drift), undamped, no external force. Bonds slip, re-form, bend and
# twist plastically and break (in tension and at the rotation limit), broken faces touch and
# slide. Most breaks happen in bending while the faces still overlap: the contact of the
# broken pair takes over in the same step and keeps part of the bond's energy (energy.hpp,
# contactTakeover). Balance: stored + time-centred kinetic + dissipated is conserved (no work
# done on the cluster), judged against the dissipated energy D.
# Arguments: "spin=X" (rad/s of the random spins; default that of fail_dynamic_path).
import importlib.util
import os
import sys

import numpy as np
from common import *
from yade import AnisoBondSlip, PyRunner

import crystal_dem

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(crystal_dem.__file__))))
_spec = importlib.util.spec_from_file_location("crosscheck", os.path.join(ROOT, "scripts", "crosscheck.py"))
cc = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(cc)

args = dict(a.split("=", 1) if "=" in a else (a, "1") for a in sys.argv[1:])
kw = {"spin": float(args["spin"])} if "spin" in args else {}
p, vel, omega, steps, dt = cc.fail_dynamic_path(**kw)
m = cc.FAIL_MAT
O.reset()
extra = {k: float(m[k]) for k in ("tau0", "h0", "tauSat", "friction") + cc.FAILURE_KEYS if k in m}
mat = O.materials.append(ys.material(m["C11"], m["C12"], m["C44"], density=p["density"], hardening=m["hardening"], **extra))
ids = O.bodies.append([utils.sphere(tuple(x), r, material=mat) for x, r in zip(p["pos"], p["radius"])])
for i, q in zip(ids, p["ori"]):
    O.bodies[i].state.ori = Quaternion(*q)
slip = AnisoBondSlip(volumeFactor=cc.SLIP_VF, label="slip")
runner = PyRunner(command="probe()", iterPeriod=1, label="runner")  # after the law and slip, before Newton
O.engines = ys.engines(detection=p["factor"], extra=[slip, runner])
runner.dead = True
O.dt = 1e-12
nb = ys.bond_now()
O.dt = dt
for i, v, w in zip(ids, vel, omega):
    O.bodies[i].state.vel = Vector3(*v)
    O.bodies[i].state.angVel = Vector3(*w)
K = KineticProbe(ids, dt)
rows = []


def probe():
    rows.append(dict(iter=O.iter, **energy_sample(K)))


globals().update(locals())  # yade runs the script with separate locals
O.trackEnergy = True
runner.dead = False
it0 = O.iter
O.run(steps + 1, True)
assert O.iter == it0 + steps + 1, (O.iter, it0)  # O.wait() may return without raising (YADE quirk)
a, e = rows[0], rows[-1]
D = sum(e[d] - a[d] for d in ENERGY_DISS)
res = [balance_residual(r, a, scale=D) for r in rows]
broken = [i for i in O.interactions if i.isReal and i.phys.broken]
modes = {}
for i in O.interactions:
    if i.isReal and getattr(i.phys, "plastic", False) and i.phys.broken:
        modes[int(i.phys.failureMode)] = modes.get(int(i.phys.failureMode), 0) + 1
out = {"bonds0": nb, "steps": steps, "dt": dt, "crit": ys.guard().criticalDt, "D": D, "K0": a["K"],
       "diss": {d: e[d] - a[d] for d in ENERGY_DISS}, "stored": e["stored"], "contactElastic": energy_of("contactElastic"),
       "residual": res[-1], "max_abs_residual": float(max(abs(x) for x in res)), "broken_seen": len(broken), "modes": modes,
       "intact": len(ys.bonds()), "breaks": nb - len(ys.bonds()), "reformed": slip.reformedCount, "energy_names": sorted(O.energy.keys())}
write(out)
print(out, flush=True)
