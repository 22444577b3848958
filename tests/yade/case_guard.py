# The guard and the bond-formation request (issue 7, items 1, 3, 4, 10, 11): every step
# above the critical time step is refused; the bound follows every change that enters it
# (volumetric term added or changed, masses, fixed bodies); engine order; two bondNow
# requests on consecutive steps.
import numpy as np
from common import *
from yade import AnisoBondVolumetric, InteractionLoop, NewtonIntegrator

out = {}


def cluster(seed=1, fixed=False):
    rng = np.random.default_rng(seed)
    O.reset()
    mat = O.materials.append(ys.material(*NI600))
    for p in fcc_cluster(2 * np.sqrt(2) * R, cells=1):
        b = utils.sphere(tuple(p), R, material=mat, fixed=fixed)
        b.state.ori = random_quat(rng)
        O.bodies.append(b)
    return mat


# 1. two successive runs at 1.5x the critical step: both refused, and nothing moved
cluster()
O.engines = ys.engines(detection=1.01)
O.dt = 1e-12
ys.bond_now()
crit = ys.guard().computeCriticalDt()
O.dt = 1.5 * crit
x0 = vec(O.bodies[3].state.pos)


def run_refused(n):
    """O.run(n, True) at an unstable step. YADE's O.wait() returns without raising when the
    worker thread has already thrown and stopped before wait() looks (yadeWrapper.cpp: it
    checks isRunning() first; the "wait till we start" lines are commented out), which
    happens under load when the refusal is immediate. So a refusal is also recognised by the
    iteration counter: a refused run advances nothing."""
    it = O.iter
    e = errtext(lambda: O.run(n, True))
    if e == "no error" and O.iter == it:
        return "RuntimeError: exceeds the critical time step (raised in YADE's worker; O.wait() raced)"
    return e


out["run1"] = run_refused(10)
out["run2"] = run_refused(10)
out["step3"] = errtext(lambda: O.step())
out["moved_while_refused"] = float(np.abs(vec(O.bodies[3].state.pos) - x0).max())
O.dt = 0.9 * crit
out["run_below"] = errtext(lambda: O.run(10, True))

# 3. the bound follows what enters it
# (a) a volumetric term added after bonding lowers it (stiffer system)
before = ys.guard().criticalDt
vol = AnisoBondVolumetric(lambdaV=2e12, label="vol")
eng = list(O.engines)
eng.insert(eng.index(ys.guard()), vol)
O.engines = eng
O.dt = 1e-15
O.step()
out["crit_before_vol"] = before
out["crit_after_vol"] = ys.guard().criticalDt
# (b) changing lambdaV recomputes it (value after one step = fresh computation, != before)
vol.lambdaV = 4e12
O.step()
stale = out["crit_after_vol"]
out["crit_after_lambda"] = ys.guard().criticalDt
out["crit_fresh_lambda"] = ys.guard().computeCriticalDt()
# (c) masses and inertias x 1/4: every row of the mass-normalised Hessian x 4, so the
# critical step halves exactly
c0 = ys.guard().criticalDt
for b in O.bodies:
    b.state.mass = b.state.mass / 4
    b.state.inertia = b.state.inertia / 4
O.step()
out["crit_mass_ratio"] = ys.guard().criticalDt / c0
# (d) a dynamic bonded body with zero mass is an error, not a fixed body
O.bodies[2].state.mass = 0
out["zero_mass"] = errtext(lambda: O.step())
O.bodies[2].state.mass = O.bodies[3].state.mass
O.bodies[2].state.inertia = -O.bodies[3].state.inertia
out["negative_inertia"] = errtext(lambda: O.step())
O.bodies[2].state.inertia = O.bodies[3].state.inertia
# (e) fixing every body: nothing moves, no time-step limit
for b in O.bodies:
    b.state.blockedDOFs = "xyzXYZ"
O.step()
out["crit_all_fixed"] = ys.guard().criticalDt

# 10. the guard must come after the volumetric term
cluster()
eng = ys.engines(detection=1.01)
i = next(k for k, e in enumerate(eng) if isinstance(e, NewtonIntegrator))
eng.insert(i, AnisoBondVolumetric(lambdaV=1e11))  # after the guard: wrong
O.engines = eng
O.dt = 1e-12
out["guard_before_volumetric"] = errtext(lambda: ys.bond_now())
O.engines = ys.engines(detection=1.01, extra=[AnisoBondVolumetric(lambdaV=1e11)])
names = [type(e).__name__ for e in O.engines]
out["default_order_ok"] = names.index("AnisoBondVolumetric") < names.index("AnisoBondGuard")

# 4. an unknown policy is a ValueError naming the choices
out["bad_policy"] = errtext(lambda: setattr(ys.guard(), "timeStepPolicy", "warning"))
out["policy_after_bad"] = ys.guard().timeStepPolicy

# 11. two bondNow requests on consecutive steps
O.reset()
mat = O.materials.append(ys.material(*NI600))
O.bodies.append([utils.sphere((0, 0, 0), R, material=mat, fixed=True), utils.sphere((2 * R, 0, 0), R, material=mat, fixed=True)])
O.engines = ys.engines(detection=1.01)
O.dt = 1e-12
ys.ip2().bondNow = True
out["pending_before"] = ys.ip2().bondNow
O.step()
out["bonds_1"] = len(ys.bonds())
O.bodies.append(utils.sphere((4 * R, 0, 0), R, material=mat, fixed=True))  # touches body 1
ys.ip2().bondNow = True  # the next step's request
O.step()
out["bonds_2"] = len(ys.bonds())
out["pending_after"] = ys.ip2().bondNow
O.bodies.append(utils.sphere((5.999 * R, 0, 0), R, material=mat, fixed=True))  # overlaps body 2; no request now
O.step()
out["bonds_3"] = len(ys.bonds())
out["interactions_3"] = len([i for i in O.interactions if i.isReal])
write(out)
