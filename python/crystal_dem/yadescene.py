"""Helpers for YADE scenes with anisotropic crystal bonds (import inside a YADE script).

The standard engine list is the one a user would write by hand; it always carries the
AnisoBondGuard, so bond errors and unstable time steps raise instead of running silently.
"""
import math

import numpy as np
from yade import (O, Vector3, Quaternion, utils, ForceResetter, InsertionSortCollider, Bo1_Sphere_Aabb, InteractionLoop,
                  Ig2_Sphere_Sphere_ScGeom6D, NewtonIntegrator, CubicCrystalMat,
                  Ip2_CubicCrystalMat_CubicCrystalMat_AnisoBondPhys,
                  Law2_ScGeom6D_AnisoBondPhys_AnisoBond, AnisoBondGuard)

def axis_to_z(hkl):
    """Quaternion (crystal -> global) that turns the crystal direction hkl onto global z: the
    orientation of a single crystal loaded along hkl by a test that pulls along z."""
    a = np.array(hkl, float) / np.linalg.norm(hkl)
    z = np.array([0, 0, 1.0])
    v = np.cross(a, z)
    s, c = np.linalg.norm(v), a @ z
    if s < 1e-12:
        return Quaternion(1, 0, 0, 0) if c > 0 else Quaternion(Vector3(1, 0, 0), math.pi)
    return Quaternion(Vector3(*(v / s)), float(math.atan2(s, c)))


def material(C11, C12, C44, formulation="imposed", density=8400.0, **kw):
    """CubicCrystalMat from constants in Pa (contact-level)."""
    return CubicCrystalMat(C11=C11, C12=C12, C44=C44, formulation=formulation, density=density, **kw)


# The collider's sweep (Verlet) margin of ys.engines, as a fraction of the smallest sphere
# radius (InsertionSortCollider.verletDist = -VERLET). YADE's own default is 0.5: on a bonded
# 10,000-sphere packing that leaves 119,303 idle candidate pairs (bounding boxes overlapping, no
# contact) beside 41,382 bonds, and the InteractionLoop visits every one of them each step.
# A bonded crystal barely moves its spheres relative to the cell, so a tight margin costs
# almost no extra collider runs (a straining periodic cell makes YADE run it every step at any
# margin); only free-flying pieces pay: 1.06x at 0.05 r, 1.37x at 0.02 r (pass verlet=0.2
# there). Chosen from the sweep of docs/performance.md ("The tight Verlet margin as the
# default", 2026-12-15: 18-34 % cheaper elastic steps, 4-18 % with slip under tension). Any margin gives the same contacts (the collider
# re-runs before a body leaves its margin); only the interactions' order in the container, hence
# the round-off of the sums, depends on it.
VERLET = 0.05


def engines(detection=1.0, damping=0.0, bond_new=False, radius_factor=1.0, extra=(), verlet=VERLET, lean=False):
    """ForceResetter, collider, InteractionLoop (ScGeom6D + our Ip2/Law2),
    extra engines (e.g. AnisoBondVolumetric), guard, Newton.

    detection: interaction detection factor (>1 bonds spheres that are not quite touching).
    verlet: the collider's sweep margin as a fraction of the smallest sphere radius (VERLET;
    None: YADE's default, 0.5; 0: no margin, the collider runs every step).
    The guard comes after the extra engines so that its NaN check and time-step bound see
    their forces and stiffness (it refuses to run before an AnisoBondVolumetric).
    lean: the lean bond path (issue 11 item 2, docs/usage.md): an AnisoBondArray (label
    "lean") right after ForceResetter owns and computes the formed bonds outside
    O.interactions (elastic and breaking bonds; it refuses slip, creep and the volumetric term).
    Needs YADE with engines/patches/yade/01 (the collider's per-pair veto): build with
    CRYSTAL_DEM_LEAN=1 bash engines/build.sh (else ImportError: no AnisoBondArray). Elastic bonds'
    phys forces are written only when read (AnisoBondArray.flush(), which bonds() calls).
    """
    collider = InsertionSortCollider([Bo1_Sphere_Aabb(aabbEnlargeFactor=detection, label="bo1")], label="collider")
    if verlet is not None:
        if not (math.isfinite(verlet) and verlet >= 0):
            raise ValueError(f"verlet={verlet}: the sweep margin must be a finite fraction >= 0 of the smallest radius")
        # negative: YADE multiplies it by the smallest sphere radius at the collider's first run
        collider.verletDist = -float(verlet) if verlet > 0 else 0.0
    return [
        ForceResetter(),
        *([_lean_engine()] if lean else []),
        collider,
        InteractionLoop(
            [Ig2_Sphere_Sphere_ScGeom6D(interactionDetectionFactor=detection, label="ig2")],
            [Ip2_CubicCrystalMat_CubicCrystalMat_AnisoBondPhys(bondOnNewContacts=bond_new, radiusFactor=radius_factor, label="ip2")],
            [Law2_ScGeom6D_AnisoBondPhys_AnisoBond(label="law")],
        ),
        *extra,
        AnisoBondGuard(label="guard"),
        NewtonIntegrator(damping=damping, label="newton"),
    ]


