# The guard's Lanczos time step (AnisoBondGuard.estimate = 'lanczos', crystal_bond/timestep.hpp)
# against the measured stability limit, on free bonded FCC clusters:
#   A0.5, A8  one rotated crystal of Zener ratio 0.5 / 8 (14 spheres, 36 bonds);
#   poly      a 63-sphere block cut into 4 Voronoi grains (crystal_dem.polycrystal), so a
#             part of the bonds are grain-boundary bonds;
#   vol       the Zener 8 crystal with the many-body volumetric term (AnisoBondVolumetric).
# For each: the measured limit of the undamped integration by bisection on dt (each trial
# from the same state, blow-up = energy x100 or NaN within 3000 steps), the guard's
# estimates (lanczosDt, criticalDt, gershgorinDt), 1e5 undamped steps at the reported
# criticalDt (energy bounded, finite), the refusal just above it, and the cost of one
# estimate against one step (interleaved). tests/test_yade_timestep.py judges.
import time

import numpy as np
from common import *
from yade import PyRunner, AnisoBondVolumetric, NewtonIntegrator

from crystal_dem import polycrystal

C11 = 221e9
out = {}


def state():
    return [(Vector3(b.state.pos), Quaternion(b.state.ori), Vector3(b.state.vel), Vector3(b.state.angVel)) for b in O.bodies]


def restore(s):
    for b, (x, q, v, w) in zip(O.bodies, s):
        b.state.pos, b.state.ori, b.state.vel, b.state.angVel = x, q, v, w


VOL = None
ENERGY = []  # filled by a PyRunner (runs in this module's namespace)


def total_energy():
    e = utils.kineticEnergy() + ys.law().elasticEnergy()
    return e + (VOL.energy if VOL is not None else 0.0)


def blows_up(dt, s0, steps=3000):
    restore(s0)
    O.dt = dt
    e0 = total_energy()
    it = O.iter
    try:
        O.run(steps, True)
    except RuntimeError:  # the guard's NaN check stops a run that blew up
        return True
    assert O.iter == it + steps, (O.iter, it)
    e = total_energy()
    return not np.isfinite(e) or e > 100 * e0


