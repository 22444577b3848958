# The guard's Lanczos time step (AnisoBondGuard.estimate = 'lanczos', crystal_bond/timestep.hpp)
# against the measured stability limit, on free bonded FCC clusters:
#   A0.5, A8  one rotated crystal of Zener ratio 0.5 / 8 (14 spheres, 36 bonds);
#   poly      a 63-sphere block cut into 4 Voronoi grains (crystal_dem.polycrystal), so a
#             part of the bonds are grain-boundary bonds;
#   vol       the Zener 8 crystal with the many-body volumetric term (AnisoBondVolumetric).
# For each: the measured limit of the undamped integration by bisection on dt (each trial
# from the same state, blow-up = energy x100 or NaN within 3000 steps), the guard's
# estimates (lanczosDt, criticalDt, gershgorinDt), 1e5 undamped steps at the reported
# criticalDt (the leapfrog's conserved energy stays constant, all finite), the refusal just above it, and the cost of one
# estimate against one step (interleaved). On the Zener 8 crystal also the limit with
# NewtonIntegrator damping (bisection at two values) and the forces of the step after a
# refused one. tests/test_yade_timestep.py judges.
import time

import numpy as np
from common import *
from yade import PyRunner, AnisoBondVolumetric, NewtonIntegrator

from crystal_dem import polycrystal

out = {}
VOL = None
ENERGY = []  # filled by a PyRunner (runs in this module's namespace)


def total_energy():
    e = utils.kineticEnergy() + ys.law().elasticEnergy()
    return e + (VOL.energy if VOL is not None else 0.0)


def leapfrog_energy():
    """The quadratic form the leapfrog conserves exactly on a linear system,
    1/2 v_(n-1/2) M v_(n+1/2) + U(x_n), translations and rotations: sampled right before
    NewtonIntegrator, v_(n+1/2) = v_(n-1/2) + dt M^-1 f_n from this step's forces. The plain
    kinetic + elastic energy swings by a factor up to 1/(1 - (dt/dt_limit)^2), 13 at
    0.96 of the limit, so its maximum over a window depends on which steps are sampled."""
    dt, e = O.dt, 0.0
    for b in O.bodies:
        m, inertia = b.state.mass, vec(b.state.inertia)
        v, w = vec(b.state.vel), vec(b.state.angVel)
        f, t = vec(O.forces.f(b.id)), vec(O.forces.t(b.id))
        e += 0.5 * m * v @ (v + dt * f / m) + 0.5 * np.sum(inertia * w * (w + dt * t / inertia))
    return e + ys.law().elasticEnergy() + (VOL.energy if VOL is not None else 0.0)


def blows_up(dt, s0, e0, steps=3000):
    """Does the run from s0 at dt reach 100x the start energy e0 (or NaN, or an error)?
    e0 is passed in, not taken after restore(s0): VOL.energy is the engine's value of its
    last step, i.e. of the previous trial's end (after a blow-up, a huge number)."""
    restore(s0)
    O.dt = dt
    it = O.iter
    try:
        O.run(steps, True)
    except RuntimeError:  # the guard's NaN check stops a run that blew up
        return True
    assert O.iter == it + steps, (O.iter, it)
    e = total_energy()
    return not np.isfinite(e) or e > 100 * e0


def bisect(f, lo=0.9, hi=1.1, halvings=11):
    """The stability limit by bisection, in the units of f's argument (f(x): blows up at x?)."""
    stable_lo, unstable_hi = not f(lo), f(hi)
    for _ in range(halvings):
        mid = 0.5 * (lo + hi)
        if f(mid):
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi), stable_lo, unstable_hi


def max_force():
    return max(float(np.linalg.norm(vec(O.forces.f(b.id)))) for b in O.bodies)


