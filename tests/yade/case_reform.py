# A single slipping bond sheared at constant rate through 20 and more re-formings (issue 8):
# the bond's local stress must stay on the yield surface (largest resolved shear = tau0,
# perfect plasticity) with no spike or drop at a re-forming. The shear force itself drifts
# slowly: slip on the inclined {111}<110> systems also lengthens the bond plastically, and
# the normal force that this builds up against the prescribed motion enters the stress.
import numpy as np
from common import *
from yade import AnisoBondSlip

TAU0, REFORM = 100e6, 0.004
ids = pair_scene(np.array([0, 0, 1.0]), Quaternion(1, 0, 0, 0), Quaternion(1, 0, 0, 0),
                 mat_kwargs=dict(tau0=TAU0, reformDistance=REFORM))
b = O.bodies[ids[1]]
b.state.blockedDOFs = "xyzXYZ"  # b moves at the velocity we prescribe
slip = AnisoBondSlip(volumeFactor=1.0)
eng = list(O.engines)
eng.insert(eng.index(ys.guard()), slip)
O.engines = eng
O.dt = 1e-8  # both bodies prescribed: no dynamic limit
i = O.interactions[0, 1]
# shear along x: the bond's force at yield is about 2e3 N (tau0 resolved through the
# single-bond Love-Weber stress); reach it in ~2500 steps
v = 2.5e3 / i.phys.ks / (2500 * O.dt)
b.state.vel = Vector3(v, 0, 0)
from crystal_dem import reference
systems = [(np.array(n, float) / np.linalg.norm(n), np.array(d, float) / np.linalg.norm(d))
           for n, d in reference.slip_systems()]
V = 4.0 / 3.0 * np.pi * R ** 3  # volumeFactor 1


def tau_max():
    """largest resolved shear of the bond's local stress (both particles alike: one bond)"""
    f = vec(i.phys.normalForce + i.phys.shearForce)
    l = vec(b.state.pos - O.bodies[0].state.pos)
    s = -0.5 * (np.outer(f, l) + np.outer(l, f)) / (2 * V)
    return max(abs(d @ s @ n) for n, d in systems)


F, T, reforms = [], [], []
for k in range(16000):
    O.step()
    F.append(i.phys.shearForce.norm())
    T.append(tau_max() / TAU0)
    reforms.append(i.phys.reformCount)
F, T, reforms = np.array(F), np.array(T), np.array(reforms)
yielded = int(np.argmax(T > 0.99))
plat = T[yielded + 10:]
at = np.nonzero(np.diff(reforms))[0] + 1  # steps at which a re-forming happened
out = {
    "reforms": int(reforms[-1]),
    "yield_step": yielded,
    "tau_plateau_min": float(plat.min()),
    "tau_plateau_max": float(plat.max()),
    # change of the shear force over a re-forming step, against its typical change per step
    "force_jump_at_reforms": float(max(abs(F[k] - F[k - 1]) for k in at) / F[at[0]]),
    "force_step_typical": float(np.median(np.abs(np.diff(F[yielded + 10:]))) / F[at[0]]),
    "elastic_increment": float(i.phys.ks * v * O.dt / F[at[0]]),
    "gamma": float(i.phys.slipGamma),
    "bonded": bool(i.phys.bonded),
}
write(out)
