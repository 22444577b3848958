# The lean bond path (issue 11 item 2): AnisoBondArray owns the formed bonds outside
# O.interactions and computes them itself; the collider is told (per-pair veto, YADE patch 01)
# not to re-create them. The same scenes are run with the default path (InteractionLoop) and the
# lean one, and compared:
#   elastic: periodic FCC crystal (108 spheres, 648 bonds), random orientation, velocities and
#            spins, the cell sheared and stretched (the periodic shift changes every step),
#            O.trackEnergy; forces, torques, displacements, bond stress, energies, the guard's
#            critical step;
#   failure: the cascade scene of case_cascade (256 spheres stretched to just below the strength
#            of the most loaded bonds) shaken by random velocities: bonds break, their pairs go
#            back into O.interactions and act as contacts;
#   collider: no bonded pair in O.interactions, also after a forced re-initialisation of the
#            collider (every overlapping pair is offered again);
#   save/load: O.saveTmp mid-run, continue, O.loadTmp, continue: the same trajectory bit for bit;
#   refused: the slip engine (not supported by the lean path).
import os
import sys

import numpy as np
from common import *
from yade import Matrix3, AnisoBondSlip, InsertionSortCollider

try:  # built only against the YADE with the collider's pair veto (CRYSTAL_DEM_LEAN=1, engines/yade.sh)
    from yade import AnisoBondArray  # noqa: F401
except ImportError:
    write(dict(unavailable="the plugin was built against a YADE without the pair-veto patch (no AnisoBondArray); "
                           "build with CRYSTAL_DEM_LEAN=1 bash engines/build.sh"))
    os._exit(0)

a0 = 2 * np.sqrt(2) * R
out = {}


def mat3(m):
    return np.array([[m[i, j] for j in range(3)] for i in range(3)])


def vec(v):
    return np.array([v[0], v[1], v[2]])


def lean_engine():
    return next(e for e in O.engines if type(e).__name__ == "AnisoBondArray")


def collider():
    return next(e for e in O.engines if isinstance(e, InsertionSortCollider))


def pairs():
    """O.interactions and, with the lean path, the bonds the AnisoBondArray holds (also those
    that broke in the last step, handed back at the next one)."""
    held = [i for e in O.engines if type(e).__name__ == "AnisoBondArray" for i in e.bonds]
    return list(O.interactions) + held


def snapshot():
    ids = [b.id for b in O.bodies]
    every = pairs()
    O.forces.f(0, sync=True)
    return dict(pos=np.array([vec(O.bodies[i].state.pos) for i in ids]),
                ori=np.array([list(O.bodies[i].state.ori) for i in ids]),
                f=np.array([vec(O.forces.f(i)) for i in ids]), t=np.array([vec(O.forces.t(i)) for i in ids]),
                stress=ys.bond_stress(), bonds=len(ys.bonds()),
                fbond=max((i.phys.normalForce + i.phys.shearForce).norm() for i in ys.bonds()),
                energy={k: O.energy[k] for k in O.energy.keys()}, elastic=ys.law().elasticEnergy(),
                contacts=sum(1 for i in every if i.isReal and not i.phys.bonded),
                broken=sum(1 for i in every if i.isReal and i.phys.broken))


def energy_diff(a, b):
    """largest difference of an O.energy entry, relative to the largest entry"""
    scale = max(abs(v) for v in b.values())
    return max(abs(a[k] - b[k]) for k in b) / scale


def rel(a, b, scale=None):
    a, b = np.asarray(a, float), np.asarray(b, float)
    s = np.abs(b).max() if scale is None else scale
    return float(np.abs(a - b).max() / s) if s > 0 else float(np.abs(a - b).max())