def _engine(cls):
    for e in O.engines:
        if isinstance(e, cls):
            return e
        if isinstance(e, InteractionLoop):
            for f in list(e.physDispatcher.functors) + list(e.lawDispatcher.functors):
                if isinstance(f, cls):
                    return f
    raise LookupError(f"no {cls.__name__} in O.engines")


def ip2():
    return _engine(Ip2_CubicCrystalMat_CubicCrystalMat_AnisoBondPhys)


def law():
    return _engine(Law2_ScGeom6D_AnisoBondPhys_AnisoBond)


def guard():
    return _engine(AnisoBondGuard)


def bond_now():
    """Form bonds on every interaction the collider finds, in one step with dt=0 motion-free.

    The step runs with O.dt tiny so nothing moves; returns the number of bonds."""
    dt = O.dt
    O.dt = 1e-30
    ip2().bondNow = True
    O.step()
    O.dt = dt
    return len(bonds())


def _lean_engine():
    from yade import AnisoBondArray  # only with the lean path (a plugin class of this project)
    return AnisoBondArray(label="lean")


def bonds():
    """The formed bonds: those in O.interactions and, with the lean path, those the
    AnisoBondArray holds outside it (its .bonds, sorted by ids)."""
    held = []
    for e in O.engines:
        if type(e).__name__ == "AnisoBondArray":
            e.flush()  # the engine keeps the last step's forces in its own array (deferForces)
            held += [i for i in e.bonds if i.isReal and i.phys.bonded]
    return [i for i in O.interactions if i.isReal and i.phys.bonded] + held


def bond_density():
    """rho = sum A_b L_b / V of the current bonds (the packing factor of the affine predictor,
    crystal_dem.calibrate)."""
    return float(sum(i.phys.area * i.phys.length0 for i in bonds()) / O.cell.volume)


def set_critical_dt(fraction=1.0):
    """O.dt = fraction * critical time step of the bonded system (from the guard's bound)."""
    O.dt = fraction * guard().computeCriticalDt()
    return O.dt


def bond_stress():
    """Cauchy stress (tension positive) of the bonds in a periodic cell:
    sigma = -(1/V) sum sym(f_2 (x) l_12), f_2 the bond force on body 2, l_12 = x_2 + shift - x_1."""
    h = O.cell.hSize
    S = np.zeros((3, 3))
    for i in bonds():
        f = i.phys.normalForce + i.phys.shearForce
        l = O.bodies[i.id2].state.pos + h * Vector3(*i.cellDist) - O.bodies[i.id1].state.pos
        S -= np.outer([f[0], f[1], f[2]], [l[0], l[1], l[2]])
    return 0.5 * (S + S.T) / O.cell.volume


def flying_gas(pos, radii, seed=7):
    """Unbonded spheres at 90 % of the packing's radii with soft contact-level constants
    (k_n ~ 1e4 N/m: a 1 m/s collision overlaps ~0.06 r), each flying at 1 m/s in a random
    direction: the worst case of a tight collider margin (broken pieces, granular flow).
    The scene of scripts/bench_law.py's margin sweep and of tests/yade/case_verlet.py.
    Returns the number of spheres."""
    mat = O.materials.append(material(4.6e7, 0, 1.41e8, aspectN=2.0, aspectS=0.5, friction=0.3))
    rng = np.random.default_rng(seed)
    for p, r in zip(pos, radii):
        b = utils.sphere(tuple(p), 0.9 * r, material=mat)
        b.state.vel = Vector3(*rng.normal(size=3) / np.sqrt(3))
        O.bodies.append(b)
    return len(pos)


def fcc_lattice(cells, a0, radius, material, orientation=None):
    """Spheres on an FCC lattice of cells^3 unit cells (offset by a0/4), as LIGGGHTS'
    `lattice fcc a0 origin 0.25 0.25 0.25` + `create_atoms` lays them out; returns ids."""
    base = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]]) + 0.25
    ids = []
    for i in range(cells):
        for j in range(cells):
            for k in range(cells):
                for b in base:
                    s = utils.sphere(tuple((np.array([i, j, k]) + b) * a0), radius, material=material)
                    if orientation is not None:
                        s.state.ori = orientation
                    ids.append(O.bodies.append(s))
    return ids
