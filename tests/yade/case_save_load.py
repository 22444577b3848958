# O.save / O.load mid-run (issue 11, item 7), serial: a periodic single crystal strained by
# the cell, (a) elastic bonds only, (b) with the volumetric term and slipping bonds (linear
# hardening). Run A: N1 + N2 steps. Run B: N1 steps, O.save to a file, O.load it, N2 more
# steps. Compared: positions, orientations, velocities, bond forces, plastic displacements
# and accumulated slip of every bond: bit for bit in both (measured 2026-12-15). Before the
# two engines kept their bond lists in a canonical order, (b) differed by 5e-9 N in the bond
# forces: their lists followed the interaction container's order at the time they were
# built, which the collider's erasures change and a load resets.
import os
import tempfile

import numpy as np
from common import *
from yade import AnisoBondSlip, AnisoBondVolumetric, Matrix3, Vector3

a0 = 2 * np.sqrt(2) * R
vf = (a0 ** 3 / 4) / (4 / 3 * np.pi * R ** 3)
N1, N2 = 300, 300


def build(full):
    O.reset()
    O.periodic = True
    O.cell.setBox(3 * a0, 3 * a0, 3 * a0)
    kw = dict(tau0=30e6, hardening="linear", h0=2e9, crystalConstants=NI600) if full else {}
    mat = O.materials.append(ys.material(*NI600, **kw))
    ys.fcc_lattice(3, a0, R, mat, orientation=ys.axis_to_z((1, 2, 3)))
    rng = np.random.default_rng(2)
    for b in O.bodies:  # break the lattice symmetry so every bond has its own history
        b.state.pos = b.state.pos + Vector3(*(0.01 * R * rng.normal(size=3)))
    vol = AnisoBondVolumetric(lambdaV=50e9, volumeFactor=vf, label="vol")
    slip = AnisoBondSlip(volumeFactor=vf, label="slip")
    O.engines = ys.engines(detection=1.01, extra=[vol, slip] if full else [])
    O.dt = 1e-12
    ys.bond_now()
    ys.set_critical_dt(0.5)
    O.cell.velGrad = Matrix3(0, 0, 0, 0, 0, 0, 0, 0, 3e-3 / ((N1 + N2) * O.dt))


def state():
    bodies = np.array([[*b.state.pos, *b.state.ori, *b.state.vel, *b.state.angVel] for b in O.bodies])
    bonds = sorted((i.id1, i.id2, *i.phys.normalForce, *i.phys.shearForce, *getattr(i.phys, "plasticDisp", (0, 0, 0)),
                    getattr(i.phys, "slipGamma", 0))
                   for i in O.interactions if i.isReal and getattr(i.phys, "bonded", False))
    return bodies, np.array(bonds)


out = {}
for full in (False, True):
    build(full)
    O.run(N1 + N2, True)
    ref_bodies, ref_bonds = state()
    slipping = sum(1 for i in O.interactions if i.isReal and getattr(i.phys, "slipping", False))
    build(full)
    O.run(N1, True)
    path = os.path.join(tempfile.mkdtemp(), "mid.bin.gz")
    O.save(path)
    O.load(path)
    O.run(N2, True)
    bodies, bonds = state()
    d = np.abs(bodies - ref_bodies).max(axis=0)
    out["full" if full else "elastic"] = {
        "pos": float(d[:3].max()), "ori": float(d[3:7].max()), "vel": float(d[7:10].max()), "angvel": float(d[10:].max()),
        "bonds": float(np.abs(bonds - ref_bonds).max()) if bonds.shape == ref_bonds.shape else None,
        "bond_count": [len(ref_bonds), len(bonds)], "slipping_last_step": slipping,
        "gamma_max": float(ref_bonds[:, -1].max()), "force_scale": float(np.abs(ref_bonds[:, 2:8]).max())}
write(out)