def scene(name, A, positions, quats, volumetric=False):
    global VOL
    C44 = 120e9 if A > 1 else 40e9
    O.reset()
    mat = O.materials.append(ys.material(C11, C11 - 2 * C44 / A, C44))
    for p, q in zip(positions, quats):
        b = utils.sphere(tuple(p), R, material=mat)
        b.state.ori = q
        O.bodies.append(b)
    VOL = AnisoBondVolumetric(lambdaV=100e9, volumeFactor=1 / 0.74, label="vol") if volumetric else None
    O.engines = ys.engines(detection=1.01, extra=[VOL] if volumetric else [])
    O.dt = 1e-12
    out[f"{name}_bonds"] = ys.bond_now()
    out[f"{name}_spheres"] = len(O.bodies)
    out[f"{name}_gb_bonds"] = int(sum(i.phys.misorientation > 1e-4 for i in ys.bonds()))  # degrees
    if volumetric:
        out[f"{name}_sites"] = VOL.siteCount
    g = ys.guard()
    g.estimate = "lanczos"
    crit = g.computeCriticalDt()
    out[f"{name}_crit"] = crit
    out[f"{name}_lanczosDt"] = g.lanczosDt
    out[f"{name}_gershgorinDt"] = g.gershgorinDt
    out[f"{name}_iterations"] = g.lanczosIterations
    out[f"{name}_residual"] = g.lanczosResidual
    # the same scene under the default estimate reports the Gershgorin bound
    g.estimate = "gershgorin"
    out[f"{name}_crit_gershgorin"] = g.computeCriticalDt()
    out[f"{name}_lanczosDt_in_gershgorin_mode"] = g.lanczosDt
    g.estimate = "lanczos"
    g.computeCriticalDt()
    # cost of one estimate against one step, interleaved block by block (shared machine)
    rng = np.random.default_rng(3)
    for b in O.bodies:
        b.state.vel = Vector3(*(1e-3 * rng.normal(size=3)))
        b.state.angVel = Vector3(*(1.0 * rng.normal(size=3)))
    s0 = state()
    O.dt = 0.5 * crit
    ratios = []
    for _ in range(5):
        t0 = time.perf_counter()
        O.run(200, True)
        t1 = time.perf_counter()
        g.computeCriticalDt()
        t2 = time.perf_counter()
        ratios.append((t2 - t1) / ((t1 - t0) / 200))
    out[f"{name}_cost_steps"] = float(np.median(ratios))
    out[f"{name}_cost_spread"] = [float(min(ratios)), float(max(ratios))]
    restore(s0)
    g.computeCriticalDt()
    # 1e5 undamped steps at the reported step: energy bounded, all finite
    O.dt = g.criticalDt
    del ENERGY[:]
    O.engines = O.engines + [PyRunner(command="ENERGY.append(total_energy())", iterPeriod=100)]
    it = O.iter
    O.run(100000, True)
    O.engines = O.engines[:-1]
    out[f"{name}_long_steps"] = O.iter - it
    E = np.array(ENERGY)
    w = len(E) // 10
    out[f"{name}_long_finite"] = bool(np.all(np.isfinite(E))) and all(
        np.all(np.isfinite(vec(b.state.pos))) for b in O.bodies)
    out[f"{name}_long_growth"] = float(E[-w:].max() / E[:w].max())
    # YADE's local damping scales forces by (1 -+ damping): at the reported step a damped run
    # (relaxations use 0.2-0.4) must not blow up either; its energy only decays
    if name == "A8.0":
        for d in (0.2, 0.4, 0.8):
            restore(s0)
            ys._engine(NewtonIntegrator).damping = d
            e0 = total_energy()
            out[f"{name}_damped{d}"] = blows_up(g.criticalDt, s0, steps=20000)
            out[f"{name}_damped{d}_energy_ratio"] = float(total_energy() / e0)
        ys._engine(NewtonIntegrator).damping = 0.0
    # refused just above the reported step
    restore(s0)
    O.dt = 1.001 * g.criticalDt
    out[f"{name}_refused"] = errtext(O.step)
    # measured stability limit by bisection around the Lanczos limit estimate
    g.timeStepPolicy = "off"
    L = g.lanczosDt
    lo, hi = 0.9, 1.1
    out[f"{name}_stable_at_lo"] = not blows_up(lo * L, s0)
    out[f"{name}_unstable_at_hi"] = blows_up(hi * L, s0)
    for _ in range(11):
        mid = 0.5 * (lo + hi)
        if blows_up(mid * L, s0):
            hi = mid
        else:
            lo = mid
    out[f"{name}_limit"] = 0.5 * (lo + hi) * L
    g.timeStepPolicy = "error"


def fcc(cells, q):
    return [qmat(q) @ p for p in fcc_cluster(2 * np.sqrt(2) * R, cells=cells)]


t0 = time.time()
for A in (0.5, 8.0):
    rng = np.random.default_rng(int(A * 10))
    q = random_quat(rng)
    pts = fcc(1, q)
    scene(f"A{A}", A, pts, [q] * len(pts))
    print(f"Zener {A} done ({time.time() - t0:.0f} s)", flush=True)
# polycrystal: 4 Voronoi grains of uniformly random orientations over a 2-cell block
pts = fcc_cluster(2 * np.sqrt(2) * R, cells=2)
box = pts.max(axis=0) + np.sqrt(2) * R
pc = polycrystal.voronoi_grains(pts, box, n_grains=4, seed=2)
out["poly_grains"] = int(len(set(pc.grain)))
scene("poly", 8.0, pts, [Quaternion(*[float(v) for v in qq]) for qq in pc.quats])
print(f"polycrystal done ({time.time() - t0:.0f} s)", flush=True)
rng = np.random.default_rng(80)
q = random_quat(rng)
pts = fcc(1, q)
scene("vol", 8.0, pts, [q] * len(pts), volumetric=True)
print(f"volumetric done ({time.time() - t0:.0f} s)", flush=True)
# bad input: unknown estimate and safety factors outside (0, 1) are ValueErrors, the last
# valid value kept
g = ys.guard()
out["bad_estimate"] = errtext(lambda: setattr(g, "estimate", "power"))
out["estimate_after_bad"] = g.estimate
out["bad_safety_1"] = errtext(lambda: setattr(g, "safetyFactor", 1.0))
out["bad_safety_0"] = errtext(lambda: setattr(g, "safetyFactor", 0.0))
out["safety_after_bad"] = g.safetyFactor
write(out)
