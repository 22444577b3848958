# PeriCollideTrigger (yade_plugins/ColliderTrigger.hpp) against YADE's collider run in every
# step, in a periodic cell whose size changes (docs/performance.md, "The tensile test's step").
# YADE's own engines only (FrictMat spheres, no bonds), one process, each variant built afresh:
#   every  the collider in every step (YADE's test: the cell's edge moves faster than 1 m/s)
#   on     PeriCollideTrigger before the collider
#   nocell the trigger without its cell term (cellTerm=False): the per-body test alone
# Scenes:
#   kinematic  non-dynamic spheres that drift together at 1e-9 m/s (so their sweep lengths are
#              the collider's smallest, 0.1 verletDist) in a cell shrinking along x while
#              Cell.homoDeform = 0: the spheres do not follow the cell, so pairs across the x
#              faces close in purely through the image offset, the term the per-body test misses
#   dynamic    free spheres of a random packing, homoDeform 2 (YADE's default, as in the tensile
#              test), the cell compressed laterally and pulled along z: contacts form and open
# Writes, per variant: the real interactions' count and a digest of their (id1, id2) set at every
# step, the collider's runs, the trigger's runs/skips, final positions.
#   scripts/yade tests/yade/case_collider_trigger.py [kinematic|dynamic] [steps=N]
import hashlib
import sys

import numpy as np
from yade import (O, utils, Vector3, Matrix3, ForceResetter, InsertionSortCollider, Bo1_Sphere_Aabb, InteractionLoop,
                  Ig2_Sphere_Sphere_ScGeom, Ip2_FrictMat_FrictMat_FrictPhys, Law2_ScGeom_FrictPhys_CundallStrack,
                  NewtonIntegrator, FrictMat, PeriCollideTrigger)

from common import write
from crystal_dem import packing

args = [a for a in sys.argv[1:] if not a.endswith(".py")]
scene = next((a for a in args if "=" not in a), "kinematic")
kv = dict(a.split("=", 1) for a in args if "=" in a)
steps = int(kv.get("steps", 200))
R = 1e-3


def build(variant):
    O.reset()
    O.periodic = True
    pos, radii, box = packing.random_packing(300, seed=4, radius=R)
    O.cell.setBox(box, box, box)
    mat = O.materials.append(FrictMat(young=2e11, poisson=0.3, density=8000, frictionAngle=0.3))
    for p, r in zip(pos, radii):
        # 0.97 r: a loose packing, so that contacts form (and, dynamic, open) during the run
        O.bodies.append(utils.sphere(tuple(p), 0.97 * r, material=mat))
    eng = [ForceResetter(),
           InsertionSortCollider([Bo1_Sphere_Aabb()], label="collider"),
           InteractionLoop([Ig2_Sphere_Sphere_ScGeom()], [Ip2_FrictMat_FrictMat_FrictPhys()],
                           [Law2_ScGeom_FrictPhys_CundallStrack()]),
           NewtonIntegrator(damping=0.3)]
    if variant in ("on", "nocell"):
        eng.insert(1, PeriCollideTrigger(cellTerm=(variant == "on"), label="trigger"))
    O.engines = eng
    O.dt = 0.3 * utils.PWaveTimeStep()
    if scene == "kinematic":
        O.cell.homoDeform = 0
        for b in O.bodies:
            b.dynamic = False
            b.state.vel = Vector3(1e-9, 0, 0)
        # the x edge shrinks by 2 R over the run (0.01 R per step at 200 steps): more than twice
        # the collider's first margin (verletDist = 0.5 of the smallest radius), so pairs across the
        # x faces come into contact that were not candidates at the start
        O.cell.velGrad = Matrix3(-2 * R / box / (steps * O.dt), 0, 0, 0, 0, 0, 0, 0, 0)
    else:
        rate = 0.1 / (steps * O.dt)  # 10 % lateral compression over the run
        O.cell.velGrad = Matrix3(-rate, 0, 0, 0, -rate, 0, 0, 0, 2 * rate)
        rng = np.random.default_rng(5)
        for b in O.bodies:
            b.state.vel = Vector3(*rng.normal(scale=3.0, size=3))
    return box


def contacts():
    return sorted((i.id1, i.id2) for i in O.interactions if i.isReal)


def run(variant):
    box = build(variant)
    counts, digests = [], []
    first = set(contacts())
    ever = set(first)
    col = O.engines[2] if variant in ("on", "nocell") else O.engines[1]
    for _ in range(steps):
        O.step()
        c = contacts()
        ever.update(c)
        counts.append(len(c))
        digests.append(hashlib.sha1(repr(c).encode()).hexdigest()[:16])
    out = dict(counts=counts, digests=digests, collider_runs=int(col.numAction), new_contacts=len(ever - first),
               contacts_end=len(c), edge_speed=abs(O.cell.velGrad[0, 0]) * box, verlet=float(col.verletDist),
               pos=[list(b.state.pos) for b in O.bodies], iter=O.iter)
    if variant in ("on", "nocell"):
        t = O.engines[1]
        out.update(trigger_runs=int(t.runs), trigger_skips=int(t.skips))
    return out


res = dict(scene=scene, steps=steps)
for v in ("every", "on", "nocell"):
    res[v] = run(v)
ref = np.array(res["every"]["pos"])
for v in ("on", "nocell"):
    r = res[v]
    r["first_step_differing"] = next((k for k, (a, b) in enumerate(zip(res["every"]["digests"], r["digests"])) if a != b), -1)
    r["dpos_over_R"] = float(np.abs(np.array(r["pos"]) - ref).max() / R)
for v in res:
    if isinstance(res[v], dict):
        res[v].pop("pos", None)
write(res)
