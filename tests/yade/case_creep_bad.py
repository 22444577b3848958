# Creep bad input (issue 10): clear errors from the engine and from the virtual test.
import math

from common import *
from crystal_dem import creep
from yade import AnisoBondCreep

out = {}


def expect(fn, name):
    out[name] = errtext(fn)


expect(lambda: AnisoBondCreep(T=0.0), "engine_T_zero")
expect(lambda: AnisoBondCreep(T=-10.0), "engine_T_negative")
expect(lambda: AnisoBondCreep(Q=-1.0), "engine_Q_negative")
expect(lambda: AnisoBondCreep(gamma0Dot=-1e-9, s0=40e6), "engine_rate_negative")
expect(lambda: AnisoBondCreep(r0=-1.0, h=1e9), "engine_recovery_negative")
expect(lambda: setattr(AnisoBondCreep(), "T", 0.0), "engine_T_set")
law = creep.default_law()
expect(lambda: creep.run_creep(stress=160e6, law=dict(law, T=0.0), cells=2), "run_T_zero")
expect(lambda: creep.run_creep(stress=160e6, law=dict(law, Q=-5.0), cells=2), "run_Q_negative")
expect(lambda: creep.run_creep(stress=160e6, law=dict(law, gamma0Dot=-1.0), cells=2), "run_rate_negative")
# a stress above the specimen's tensile strength (about 740 MPa along [001] with the default
# 270 MPa bonds: the bond traction is 0.36 of the applied stress)
expect(lambda: creep.run_creep(stress=900e6, law=law, cells=2, hours=1.0), "run_above_strength")
# elastic-only bonds cannot creep (no plastic displacement): a clear error, not silence
O.reset()
mat = O.materials.append(ys.material(*NI600))
a0 = 2 * np.sqrt(2) * R
for x in fcc_cluster(a0, 1):
    O.bodies.append(utils.sphere(tuple(x), R, material=mat))
c = AnisoBondCreep(gamma0Dot=1e-10, s0=40e6, cycleSteps=1)
O.engines = ys.engines(detection=1.01, extra=[c])
O.dt = 1e-9
ys.bond_now()
expect(lambda: c.cycle(), "elastic_bonds")
write(out)