def elastic(lean, steps=300):
    O.reset()
    O.periodic = True
    O.cell.setBox(3 * a0, 3 * a0, 3 * a0)
    mat = O.materials.append(ys.material(*NI600))
    ys.fcc_lattice(3, a0, R, mat, orientation=ys.axis_to_z((1, 2, 3)))
    O.engines = ys.engines(detection=1.01, lean=lean)
    O.dt = 1e-12
    nb = ys.bond_now()
    O.trackEnergy = True
    ys.set_critical_dt(0.3)
    rng = np.random.default_rng(3)
    for b in O.bodies:
        b.state.vel = Vector3(*(0.05 * rng.normal(size=3)))
        b.state.angVel = Vector3(*(50.0 * rng.normal(size=3)))
    O.cell.velGrad = Matrix3(0, 20, 0, 0, 0, 0, 0, 0, 10)  # shear xy and stretch z [1/s]
    x0 = np.array([vec(b.state.pos) for b in O.bodies])
    O.run(steps, True)
    s = snapshot()
    s["nb"], s["disp"] = nb, float(np.abs(s["pos"] - x0).max())
    # recomputed now, with the lean path's bonds outside O.interactions
    s["criticalDt"] = ys.guard().computeCriticalDt()
    s["guard_bonds"] = ys.guard().bondCount
    s["interactions"] = len(O.interactions)
    if lean:
        e = lean_engine()
        held = [(i.id1, i.id2) for i in e.bonds]
        s["held"] = len(held)
        s["bond_pairs_in_container"] = sum(1 for p in held if O.interactions.has(*p))
        # forced re-initialisation of the collider: it offers every overlapping pair again
        collider().doSort = True
        O.step()
        s["after_resort_in_container"] = sum(1 for p in held if O.interactions.has(*p))
        s["after_resort_interactions"] = len(O.interactions)
        s["vetoed"] = e.vetoed
        # the guard still guards: a step above its critical step is refused
        dt = O.dt
        O.dt = 1.5 * ys.guard().criticalDt
        s["too_large_dt"] = errtext(O.step)
        O.dt = dt
    else:
        collider().doSort = True
        O.step()
        s["after_resort_interactions"] = len(O.interactions)
    return s


d, l = elastic(False), elastic(True)
out["elastic_bonds"] = [d["nb"], l["nb"], d["bonds"], l["bonds"], l["held"]]
out["elastic_disp"] = d["disp"]
out["elastic_pos"] = rel(l["pos"], d["pos"], d["disp"])  # of the largest displacement
# net forces and torques are small differences of bond forces: relative to the largest bond force
# (and that force times the sphere radius for torques)
out["elastic_force"] = rel(l["f"], d["f"], d["fbond"])
out["elastic_torque"] = rel(l["t"], d["t"], d["fbond"] * R)
out["elastic_stress"] = rel(l["stress"], d["stress"])
out["elastic_energy_keys"] = sorted(d["energy"]) == sorted(l["energy"])
out["elastic_energy"] = energy_diff(l["energy"], d["energy"])
out["elastic_energy_values"] = d["energy"]
out["elastic_elasticEnergy"] = abs(l["elastic"] / d["elastic"] - 1)
out["elastic_criticalDt"] = abs(l["criticalDt"] / d["criticalDt"] - 1)
out["guard_bonds"] = [d["guard_bonds"], l["guard_bonds"]]
out["too_large_dt"] = l["too_large_dt"]
out["container"] = dict(default=d["interactions"], lean=l["interactions"], bond_pairs_in_container=l["bond_pairs_in_container"],
                        after_resort_default=d["after_resort_interactions"], after_resort_lean=l["after_resort_interactions"],
                        after_resort_in_container=l["after_resort_in_container"], vetoed=l["vetoed"])
print("elastic", {k: v for k, v in out.items() if k.startswith("elastic")}, out["container"], flush=True)


