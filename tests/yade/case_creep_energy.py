# Energy balance with creep and breakage in YADE (issue 10 with issue 8 item 6): the free 32-sphere
# block of LIGGGHTS' creep energy test (scripts/crosscheck.py creep_energy_free: creep_block_scene,
# CREEP_LAW, tensile strength 120 MPa, friction 0.4), nothing held, no load, no damping, started
# with an axial velocity field rate * (z - z_c) whose tension wave breaks bonds within ~15 steps;
# the creep clock (AnisoBondCreep) steps every step, so every break comes in the step after a
# creep step. Balance: stored + time-centred kinetic + dissipated (with "creepDissip", which
# AnisoBondCreep books as dd . (f_n + f_n+1) / 2, as LIGGGHTS' fix does) is conserved.
# Arguments: "rate=X" [1/s] (default 20000), "steps=N" (default 3000).
import importlib.util
import os
import sys

import numpy as np
from common import *
from yade import AnisoBondCreep, PyRunner

import crystal_dem

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(crystal_dem.__file__))))
_spec = importlib.util.spec_from_file_location("crosscheck", os.path.join(ROOT, "scripts", "crosscheck.py"))
cc = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(cc)

args = dict(a.split("=", 1) if "=" in a else (a, "1") for a in sys.argv[1:])
rate, steps, dt = float(args.get("rate", 20000.0)), int(args.get("steps", 3000)), cc.CREEP_DT
p = cc.creep_block_scene()[0]
O.reset()
mat = O.materials.append(ys.material(cc.NI600["C11"], cc.NI600["C12"], cc.NI600["C44"], density=p["density"],
                                     **{k: float(v) for k, v in cc.CREEP_FAIL_MAT.items()}))
ids = O.bodies.append([utils.sphere(tuple(x), r, material=mat) for x, r in zip(p["pos"], p["radius"])])
for i, q in zip(ids, p["ori"]):
    O.bodies[i].state.ori = Quaternion(*q)
creep = AnisoBondCreep(cycleSteps=1, maxStrainIncrement=1e-5, volumeFactor=cc.SLIP_VF, label="creep",
                       **{k: float(v) for k, v in cc.CREEP_LAW.items()})
runner = PyRunner(command="probe()", iterPeriod=1, label="runner")  # after the law and the clock, before Newton
O.engines = ys.engines(detection=p["factor"], extra=[creep, runner])
runner.dead = True
O.dt = 1e-12
nb = ys.bond_now()
O.dt = dt
x = np.asarray(p["pos"])
zc = x[:, 2].mean()
for i in ids:
    O.bodies[i].state.vel = Vector3(0, 0, rate * (x[i, 2] - zc))
K = KineticProbe(ids, dt)
rows = []


def probe():
    rows.append(dict(iter=O.iter, creep=energy_of("creepDissip"), **energy_sample(K)))


globals().update(locals())  # yade runs the script with separate locals
O.trackEnergy = True
runner.dead = False
it0 = O.iter
O.run(steps + 1, True)
assert O.iter == it0 + steps + 1, (O.iter, it0)  # O.wait() may return without raising (YADE quirk)
a, e = rows[0], rows[-1]
D = sum(e[d] - a[d] for d in ENERGY_DISS) + e["creep"] - a["creep"]
res = [balance_residual(r, a, scale=D) - (r["creep"] - a["creep"]) / D for r in rows]  # creepDissip on the dissipated side
res_without = [balance_residual(r, a, scale=D) for r in rows]
out = {"bonds0": nb, "steps": steps, "rate": rate, "D": D, "creep": e["creep"] - a["creep"], "creep_cycles": creep.cycles,
       "diss": {d: e[d] - a[d] for d in ENERGY_DISS}, "max_abs_residual": float(max(abs(v) for v in res)),
       "max_abs_residual_without_creep": float(max(abs(v) for v in res_without)), "residual": res[-1],
       "intact": len(ys.bonds()), "breaks": nb - len(ys.bonds()), "energy_names": sorted(O.energy.keys())}
write(out)
print(out, flush=True)
