# O.save / O.load in the middle of a creep run (issue 10), serial: a periodic [123] single
# crystal (32 spheres, lattice perturbed so that every bond has its own history) strained by
# the cell at a constant rate, the creep clock in O.engines (a creep step every 5 dynamic
# steps: thermally activated slip with hardening and recovery, and both dashpots). Run A:
# N1 + N2 steps. Run B: N1 steps, O.save, O.load, N2 more steps. Compared: positions,
# orientations, velocities, bond forces and plastic displacements, every bond's creep state
# (slip resistance, accumulated creep slip, creep and viscous displacement) and the clock
# (creep time, last step, cycles). Before the creep state was saved, a loaded run restarted
# every bond from s0 and the clock's step from zero.
import os
import tempfile

import numpy as np
from common import *
from crystal_dem import creep
from yade import AnisoBondCreep, Matrix3, Vector3

a0 = 2 * np.sqrt(2) * R
vf = (a0 ** 3 / 4) / (4 / 3 * np.pi * R ** 3)
N1, N2 = 400, 400


def build():
    O.reset()
    O.periodic = True
    O.cell.setBox(2 * a0, 2 * a0, 2 * a0)
    mat = O.materials.append(ys.material(*NI600, tensileStrength=2e9))
    ys.fcc_lattice(2, a0, R, mat, orientation=ys.axis_to_z((1, 2, 3)))
    rng = np.random.default_rng(5)
    for b in O.bodies:
        b.state.pos = b.state.pos + Vector3(*(0.01 * R * rng.normal(size=3)))
    law = dict(creep.default_law(), tauN=3e5, tauS=1e5)
    c = AnisoBondCreep(volumeFactor=vf, cycleSteps=5, label="creep", **{k: float(law[k]) for k in creep.LAW_KEYS})
    O.engines = ys.engines(detection=1.01, damping=0.3, extra=[c])
    O.engines[1].verletDist = 0.05 * R
    O.dt = 1e-12
    ys.bond_now()
    ys.set_critical_dt(0.5)
    O.cell.velGrad = Matrix3(0, 0, 0, 0, 0, 0, 0, 0, 4e-3 / ((N1 + N2) * O.dt))
    return c


def state(c):
    bodies = np.array([[*b.state.pos, *b.state.ori, *b.state.vel, *b.state.angVel] for b in O.bodies])
    bonds = np.array(sorted((i.id1, i.id2, *i.phys.normalForce, *i.phys.shearForce, *i.phys.plasticDisp)
                            for i in O.interactions if i.isReal and i.phys.bonded))
    cs = np.array([[a, b, s, g, *cd, *vd] for a, b, s, g, cd, vd in c.bondStates()])
    clock = np.array([c.creepTime, c.lastDt, c.cycles, c.lastCycleIter, c.meanS, c.meanGamma])
    return bodies, bonds, cs, clock


c = build()
O.run(N1 + N2, True)
ref = state(c)
c = build()
O.run(N1, True)
mid = dict(cycles=c.cycles, creep_time=c.creepTime, gamma=c.meanGamma)
path = os.path.join(tempfile.mkdtemp(), "creep_mid.bin.gz")
O.save(path)
O.load(path)
c = O.engines[[type(e).__name__ for e in O.engines].index("AnisoBondCreep")]
loaded_states = len(c.bondStates())
O.run(N2, True)
got = state(c)


def diff(a, b):
    return float(np.abs(a - b).max()) if a.shape == b.shape else None


out = {"pos": diff(got[0][:, :3], ref[0][:, :3]), "ori": diff(got[0][:, 3:7], ref[0][:, 3:7]),
       "vel": diff(got[0][:, 7:], ref[0][:, 7:]), "bonds": diff(got[1], ref[1]), "creep_states": diff(got[2], ref[2]),
       "clock": diff(got[3], ref[3]), "bond_count": [len(ref[1]), len(got[1])], "states_after_load": loaded_states,
       "mid": mid, "end": dict(cycles=int(ref[3][2]), creep_time=float(ref[3][0]), s_over_s0_max=float(ref[2][:, 2].max() / creep.default_law()["s0"]),
                                gamma_max=float(ref[2][:, 3].max()), viscous_max=float(np.abs(ref[2][:, 7:]).max()),
                                plastic_max=float(np.abs(ref[1][:, 8:]).max()))}
print(out, flush=True)
write(out)