def failure(lean, steps=800):
    n = 4
    O.reset()
    O.periodic = True
    O.cell.setBox(n * a0, n * a0, n * a0)

    def build(tensile):
        mat = O.materials.append(ys.material(*NI600, tensileStrength=tensile, friction=0.5))
        ys.fcc_lattice(n, a0, R, mat)
        O.engines = ys.engines(detection=1.01, lean=lean)
        O.dt = 1e-12
        ys.bond_now()
        F = np.diag([1, 1, 1.004])  # affine stretch along z: the perfect lattice is in equilibrium
        O.cell.hSize = Matrix3(*(F @ mat3(O.cell.hSize)).flatten())
        for b in O.bodies:
            b.state.pos = Vector3(*(F @ vec(b.state.pos)))
        O.dt = 1e-30
        O.step()

    def traction(i):
        f = i.phys.normalForce + i.phys.shearForce
        l = O.bodies[i.id2].state.pos + O.cell.hSize * Vector3(*i.cellDist) - O.bodies[i.id1].state.pos
        return -f.dot(l.normalized()) / i.phys.area  # tension positive

    build(0)
    sig = max(traction(i) for i in ys.bonds())
    O.reset()
    O.periodic = True
    O.cell.setBox(n * a0, n * a0, n * a0)
    build(1.02 * sig)
    nb = len(ys.bonds())
    O.trackEnergy = True
    ys.guard().estimate = "gershgorin"  # bonds break every few steps (case_cascade)
    ys.set_critical_dt(0.1)
    rng = np.random.default_rng(7)
    for b in O.bodies:
        b.state.vel = Vector3(*(0.3 * rng.normal(size=3)))
    x0 = np.array([vec(b.state.pos) for b in O.bodies])
    O.run(steps, True)
    s = snapshot()
    s["nb"], s["disp"] = nb, float(np.abs(s["pos"] - x0).max())
    if lean:
        e = lean_engine()
        s["handed_back"] = e.handedBack
        s["bond_pairs_in_container"] = sum(1 for i in e.bonds if O.interactions.has(i.id1, i.id2))
    return s


d, l = failure(False), failure(True)
out["failure_bonds"] = [d["nb"], l["nb"], d["bonds"], l["bonds"]]
out["failure_broken"] = [d["broken"], l["broken"], l["handed_back"]]
out["failure_contacts"] = [d["contacts"], l["contacts"]]
out["failure_disp"] = d["disp"]
out["failure_pos"] = rel(l["pos"], d["pos"], d["disp"])
out["failure_force"] = rel(l["f"], d["f"], d["fbond"])
out["failure_stress"] = rel(l["stress"], d["stress"])
out["failure_energy_keys"] = [sorted(d["energy"]), sorted(l["energy"])]
out["failure_energy"] = energy_diff(l["energy"], d["energy"])
out["failure_energy_values"] = d["energy"]
out["failure_bond_pairs_in_container"] = l["bond_pairs_in_container"]
print("failure", {k: v for k, v in out.items() if k.startswith("failure")}, flush=True)


# save / load mid-run: the continued run equals the uninterrupted one bit for bit (serial)
def lean_scene():
    O.reset()
    O.periodic = True
    O.cell.setBox(3 * a0, 3 * a0, 3 * a0)
    mat = O.materials.append(ys.material(*NI600, tensileStrength=5e9))  # AnisoPlasticBondPhys: failure state saved too
    ys.fcc_lattice(3, a0, R, mat, orientation=ys.axis_to_z((1, 1, 2)))
    O.engines = ys.engines(detection=1.01, lean=True)
    O.dt = 1e-12
    ys.bond_now()
    ys.set_critical_dt(0.3)
    rng = np.random.default_rng(11)
    for b in O.bodies:
        b.state.vel = Vector3(*(0.05 * rng.normal(size=3)))
    O.cell.velGrad = Matrix3(0, 0, 5, 0, 0, 0, 0, 0, 0)
    O.run(50, True)


