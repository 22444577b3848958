"""Dense, isotropic random sphere packings in a periodic cube (numpy/scipy only).

Why not YADE's PeriIsoCompressor: measured here it took ~390 s for 3,000 spheres and left
coordination 2.6. Instead we jam soft spheres by energy minimisation: random centres in a
periodic box sized for a target solid fraction slightly above random close packing, then
L-BFGS on the harmonic overlap energy sum (r_i + r_j - d_ij)^2. The result is a jammed,
statistically isotropic packing with small overlaps; bonds are later made between spheres
closer than (1 + gap) (r_i + r_j). Results are cached on disk (keyed by all arguments).
"""
import hashlib
import json
import os

import numpy as np
from scipy.optimize import minimize
from scipy.spatial import cKDTree

CACHE = os.path.join(os.path.expanduser("~"), ".cache", "crystal-dem", "packings")


def _energy_grad(x, radii, box, rmax):
    p = x.reshape(-1, 3) % box
    tree = cKDTree(p, boxsize=box)
    pairs = tree.query_pairs(2 * rmax, output_type="ndarray")
    if len(pairs) == 0:
        return 0.0, np.zeros_like(x)
    i, j = pairs[:, 0], pairs[:, 1]
    d = p[j] - p[i]
    d -= box * np.round(d / box)
    dist = np.linalg.norm(d, axis=1)
    ov = radii[i] + radii[j] - dist
    m = ov > 0
    i, j, d, dist, ov = i[m], j[m], d[m], dist[m], ov[m]
    E = 0.5 * np.sum(ov ** 2)
    g = (ov / dist)[:, None] * d  # dE/dx_j = -ov * n ; dE/dx_i = +ov * n
    grad = np.zeros_like(p)
    np.add.at(grad, i, g)
    np.add.at(grad, j, -g)
    return E, grad.ravel()


def random_packing(n, seed=0, radius=1e-3, fuzz=0.1, fraction=0.655):
    """n spheres, radii uniform in radius*(1 +- fuzz), periodic cube. Returns
    (positions (n,3), radii (n,), box edge). Deterministic for a given seed."""
    key = hashlib.sha1(json.dumps([n, seed, radius, fuzz, fraction, 3]).encode()).hexdigest()[:16]
    path = os.path.join(CACHE, f"pack-{n}-{seed}-{key}.npz")
    if os.path.exists(path):
        z = np.load(path)
        return z["pos"], z["radii"], float(z["box"])
    rng = np.random.default_rng(seed)
    radii = radius * (1 + fuzz * (2 * rng.random(n) - 1))
    box = (np.sum(4 / 3 * np.pi * radii ** 3) / fraction) ** (1 / 3)
    x = rng.random((n, 3)) * box
    rmax = radii.max()
    res = minimize(_energy_grad, x.ravel(), args=(radii, box, rmax), jac=True, method="L-BFGS-B",
                   options=dict(maxiter=3000, ftol=1e-12, gtol=1e-10 * radius, maxcor=20))
    pos = res.x.reshape(-1, 3) % box
    os.makedirs(CACHE, exist_ok=True)
    np.savez(path, pos=pos, radii=radii, box=box)
    return pos, radii, box


def neighbour_pairs(pos, radii, box, gap=0.05):
    """Pairs (i<j) closer than (1+gap)(r_i+r_j), with minimum-image branch vectors."""
    tree = cKDTree(pos, boxsize=box)
    pairs = tree.query_pairs((1 + gap) * 2 * radii.max(), output_type="ndarray")
    d = pos[pairs[:, 1]] - pos[pairs[:, 0]]
    d -= box * np.round(d / box)
    dist = np.linalg.norm(d, axis=1)
    keep = dist < (1 + gap) * (radii[pairs[:, 0]] + radii[pairs[:, 1]])
    return pairs[keep], d[keep]
