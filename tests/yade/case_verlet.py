# The collider's sweep margin of ys.engines (yadescene.VERLET, 0.05 of the smallest radius)
# must not cost a contact: a periodic granular gas of unbonded spheres (a 300-sphere packing
# shrunk to 90 % radii, random velocities of 1 m/s, soft contacts so that a sphere travels a
# few radii in the run) collides, crosses the periodic boundary and makes and loses contacts
# all the time. Before every checked step the overlapping pairs are found by brute force from
# the positions (minimum image); after the step, each must be a real interaction (the step's
# InteractionLoop saw the positions from before it). Run at the default margin and at YADE's
# own (0.5 r), which keeps more idle candidate pairs.
#   args: steps=N (default 600), every=K (check every K-th step, default 3)
import sys

import numpy as np
from common import *
from yade import InsertionSortCollider

from crystal_dem import packing

kw = dict(a.split("=") for a in sys.argv[1:])  # not "opts": the YADE launcher's global
STEPS, EVERY = int(kw.get("steps", 600)), int(kw.get("every", 3))
pos, radii, box = packing.random_packing(300, seed=5, radius=R)


def run(verlet):
    O.reset()
    O.periodic = True
    O.cell.setBox(box, box, box)
    ys.flying_gas(pos, radii)  # soft contacts: a 1 m/s collision overlaps ~0.06 R
    O.engines = ys.engines(detection=1.0, **({} if verlet == "default" else dict(verlet=verlet)))
    O.dt = 2e-5
    col = next(e for e in O.engines if isinstance(e, InsertionSortCollider))
    r = np.array([b.shape.radius for b in O.bodies])
    cut = (r[:, None] + r[None, :]) * (1 - 1e-9)
    iu = np.triu_indices(len(r), 1)
    x0 = np.array([vec(b.state.pos) for b in O.bodies])
    missed = checked = contacts_max = 0
    idle = []
    for k in range(STEPS):
        check = k % EVERY == 0
        if check:
            x = np.array([vec(b.state.pos) for b in O.bodies])
            d = x[None, :, :] - x[:, None, :]
            d -= box * np.round(d / box)
            touching = np.linalg.norm(d, axis=2) < cut
            pairs = {(int(i), int(j)) for i, j in zip(*iu) if touching[i, j]}
        O.step()
        if check:
            real = {(min(i.id1, i.id2), max(i.id1, i.id2)) for i in O.interactions if i.isReal}
            missed += len(pairs - real)
            checked += len(pairs)
            contacts_max = max(contacts_max, len(pairs))
            idle.append(len(O.interactions) - len(real))
    x1 = np.array([vec(b.state.pos) for b in O.bodies])
    return dict(verlet=verlet, verletDist_over_R=float(col.verletDist / (0.9 * radii.min())), missed=missed,
                checked_contacts=checked, contacts_max=contacts_max, collider_runs=int(col.numAction),
                idle_pairs_median=float(np.median(idle)),
                travel_median_over_R=float(np.median(np.linalg.norm(x1 - x0, axis=1)) / R),  # unwrapped positions
                steps=STEPS, finite=bool(np.isfinite(x1).all()))


write(dict(default=run("default"), yade=run(None), verlet_const=ys.VERLET))
