# Undamped bonded pair, two grains (normal-shear coupling, so it also spins), released from
# a stretched and sheared state: total energy over 1e5 steps must not drift.
import numpy as np
from common import *

rng = np.random.default_rng(3)
n = random_unit(rng)
ids = pair_scene(n, random_quat(rng), random_quat(rng), fixed=False)
O.bodies[ids[1]].state.pos = O.bodies[ids[1]].state.pos + Vector3(*(1e-3 * R * random_unit(rng)))
ys.set_critical_dt(0.1)
law = ys.law()
E = []


def sample():
    E.append(utils.kineticEnergy() + law.elasticEnergy())


from yade import PyRunner
O.engines = O.engines + [PyRunner(command="sample()", iterPeriod=20)]
nsteps = 100000
O.run(nsteps, True)
E = np.array(E)
w = len(E) // 20
drift = abs(E[-w:].mean() - E[:w].mean()) / E.mean()
write({"steps": nsteps, "samples": len(E), "drift": float(drift), "fluct": float(E.std() / E.mean()),
       "dt": O.dt, "crit": ys.guard().criticalDt, "E0": float(E[0])})
