# Creep clock on an unloaded block (issue 10): a free FCC tetrahedron (4 spheres, 6 bonds, the
# smallest block whose bonds span 3D; a cycle costs ~15 us, so 1e6 cycles stay cheap), the default
# creep law with recovery. Bonded at rest its forces are exactly zero; then its spheres are moved
# by ~1e-9 m (bond strains ~5e-7: elastic energy well above round-off; bond tractions up to 0.55
# MPa, 1.4e-2 of the slip resistance s0 = 40 MPa, so the law's slip, ~(tau/s0)^10, stays ~1e-21
# even over the 1e12 s of creep time the clock then covers) and held there (no external load, a
# static scene): 1e6 creep cycles (AnisoBondCreep.advance: the bond forces re-evaluated at the fixed
# positions before each cycle). Nothing may creep: the elastic energy must not drift from its
# start value, the slip resistance stays at s0, no NaN. Then the same block with dashpots: its
# elastic energy only decays (the clock does act on the same energy when the law says so).
# (Before the 2026-12-15 audit the 1e6 cycles ran on the block at rest, whose forces are exactly
# zero, so its energy could only stay 0.)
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
out["energy_at_rest"] = ys.law().elasticEnergy()  # bonded at rest: exactly zero
# a bond's force scale for the energy: a 1e-6 strain of one bond
ph = ys.bonds()[0].phys
out["energy_scale"] = 0.5 * ph.kn * (1e-6 * ph.length0) ** 2 * out["bonds"]
# perturbed and held: nonzero elastic energy, stresses far below s0
rng = np.random.default_rng(3)
for b in O.bodies:
    b.state.pos = b.state.pos + Vector3(*(rng.normal(size=3) * 1e-9))
c.advance(1)  # forces at the new positions (one creep step: nothing creeps at this stress)
E0 = ys.law().elasticEnergy()
t0 = time.time()
N = 1000000
c.advance(N - 1)
out["wall_s"] = time.time() - t0
out["cycles"] = c.cycles
out["creep_time_s"] = c.creepTime
out["energy_before"] = E0
out["energy_after"] = ys.law().elasticEnergy()
out["energy_drift_rel"] = (out["energy_after"] - E0) / E0
out["max_plastic_disp"] = max(i.phys.plasticDisp.norm() for i in ys.bonds())
out["max_bond_stress_over_s0"] = max((i.phys.normalForce + i.phys.shearForce).norm() / i.phys.area for i in ys.bonds()) / law["s0"]
out["mean_s_over_s0"] = c.meanS / law["s0"]
out["mean_gamma"] = c.meanGamma
# the same block with dashpots: energy decays monotonically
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