lean_scene()
O.saveTmp("lean")
held_saved = len(lean_engine().bonds)
O.run(100, True)
ref = np.array([vec(b.state.pos) for b in O.bodies])
O.loadTmp("lean")
held_loaded = len(lean_engine().bonds)
in_container_loaded = sum(1 for i in lean_engine().bonds if O.interactions.has(i.id1, i.id2))
O.run(100, True)
again = np.array([vec(b.state.pos) for b in O.bodies])
out["save_load"] = dict(held_saved=held_saved, held_loaded=held_loaded, in_container_loaded=in_container_loaded,
                        max_diff=float(np.abs(again - ref).max()), vetoed=lean_engine().vetoed,
                        in_container_after=sum(1 for i in lean_engine().bonds if O.interactions.has(i.id1, i.id2)),
                        iter=O.iter)
print("save_load", out["save_load"], flush=True)

# deferred forces (AnisoBondArray.deferForces, the default): an elastic bond's forces reach its
# phys only on flush() (ys.bonds(), O.save, release()), which evaluates the bond again from the
# last step's inputs; and per-body force sums (perBodySums, the default). The same scene as on
# branch leanyade (deferForces=perBodySums=False: phys written every step, each bond's forces
# added one by one) must give the same trajectory and, once flushed, the same phys forces, bit
# for bit; O.save must write the current forces without a flush from Python.
def deferred_scene(defer, steps=60):
    O.reset()
    O.periodic = True
    O.cell.setBox(3 * a0, 3 * a0, 3 * a0)
    mat = O.materials.append(ys.material(*NI600))  # elastic bonds: the deferred kind
    ys.fcc_lattice(3, a0, R, mat, orientation=ys.axis_to_z((2, 1, 3)))
    O.engines = ys.engines(detection=1.01, lean=True)
    lean_engine().deferForces = lean_engine().perBodySums = defer
    O.dt = 1e-12
    ys.bond_now()
    ys.set_critical_dt(0.3)
    rng = np.random.default_rng(5)
    for b in O.bodies:
        b.state.vel = Vector3(*(0.05 * rng.normal(size=3)))
        b.state.angVel = Vector3(*(50.0 * rng.normal(size=3)))
    O.cell.velGrad = Matrix3(0, 10, 0, 0, 0, 0, 0, 0, -5)
    O.run(steps, True)


def phys_forces(bonds):
    return np.array([[*vec(i.phys.normalForce), *vec(i.phys.shearForce), *vec(i.phys.moment)] for i in bonds])


deferred_scene(False)
wb_pos = np.array([vec(b.state.pos) for b in O.bodies])
wb_forces = phys_forces(lean_engine().bonds)
deferred_scene(True)
d_pos = np.array([vec(b.state.pos) for b in O.bodies])
raw = phys_forces(lean_engine().bonds)  # not flushed: the forces of an earlier step
O.saveTmp("deferred")                   # preSave flushes
saved = phys_forces(lean_engine().bonds)
O.loadTmp("deferred")
loaded = phys_forces(lean_engine().bonds)
flushed = phys_forces(ys.bonds())
scale = float(np.abs(wb_forces).max())
out["deferred"] = dict(bonds=len(wb_forces), pos_diff=float(np.abs(d_pos - wb_pos).max()),
                       stale_before_flush=float(np.abs(raw - wb_forces).max()) / scale,
                       saved_diff=float(np.abs(saved - wb_forces).max()), loaded_diff=float(np.abs(loaded - wb_forces).max()),
                       flushed_diff=float(np.abs(flushed - wb_forces).max()), force_scale=scale)
print("deferred", out["deferred"], flush=True)

# refused: slip (AnisoBondSlip reads and changes the bonds in O.interactions)
O.reset()
O.periodic = True
O.cell.setBox(2 * a0, 2 * a0, 2 * a0)
mat = O.materials.append(ys.material(*NI600, tau0=100e6, crystalConstants=NI600))
ys.fcc_lattice(2, a0, R, mat)
eng = ys.engines(detection=1.01, lean=True, extra=[AnisoBondSlip(volumeFactor=1.0)])
O.engines = eng
O.dt = 1e-12
out["slip_refused"] = errtext(O.step)
write(out)
