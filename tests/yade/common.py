"""Shared bits of the YADE test cases (run inside YADE through scripts/yade)."""
import json
import os

import numpy as np
from yade import O, utils, Quaternion, Vector3

from crystal_dem import yadescene as ys
from crystal_dem import cubic

NI600 = (221e9, 145e9, 102e9)  # Pa, Ni at 600 C (reference.toml)
R = 1e-3


def write(result):
    """Write the case's measured figures to $CASE_OUT (JSON) for pytest to judge."""
    with open(os.environ["CASE_OUT"], "w") as f:
        json.dump(result, f, indent=1)


def errtext(fn):
    """Call fn; "no error", or "<ExceptionType>: <message>" of what it raised, for the JSON."""
    try:
        fn()
        return "no error"
    except Exception as e:
        return f"{type(e).__name__}: {e}"


def random_unit(rng):
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def random_quat(rng):
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    return Quaternion(*q)  # (w, x, y, z)


def mat3(m):
    return np.array([[m[i, j] for j in range(3)] for i in range(3)])


def qmat(q):
    return mat3(q.toRotationMatrix())


def vec(v):
    return np.array([v[0], v[1], v[2]])


def pair_scene(n, qa, qb, mat_kwargs=None, fixed=True, constants=NI600, r=R, rb=None):
    """Two spheres of radii r and rb (default r) touching along unit n, bonded; returns their ids."""
    rb = r if rb is None else rb
    O.reset()
    mat = O.materials.append(ys.material(*constants, **(mat_kwargs or {})))
    a = utils.sphere((0, 0, 0), r, material=mat, fixed=fixed)
    b = utils.sphere(tuple((r + rb) * np.asarray(n)), rb, material=mat, fixed=fixed)
    ids = O.bodies.append([a, b])
    O.bodies[ids[0]].state.ori = qa
    O.bodies[ids[1]].state.ori = qb
    O.engines = ys.engines(detection=1.01)  # touching to round-off: detect with a margin
    O.dt = 1e-9
    nb = ys.bond_now()
    assert nb == 1, nb
    return ids


def fcc_cluster(a0, cells=1):
    """Positions of an FCC block (lattice constant a0) with nearest neighbours 2R apart."""
    base = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    pts = []
    for i in range(cells + 1):
        for j in range(cells + 1):
            for k in range(cells + 1):
                for b in base:
                    p = (np.array([i, j, k]) + b)
                    if np.all(p <= cells + 1e-9):
                        pts.append(p * a0)
    return np.unique(np.round(np.array(pts), 12), axis=0)


# --- state snapshots and free bonded clusters (time-step cases: case_timestep*.py) ---
def state():
    """Copies of every body's position, orientation, velocity and angular velocity."""
    return [(Vector3(b.state.pos), Quaternion(b.state.ori), Vector3(b.state.vel), Vector3(b.state.angVel)) for b in O.bodies]


def restore(s):
    """Put back a state() snapshot (the bonds, their formation state and O.iter are kept)."""
    for b, (x, q, v, w) in zip(O.bodies, s):
        b.state.pos, b.state.ori, b.state.vel, b.state.angVel = x, q, v, w


def zener_constants(A, C11=221e9):
    """(C11, C12, C44) of a cubic crystal of Zener ratio A = 2 C44/(C11 - C12): C44 = 120 GPa
    for A > 1, 40 GPa otherwise (the hard-anisotropy clusters of the time-step cases)."""
    C44 = 120e9 if A > 1 else 40e9
    return C11, C11 - 2 * C44 / A, C44


def rotated_fcc(q, cells=1):
    """FCC block of nearest neighbours 2R (fcc_cluster), turned with the crystal orientation q."""
    return [qmat(q) @ p for p in fcc_cluster(2 * np.sqrt(2) * R, cells=cells)]


def bonded_cluster(A, positions, quats, extra=()):
    """O.reset(), then a free cluster of spheres of radius R at positions with orientations
    quats, of the Zener-A material, engines ys.engines(detection=1.01, extra=extra),
    O.dt = 1e-12 and all touching pairs bonded; returns the number of bonds."""
    O.reset()
    mat = O.materials.append(ys.material(*zener_constants(A)))
    for p, q in zip(positions, quats):
        b = utils.sphere(tuple(p), R, material=mat)
        b.state.ori = q
        O.bodies.append(b)
    O.engines = ys.engines(detection=1.01, extra=list(extra))
    O.dt = 1e-12
    return ys.bond_now()
