"""Dense, isotropic random sphere packings in a periodic cube (numpy/scipy only).

Why not YADE's PeriIsoCompressor: measured here it took ~390 s for 3,000 spheres and left
coordination 2.6. Instead we jam soft spheres by energy minimisation: random centres in a
periodic box sized for a target solid fraction slightly above random close packing, then
L-BFGS on the harmonic overlap energy sum (r_i + r_j - d_ij)^2. The result is a jammed,
statistically isotropic packing with small overlaps; bonds are later made between spheres
closer than (1 + gap) (r_i + r_j). Results are cached on disk (keyed by all arguments).

Why our own minimiser: a seed must give the same packing, bit for bit, on every machine.
scipy's L-BFGS-B calls BLAS (ddot, daxpy, ...) and OpenBLAS picks its kernels by processor
(AVX-512, AVX2, SSE3, or the reference BLAS when OpenBLAS is absent); they round sums
differently, the minimisation path amplifies the difference, and the seed-1 packing of 1000
spheres came out as four different jammed states (positions apart by up to one radius;
docs/validation.md, "Reproducibility"). This module therefore uses no BLAS and no library
minimiser: every operation is an elementwise numpy operation (IEEE-exact on any processor),
every reduction is numpy's pairwise sum over a contiguous array in a fixed order, and the
overlapping pairs are sorted before they are summed, so the result depends only on the seed
and the arguments.
"""
import hashlib
import json
import os

import numpy as np
from scipy.spatial import cKDTree

CACHE = os.path.join(os.path.expanduser("~"), ".cache", "crystal-dem", "packings")
ALGORITHM = 4  # part of the cache key: bump when the generated packings change


def _sum(a):
    """Sum of a 1-D float array in a fixed order (numpy's pairwise sum, no BLAS)."""
    return float(np.add.reduce(np.ascontiguousarray(a, dtype=np.float64)))


def _dot(a, b):
    return _sum(a * b)


def _overlaps(p, radii, box, rmax):
    """Overlapping pairs (i < j, sorted), their minimum-image branch vectors, distances and
    overlaps; p wrapped into the box."""
    tree = cKDTree(p, boxsize=box)
    pairs = tree.query_pairs(2 * rmax * (1 + 1e-9), output_type="ndarray")
    if len(pairs) == 0:
        z = np.zeros(0)
        return np.zeros((0, 2), dtype=np.intp), np.zeros((0, 3)), z, z
    pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]  # order independent of the tree
    i, j = pairs[:, 0], pairs[:, 1]
    d = p[j] - p[i]
    d -= box * np.round(d / box)
    dist = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2])
    ov = radii[i] + radii[j] - dist
    m = ov > 0
    return pairs[m], d[m], dist[m], ov[m]


def _energy_grad(x, radii, box, rmax):
    """E = 1/2 sum over overlapping pairs of overlap^2, and its gradient (flat)."""
    p = x.reshape(-1, 3) % box
    pairs, d, dist, ov = _overlaps(p, radii, box, rmax)
    grad = np.zeros_like(p)
    if len(pairs) == 0:
        return 0.0, grad.ravel()
    E = 0.5 * _sum(ov * ov)
    g = (ov / dist)[:, None] * d  # dE/dx_j = -ov n ; dE/dx_i = +ov n
    np.add.at(grad, pairs[:, 0], g)  # sequential, in the sorted pair order
    np.add.at(grad, pairs[:, 1], -g)
    return E, grad.ravel()


def _lbfgs(fg, x, m=20, maxiter=3000, fdec=0.0, gtol=1e-6, c1=1e-4):
    """Minimise fg (returns f, grad) from x with L-BFGS (two-loop recursion, memory m) and a
    backtracking Armijo line search. Stops when max |grad| <= gtol, when an iteration lowers f
    by <= fdec (absolute), or after maxiter iterations. Returns (x, f, iterations)."""
    f, g = fg(x)
    S, Y, R = [], [], []
    it = 0
    for it in range(1, maxiter + 1):
        if np.abs(g).max() <= gtol:
            break
        q = g.copy()
        alpha = []
        for s, y, rho in zip(reversed(S), reversed(Y), reversed(R)):
            a = rho * _dot(s, q)
            q -= a * y
            alpha.append(a)
        if S:
            q *= _dot(S[-1], Y[-1]) / _dot(Y[-1], Y[-1])
        else:
            q *= 1.0 / max(1.0, float(np.abs(g).max()))
        for s, y, rho, a in zip(S, Y, R, reversed(alpha)):
            q += (a - rho * _dot(y, q)) * s
        p = -q
        gp = _dot(g, p)
        if not gp < 0:  # not a descent direction: restart from steepest descent
            S, Y, R = [], [], []
            p = -g / max(1.0, float(np.abs(g).max()))
            gp = _dot(g, p)
        t = 1.0
        while True:
            xn = x + t * p
            fn, gn = fg(xn)
            if fn <= f + c1 * t * gp:
                break
            t *= 0.5
            if t < 1e-12:
                return x, f, it
        s, y = xn - x, gn - g
        sy = _dot(s, y)
        if sy > 1e-12 * _dot(y, y):
            S.append(s), Y.append(y), R.append(1.0 / sy)
            if len(S) > m:
                S.pop(0), Y.pop(0), R.pop(0)
        done = f - fn <= fdec
        x, f, g = xn, fn, gn
        if done:
            break
    return x, f, it


def random_packing(n, seed=0, radius=1e-3, fuzz=0.1, fraction=0.655, info=None):
    """n spheres, radii uniform in radius*(1 +- fuzz), periodic cube. Returns
    (positions (n,3), radii (n,), box edge). Bit-identical for a given seed on any machine
    (see the module docstring). info: optional dict that receives iterations and energy."""
    n = int(n)
    if n < 2:
        raise ValueError(f"random_packing: need at least 2 spheres, got n = {n}")
    key = hashlib.sha1(json.dumps([n, seed, radius, fuzz, fraction, ALGORITHM]).encode()).hexdigest()[:16]
    path = os.path.join(CACHE, f"pack-{n}-{seed}-{key}.npz")
    if os.path.exists(path):
        z = np.load(path)
        if info is not None:
            info.update(cached=True)
        return z["pos"], z["radii"], float(z["box"])
    rng = np.random.default_rng(seed)
    u = rng.random(n)
    x0 = rng.random((n, 3))
    # Work in units of the mean radius: the minimiser's tolerances are then dimensionless.
    rr = 1 + fuzz * (2 * u - 1)
    vol = _sum((4.0 / 3.0) * np.pi * rr * rr * rr) / fraction
    b = float(f"{vol ** (1.0 / 3.0):.12e}")  # rounded: libm's pow may differ in the last bit
    rmax = float(rr.max())
    # Converged to force balance: largest residual overlap force 1e-6 radius (the mean
    # overlap is about 1e-2 radius); about 3000 iterations for 1000 spheres.
    x, E, nit = _lbfgs(lambda v: _energy_grad(v, rr, b, rmax), (x0 * b).ravel(), m=20, maxiter=6000,
                       fdec=0.0, gtol=1e-6)
    pos = (x.reshape(-1, 3) % b) * radius
    radii = rr * radius
    box = b * radius
    if info is not None:
        info.update(cached=False, iterations=nit, energy=E, max_grad=float(np.abs(_energy_grad(x, rr, b, rmax)[1]).max()))
    os.makedirs(CACHE, exist_ok=True)
    tmp = path + f".tmp{os.getpid()}.npz"
    np.savez(tmp, pos=pos, radii=radii, box=box)
    os.replace(tmp, path)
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