def scene(name, A, positions, quats, volumetric=False):
    global VOL
    VOL = AnisoBondVolumetric(lambdaV=100e9, volumeFactor=1 / 0.74, label="vol") if volumetric else None
    out[f"{name}_bonds"] = bonded_cluster(A, positions, quats, extra=[VOL] if volumetric else [])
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
    e0 = utils.kineticEnergy() + ys.law().elasticEnergy()  # at formation: no volumetric energy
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
    # sampled right before NewtonIntegrator: the bond, contact and volumetric energies of the
    # same positions x_n (VOL.energy is the engine's value of this step), and the leapfrog's
    # conserved form of the velocities
    eng = list(O.engines)
    eng.insert(len(eng) - 1, PyRunner(command="ENERGY.append(leapfrog_energy())", iterPeriod=100, label="energy_probe"))
    O.engines = eng
    it = O.iter
    O.run(100000, True)
    O.engines = [e for e in O.engines if e.label != "energy_probe"]
    out[f"{name}_long_steps"] = O.iter - it
    E = np.array(ENERGY)
    w = len(E) // 10
    out[f"{name}_long_finite"] = bool(np.all(np.isfinite(E))) and all(
        np.all(np.isfinite(vec(b.state.pos))) for b in O.bodies)
    out[f"{name}_long_growth"] = float(E[-w:].max() / E[:w].max())
    out[f"{name}_long_drift"] = float(np.abs(E / E[0] - 1).max())
    if name == "A8.0":
        damped(name, g, s0, e0)
    # refused just above the reported step
    restore(s0)
    O.dt = 1.001 * g.criticalDt
    out[f"{name}_refused"] = errtext(O.step)
    # measured stability limit by bisection around the Lanczos limit estimate
    g.timeStepPolicy = "off"
    L = g.lanczosDt
    f, out[f"{name}_stable_at_lo"], out[f"{name}_unstable_at_hi"] = bisect(lambda x: blows_up(x * L, s0, e0))
    out[f"{name}_limit"] = f * L
    # a trial that blew up (with the volumetric term: an inverted site raised) must leave
    # nothing behind: the next step from s0 has the formation state's forces (round-off)
    blows_up(1.1 * L, s0, e0)
    restore(s0)
    O.dt = 1e-30
    O.step()
    out[f"{name}_force_after_blowup"] = max_force()
    g.timeStepPolicy = "error"


def damped(name, g, s0, e0):
    """YADE's local damping scales accelerations by 1 -+ damping; the guard divides both
    estimates by sqrt(1 + damping). Measured: the guard's figures at damping 0.2 and 0.4, the
    limit by bisection, 20000 damped steps at the reported step (0.2, 0.4, 0.8), and the
    forces of the step after a refused step (they must not carry the refused step's)."""
    newton = ys._engine(NewtonIntegrator)
    L0, G0 = g.lanczosDt, g.gershgorinDt
    for d in (0.2, 0.4, 0.8):
        newton.damping = d
        restore(s0)  # the estimate is of the current state: not of a blown-up trial's end
        O.dt = 1e-12
        O.step()  # the guard sees the new damping and recomputes
        out[f"{name}_damping{d}_seen"] = g.damping
        out[f"{name}_damping{d}_lanczos_ratio"] = g.lanczosDt / L0
        out[f"{name}_damping{d}_gershgorin_ratio"] = g.gershgorinDt / G0
        out[f"{name}_damping{d}_crit"] = g.criticalDt
        out[f"{name}_damped{d}"] = blows_up(g.criticalDt, s0, e0, steps=20000)
        out[f"{name}_damped{d}_energy_ratio"] = float(total_energy() / e0)
        if d < 0.5:
            g.timeStepPolicy = "off"
            pred = L0 / np.sqrt(1 + d)
            f, lo_ok, hi_ok = bisect(lambda x: blows_up(x * pred, s0, e0))
            out[f"{name}_damping{d}_limit_over_pred"] = f
            out[f"{name}_damping{d}_bracketed"] = lo_ok and hi_ok
            g.timeStepPolicy = "error"
    newton.damping = 0.0
    restore(s0)
    O.dt = 1e-12
    O.step()
    out[f"{name}_damping_reset"] = g.lanczosDt / L0
    # a refused step must not leave its forces to the next: forces of one step from a
    # strained state, clean and right after a refusal there
    restore(s0)
    O.dt = 0.5 * g.criticalDt
    O.run(37, True)
    s1 = state()
    O.dt = 1e-30
    O.step()
    clean = [vec(O.forces.f(b.id)) for b in O.bodies]
    restore(s1)
    O.dt = 1.5 * g.criticalDt
    out[f"{name}_refused_strained"] = errtext(O.step)
    restore(s1)
    O.dt = 1e-30
    O.step()
    after = [vec(O.forces.f(b.id)) for b in O.bodies]
    scale = max(np.linalg.norm(c) for c in clean)
    out[f"{name}_force_scale"] = float(scale)
    out[f"{name}_force_after_refusal"] = float(max(np.linalg.norm(a - c) for a, c in zip(after, clean)) / scale)


t0 = time.time()
for A in (0.5, 8.0):
    rng = np.random.default_rng(int(A * 10))
    q = random_quat(rng)
    pts = rotated_fcc(q)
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
pts = rotated_fcc(q)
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
