# Hard anisotropy (Zener 0.5 and 8): a free bonded FCC cluster is stable at the reported
# critical time step; at 1.5x it is refused with an error, not run.
import numpy as np
from common import *

C11 = 221e9
out = {}
for A in (0.5, 8.0):
    C44 = 120e9 if A > 1 else 40e9
    C12 = C11 - 2 * C44 / A
    rng = np.random.default_rng(int(A * 10))
    O.reset()
    mat = O.materials.append(ys.material(C11, C12, C44))
    a0 = 2 * np.sqrt(2) * R
    for p in fcc_cluster(a0, cells=1):
        b = utils.sphere(tuple(p), R, material=mat)
        b.state.ori = random_quat(rng)
        O.bodies.append(b)
    O.engines = ys.engines(detection=1.01)
    O.dt = 1e-12
    ys.bond_now()
    for b in O.bodies:  # random thermal-like kick
        b.state.vel = Vector3(*(1e-3 * rng.normal(size=3)))
        b.state.angVel = Vector3(*(1.0 * rng.normal(size=3)))
    ys.set_critical_dt(1.0)
    ke = []
    from yade import PyRunner
    O.engines = O.engines + [PyRunner(command="ke.append(utils.kineticEnergy() + ys.law().elasticEnergy())", iterPeriod=10)]
    O.run(20000, True)
    O.engines = O.engines[:-1]  # drop the sampler
    ke = np.array(ke)
    w = len(ke) // 10
    out[f"A{A}_growth"] = float(ke[-w:].max() / ke[:w].max())
    out[f"A{A}_zener"] = 2 * C44 / (C11 - C12)
    out[f"A{A}_crit"] = ys.guard().criticalDt
    O.dt = 1.5 * ys.guard().criticalDt
    try:
        O.step()
        out[f"A{A}_refused"] = ""
    except RuntimeError as e:
        out[f"A{A}_refused"] = str(e)
    # measured stability margin of the bound: largest multiple of criticalDt that stays bounded
    crit = ys.guard().criticalDt
    ys.guard().timeStepPolicy = "off"
    margin = 1.0
    x0 = [(Vector3(b.state.pos), Quaternion(b.state.ori)) for b in O.bodies]
    for f in np.arange(1.05, 3.01, 0.05):
        for b, (x, q) in zip(O.bodies, x0):
            b.state.pos, b.state.ori = x, q
        O.dt = f * crit
        try:
            O.run(3000, True)
        except RuntimeError:  # the guard's NaN check stops a blown-up run
            break
        e = utils.kineticEnergy()
        if not np.isfinite(e) or e > 1e6 * ke.max():
            break
        margin = f
    out[f"A{A}_stable_up_to"] = float(margin)
write(out)
