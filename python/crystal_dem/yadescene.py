"""Helpers for YADE scenes with anisotropic crystal bonds (import inside a YADE script).

The standard engine list is the one a user would write by hand; it always carries the
AnisoBondGuard, so bond errors and unstable time steps raise instead of running silently.
"""
from yade import (O, ForceResetter, InsertionSortCollider, Bo1_Sphere_Aabb, InteractionLoop,
                  Ig2_Sphere_Sphere_ScGeom6D, NewtonIntegrator, CubicCrystalMat,
                  Ip2_CubicCrystalMat_CubicCrystalMat_AnisoBondPhys,
                  Law2_ScGeom6D_AnisoBondPhys_AnisoBond, AnisoBondGuard)

GPA = 1e9


def material(C11, C12, C44, formulation="imposed", density=8400.0, **kw):
    """CubicCrystalMat from constants in Pa (contact-level)."""
    return CubicCrystalMat(C11=C11, C12=C12, C44=C44, formulation=formulation, density=density, **kw)


def engines(detection=1.0, damping=0.0, bond_new=False, radius_factor=1.0, extra_after_guard=()):
    """ForceResetter, collider, InteractionLoop (ScGeom6D + our Ip2/Law2), guard, Newton.

    detection: interaction detection factor (>1 bonds spheres that are not quite touching).
    """
    return [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb(aabbEnlargeFactor=detection, label="bo1")], label="collider"),
        InteractionLoop(
            [Ig2_Sphere_Sphere_ScGeom6D(interactionDetectionFactor=detection, label="ig2")],
            [Ip2_CubicCrystalMat_CubicCrystalMat_AnisoBondPhys(bondOnNewContacts=bond_new, radiusFactor=radius_factor, label="ip2")],
            [Law2_ScGeom6D_AnisoBondPhys_AnisoBond(label="law")],
        ),
        AnisoBondGuard(label="guard"),
        *extra_after_guard,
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
    return sum(1 for i in O.interactions if i.isReal and i.phys.bonded)


def bonds():
    return [i for i in O.interactions if i.isReal and i.phys.bonded]


def set_critical_dt(fraction=1.0):
    """O.dt = fraction * critical time step of the bonded system (from the guard's bound)."""
    O.dt = fraction * guard().computeCriticalDt()
    return O.dt
