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


# ---- a packing generator whose cost grows as N (issue 11, item 5) ----

FAST_ALGORITHM = 1  # part of fast_packing's cache key: bump when its packings change


def fast_packing(n, seed=0, radius=1e-3, fuzz=0.1, fraction=0.655, ftol=5e-4, maxiter=20000, skin=0.4,
                 progress=False, info=None, cache=True):
    """n spheres, radii uniform in radius*(1 +- fuzz), periodic cube at solid fraction
    `fraction`, jammed like random_packing but at a cost that grows as n: a few thousand
    spheres to a million. Returns (positions (n,3), radii (n,), box edge).

    Why another generator: random_packing minimises with L-BFGS and a k-d tree rebuilt at every
    energy evaluation (151 s for 1e4 spheres, its line search evaluates several times per
    iteration). Here the same soft-sphere energy 1/2 sum overlap^2 is relaxed by FIRE (Bitzek
    et al., PRL 97, 170201 (2006): damped dynamics whose velocity is turned towards the force
    and reset when the power F.v turns negative) over a Verlet list: pairs within
    r_i + r_j + skin, rebuilt only when a sphere has moved skin/2 since the last build, the
    spheres re-ordered by cell at each rebuild so that neighbours are near in memory. Each
    iteration is then O(n) numpy work, and the iteration count does not grow with n: the
    stopping rule is the root-mean-square residual force, an average (a maximum over n spheres
    would grow with n). ftol is in units of mean radius x overlap stiffness; at 5e-4 the
    residual force is ~5 % of the mean contact force (mean overlap ~1.1e-2 radius).

    Force balance matters little for bonded scenes: bonds form stress-free at the packing's
    geometry (the law is total-Lagrangian), so the packing only sets the bond network, whose
    coordination (8.25 at gap 0.05) and isotropy match random_packing's (tests/test_packing.py).

    Reproducible: elementwise numpy, fixed-order reductions (np.add.reduce, np.bincount),
    pairs sorted before use, so a seed gives the same bits on a machine (and, as for
    random_packing, no BLAS call). Not the same packing as random_packing for the same seed.
    progress: print a line every 200 iterations to stderr. info: dict that receives
    iterations, rebuilds, residual forces, overlaps and the cpu and wall seconds."""
    import sys
    import time
    n = int(n)
    if n < 2:
        raise ValueError(f"fast_packing: need at least 2 spheres, got n = {n}")
    for name, v in (("radius", radius), ("fraction", fraction), ("ftol", ftol), ("skin", skin)):
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"fast_packing: {name} must be finite and > 0, got {v}")
    if not 0 <= fuzz < 1:
        raise ValueError(f"fast_packing: fuzz must be in [0, 1), got {fuzz}")
    if fraction >= 0.74:
        raise ValueError(f"fast_packing: solid fraction {fraction} at or above close packing (0.74)")
    key = hashlib.sha1(json.dumps([n, seed, radius, fuzz, fraction, ftol, maxiter, skin, FAST_ALGORITHM]).encode()).hexdigest()[:16]
    path = os.path.join(CACHE, f"fast-{n}-{seed}-{key}.npz")
    if cache and os.path.exists(path):
        z = np.load(path)
        if info is not None:
            info.update(cached=True)
        return z["pos"], z["radii"], float(z["box"])
    t0, c0 = time.time(), time.process_time()
    rng = np.random.default_rng(seed)
    u = rng.random(n)
    x0 = rng.random((n, 3))
    rr0 = 1 + fuzz * (2 * u - 1)  # units of the mean radius
    vol = _sum((4.0 / 3.0) * np.pi * rr0 * rr0 * rr0) / fraction
    b = float(f"{vol ** (1.0 / 3.0):.12e}")
    rmax = float(rr0.max())
    cut = 2 * rmax + skin
    if b < 2 * cut:
        raise ValueError(f"fast_packing: n = {n} spheres make a box of {b:.3g} radii, shorter than twice the "
                         f"pair cutoff {cut:.3g}: use at least ~50 spheres")
    ncell = max(1, int(b // cut))
    perm = np.arange(n)  # current slot -> original sphere
    p = [x0[:, k] * b for k in range(3)]
    v = [np.zeros(n) for _ in range(3)]
    rr = rr0

    def rebuild(p, v, rr, perm):
        # wrap, re-order by cell (neighbours near in memory), Verlet pairs with fixed image shifts
        p = [q % b for q in p]
        c = [np.minimum((q * (ncell / b)).astype(np.int64), ncell - 1) for q in p]
        order = np.argsort((c[0] * ncell + c[1]) * ncell + c[2], kind="stable")
        p, v = [q[order] for q in p], [q[order] for q in v]
        rr, perm = rr[order], perm[order]
        pr = cKDTree(np.stack(p, axis=1), boxsize=b).query_pairs(cut, output_type="ndarray")
        pr = pr[np.lexsort((pr[:, 1], pr[:, 0]))]
        I, J = pr[:, 0], pr[:, 1]
        d = [p[k][J] - p[k][I] for k in range(3)]
        S = [b * np.round(d[k] / b) for k in range(3)]
        d = [d[k] - S[k] for k in range(3)]
        # keep the pairs that can touch before the next build (each sphere moves < skin/2)
        keep = np.flatnonzero(d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < (rr[I] + rr[J] + skin) ** 2)
        I, J, S = I[keep], J[keep], [q[keep] for q in S]
        return p, v, rr, perm, I, J, S, [q.copy() for q in p], rr[I] + rr[J]

    p, v, rr, perm, I, J, S, pref, rs = rebuild(p, v, rr, perm)
    rebuilds = 1
    dt, dtmax, alpha, npos = 0.05, 0.5, 0.1, 0  # FIRE (Bitzek 2006: N_min 5, f_inc 1.1, f_dec 0.5, f_alpha 0.99)
    frms = np.inf
    it = 0
    for it in range(maxiter + 1):
        d = [p[k][J] - p[k][I] - S[k] for k in range(3)]
        dist = np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
        ov = rs - dist
        w = np.where(ov > 0, ov / dist, 0.0)  # force on j: +ov d/|d| (E = 1/2 ov^2)
        F = [np.bincount(J, w * d[k], minlength=n) - np.bincount(I, w * d[k], minlength=n) for k in range(3)]
        F2 = F[0] * F[0] + F[1] * F[1] + F[2] * F[2]
        frms = np.sqrt(_sum(F2) / n)
        if progress and it % 200 == 0:
            print(f"fast_packing n={n}: iteration {it}, rms force {frms:.3e} (target {ftol:g}), "
                  f"{rebuilds} list builds, {time.time() - t0:.1f} s", file=sys.stderr, flush=True)
        if frms < ftol or it == maxiter:
            break
        P = _sum(v[0] * F[0] + v[1] * F[1] + v[2] * F[2])
        if P > 0:
            vn = np.sqrt(_sum(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]))
            mix = alpha * vn / np.sqrt(_sum(F2))
            v = [(1 - alpha) * v[k] + mix * F[k] for k in range(3)]
            npos += 1
            if npos > 5:
                dt, alpha = min(dt * 1.1, dtmax), alpha * 0.99
        else:
            npos, dt, alpha = 0, dt * 0.5, 0.1
            v = [np.zeros(n) for _ in range(3)]
        for k in range(3):
            v[k] += dt * F[k]
        dx = [dt * v[k] for k in range(3)]
        step = np.sqrt(dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2])
        cap = np.minimum(1.0, 0.1 / np.maximum(step, 1e-300))  # at most 0.1 radius a step (early, large overlaps)
        p = [p[k] + dx[k] * cap for k in range(3)]
        moved = (p[0] - pref[0]) ** 2 + (p[1] - pref[1]) ** 2 + (p[2] - pref[2]) ** 2
        if moved.max() > (0.5 * skin) ** 2:
            p, v, rr, perm, I, J, S, pref, rs = rebuild(p, v, rr, perm)
            rebuilds += 1
    if info is not None:  # also when not relaxed (a benchmark of the iteration cost may stop early)
        info.update(cached=False, iterations=it, rebuilds=rebuilds, rms_force=float(frms),
                    cpu_seconds=time.process_time() - c0, wall_seconds=time.time() - t0)
    if not frms < ftol:
        raise RuntimeError(f"fast_packing: not relaxed after {maxiter} iterations (rms force {frms:.3g} > ftol {ftol:g}); "
                           f"raise maxiter or ftol")
    back = np.empty(n, dtype=np.intp)
    back[perm] = np.arange(n)
    pos = np.stack([(q % b)[back] for q in p], axis=1)
    ovp = ov[ov > 0]
    if info is not None:
        info.update(cached=False, iterations=it, rebuilds=rebuilds, rms_force=float(frms),
                    max_force=float(np.sqrt(F2.max())), mean_overlap=float(ovp.mean()) if len(ovp) else 0.0,
                    max_overlap=float(ovp.max()) if len(ovp) else 0.0,
                    cpu_seconds=time.process_time() - c0, wall_seconds=time.time() - t0)
    pos, radii, box = pos * radius, rr0 * radius, b * radius
    if cache:
        os.makedirs(CACHE, exist_ok=True)
        tmp = path + f".tmp{os.getpid()}.npz"
        np.savez(tmp, pos=pos, radii=radii, box=box)
        os.replace(tmp, path)
    return pos, radii, box
