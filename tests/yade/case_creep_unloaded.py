# Creep clock on an unloaded block (issue 10): a free FCC tetrahedron (4 spheres, 6 bonds, the
# smallest block whose bonds span 3D; a cycle costs ~15 us, so 1e6 cycles stay cheap) bonded at rest,
# the default creep law with recovery, 1e6 creep cycles (AnisoBondCreep.advance: the clock's
# cycles, the bond forces re-evaluated at the fixed positions before each). Nothing may creep:
# the elastic energy stays at its round-off level, the slip resistance at s0, no NaN. Then the
# same block perturbed and with dashpots: its elastic energy only decays.
import time

from common import *
from crystal_dem import creep
from yade import AnisoBondCreep

out = {}
O.reset()
mat = O.materials.append(ys.material(*NI600, tensileStrength=2e9))
a0 = 2 * np.sqrt(2) * R
for x in np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]]) * a0:
    O.bodies.append(utils.sphere(tuple(x), R, material=mat))
law = creep.default_law()
c = AnisoBondCreep(label="creep", dead=True, **{k: float(law[k]) for k in creep.LAW_KEYS})
O.engines = ys.engines(detection=1.01, extra=[c])
O.dt = 1e-9
out["bonds"] = ys.bond_now()
E0 = ys.law().elasticEnergy()
t0 = time.time()
N = 1000000
c.advance(N)
out["wall_s"] = time.time() - t0
out["cycles"] = c.cycles
out["creep_time_s"] = c.creepTime
out["energy_before"] = E0
out["energy_after"] = ys.law().elasticEnergy()
out["max_plastic_disp"] = max(i.phys.plasticDisp.norm() for i in ys.bonds())
out["mean_s_over_s0"] = c.meanS / law["s0"]
out["mean_gamma"] = c.meanGamma
# a bond's force scale for the energy: a 1e-6 strain of one bond
ph = ys.bonds()[0].phys
out["energy_scale"] = 0.5 * ph.kn * (1e-6 * ph.length0) ** 2 * out["bonds"]
# perturbed, with dashpots: energy decays monotonically
rng = np.random.default_rng(3)
for b in O.bodies:
    b.state.pos = b.state.pos + Vector3(*(rng.normal(size=3) * 1e-9))
c.tauN, c.tauS = 100.0, 50.0
energies = [ys.law().elasticEnergy()]
c.dtMax = 5.0
for k in range(200):
    c.advance(1)
    energies.append(ys.law().elasticEnergy())
out["dashpot_energy_start"] = energies[0]
out["dashpot_energy_end"] = energies[-1]
out["dashpot_monotone"] = bool(all(b <= a * (1 + 1e-12) for a, b in zip(energies, energies[1:])))
out["dashpot_time"] = c.creepTime - out["creep_time_s"]
print(out, flush=True)
write(out)
