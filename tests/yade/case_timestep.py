# Hard anisotropy (Zener 0.5 and 8), free bonded FCC cluster (one rotated crystal, 14
# spheres). Measures, for each crystal:
#   - the Zener ratio of the bonds actually built (shear stiffnesses of the <110> bonds);
#   - the exact largest eigenfrequency of the bonded system, from its Hessian assembled by
#     central differences of the engine's forces and torques (mass-normalised);
#   - the measured stability limit of the integration, by bisection on dt (each trial starts
#     from the same positions, orientations and velocities);
#   - energy boundedness at the guard's critical step, and the refusal above it.
import numpy as np
from common import *
from yade import PyRunner

out = {}


def total_energy():
    return utils.kineticEnergy() + ys.law().elasticEnergy()


def measured_zener(Q):
    """2 C44/(C11-C12) from the shear stiffnesses of the built <110> bonds: along
    m = <110> the Christoffel tensor has shear eigenvalues C44 (along the zero axis of m)
    and (C11 - C12)/2 (along the other in-plane direction)."""
    ratios = []
    for i in ys.bonds():
        K = Q.T @ mat3(i.phys.stiffness) @ Q
        m = Q.T @ vec(i.phys.normal0)
        k = int(np.argmin(np.abs(m)))
        assert abs(m[k]) < 1e-9  # nearest neighbours of FCC: <110>
        e = np.eye(3)[k]
        t = np.cross(m, e)
        ratios.append((e @ K @ e) / (t @ K @ t))
    return np.array(ratios)


def hessian_omega_max(h_rel=1e-6):
    """sqrt of the largest eigenvalue of M^-1/2 H M^-1/2 (6 DOF per body)."""
    n = len(O.bodies)
    s0 = state()
    dt = O.dt
    O.dt = 1e-30  # forces only; nothing moves
    H = np.zeros((6 * n, 6 * n))
    for i in range(n):
        for k in range(6):
            cols = []
            for sgn in (1, -1):
                restore(s0)
                b = O.bodies[i]
                if k < 3:
                    d = np.zeros(3); d[k] = sgn * h_rel * R
                    b.state.pos = b.state.pos + Vector3(*d)
                    h = h_rel * R
                else:
                    b.state.ori = Quaternion(Vector3(*np.eye(3)[k - 3]), sgn * h_rel) * b.state.ori
                    h = h_rel
                O.step()
                cols.append(np.concatenate([np.concatenate([vec(O.forces.f(j)), vec(O.forces.t(j))]) for j in range(n)]))
            H[:, 6 * i + k] = -(cols[0] - cols[1]) / (2 * h)
    restore(s0)
    O.dt = dt
    m = np.concatenate([[b.state.mass] * 3 + list(vec(b.state.inertia)) for b in O.bodies])
    Hm = H / np.sqrt(np.outer(m, m))
    asym = np.abs(Hm - Hm.T).max() / np.abs(Hm).max()
    return float(np.sqrt(np.linalg.eigvalsh(0.5 * (Hm + Hm.T)).max())), float(asym)


def blows_up(f, s0, crit, steps=3000):
    restore(s0)
    O.dt = f * crit
    e0 = total_energy()
    try:
        O.run(steps, True)
    except RuntimeError:  # the guard's NaN check stops a run that blew up
        return True
    e = total_energy()
    return not np.isfinite(e) or e > 100 * e0


for A in (0.5, 8.0):
    rng = np.random.default_rng(int(A * 10))
    q = random_quat(rng)
    pts = rotated_fcc(q)  # the lattice turned with the crystal
    nb = bonded_cluster(A, pts, [q] * len(pts))
    z = measured_zener(qmat(q))
    out[f"A{A}_bonds"] = nb
    out[f"A{A}_zener_min"], out[f"A{A}_zener_max"] = float(z.min()), float(z.max())
    ys.guard().estimate = "gershgorin"  # this case measures the bound's margin
    crit = ys.guard().computeCriticalDt()
    out[f"A{A}_crit"] = crit
    wmax, asym = hessian_omega_max()
    out[f"A{A}_hessian_asym"] = asym
    out[f"A{A}_dt_exact"] = 2 / wmax  # leapfrog limit of the linearised system
    # random thermal-like start, the same for every trial
    for b in O.bodies:
        b.state.vel = Vector3(*(1e-3 * rng.normal(size=3)))
        b.state.angVel = Vector3(*(1.0 * rng.normal(size=3)))
    s0 = state()
    # bounded energy at the guard's step, 20000 steps
    O.dt = crit
    E = []
    O.engines = O.engines + [PyRunner(command="E.append(total_energy())", iterPeriod=10)]
    O.run(20000, True)
    O.engines = O.engines[:-1]
    E = np.array(E)
    w = len(E) // 10
    out[f"A{A}_growth"] = float(E[-w:].max() / E[:w].max())
    # refused above the bound
    restore(s0)
    O.dt = 1.5 * crit
    try:
        O.step()
        out[f"A{A}_refused"] = ""
    except RuntimeError as e:
        out[f"A{A}_refused"] = str(e)
    # measured stability limit (in units of the guard's step), by bisection
    ys.guard().timeStepPolicy = "off"
    lo = 1.0
    out[f"A{A}_stable_at_1"] = not blows_up(lo, s0, crit)
    hi = next((f for f in (1.5, 2, 3, 4, 6, 8, 12) if blows_up(f, s0, crit)), None)
    out[f"A{A}_first_unstable"] = hi
    if hi is not None:
        lo = hi / 2 if hi > 1.5 else 1.0
        for _ in range(14):
            mid = 0.5 * (lo + hi)
            if blows_up(mid, s0, crit):
                hi = mid
            else:
                lo = mid
        out[f"A{A}_limit"] = 0.5 * (lo + hi)  # measured limit / criticalDt
    ys.guard().timeStepPolicy = "error"
write(out)
