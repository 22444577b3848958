"""Exact quasi-static stiffness of a bonded packing, linearised (numpy/scipy, no YADE).

Why: the elasticity virtual test relaxes the particles by damped dynamics until the stress
settles (tolerance 1e-4); to tell a model error from a relaxation error, and to compare
grain-boundary rules in seconds instead of DEM runs, this module solves the relaxation
exactly. At the stress-free reference every bond's energy is quadratic in the particles'
displacements u and small rotations theta (docs/theory.md, "Kinematics"):

    E_b = 1/2 d.K d + 1/2 (th_b - th_a).K_rot (th_b - th_a),
    d   = u_b + th_b x arm_b - u_a - th_a x arm_a + eps l        (eps: the imposed strain)

with K_rot = k_bend (I - n n) + k_twist n n, and the volumetric term of a site i is
1/2 lambda_v V_i (tr dF_i)^2, tr dF_i = sum_j g_j.(u_j - u_i + eps l_j) (ln J = tr dF to
first order). Summing, E = 1/2 x.H x + x.B e + 1/2 e.A e for the Voigt strain e, and
minimising over the fluctuations x gives the relaxed stiffness C = (A - B^T H^-1 B) / V
(A / V: the affine one). Bond tensors, arms, bending and twisting stiffnesses, the
grain-boundary rules and the volumetric sites follow crystal_bond/ (bond.hpp, stiffness.hpp,
volumetric.hpp); tests/yade/case_poly_elastic.py checks this against the engine.
"""
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla
from scipy.spatial.transform import Rotation

from . import cubic, packing

RULES = ("series", "voigt", "hill", "dominant")


def _skew(a):
    z = np.zeros((len(a), 3, 3))
    z[:, 0, 1], z[:, 0, 2], z[:, 1, 2] = -a[:, 2], a[:, 1], -a[:, 0]
    return z - z.transpose(0, 2, 1)


def _strain_map(l):
    """(m, 3, 6): eps_k l for the six Voigt strains (engineering shear)."""
    out = np.zeros((len(l), 3, 6))
    for k, (i, j) in enumerate(cubic.VOIGT):
        e = np.zeros((3, 3))
        e[i, j] = e[j, i] = 1.0 if i == j else 0.5
        out[:, :, k] = l @ e.T
    return out


def combine(rule, Ta, Tb, fa):
    """Grain-boundary rules of crystal_bond/stiffness.hpp, vectorised over bonds."""
    f = fa[:, None, None]
    V = f * Ta + (1 - f) * Tb
    same = np.all(np.abs(Ta - Tb) <= 1e-14 * np.abs(Ta).max(axis=(1, 2))[:, None, None], axis=(1, 2))
    S = np.array(V)
    d = ~same
    S[d] = np.linalg.inv(f[d] * np.linalg.inv(Ta[d]) + (1 - f[d]) * np.linalg.inv(Tb[d]))
    S[same] = Ta[same]
    if rule == "series":
        return S
    if rule == "voigt":
        return V
    if rule == "hill":
        return 0.5 * (S + V)
    if rule == "dominant":
        return np.where((fa > 0.5)[:, None, None], Ta, np.where((fa < 0.5)[:, None, None], Tb, V))
    raise ValueError(f"grain-boundary rule must be one of {RULES}, got {rule!r}")


class Network:
    """The bonded packing of crystal_dem.packing (seed, n, gap as the RVE uses them)."""

    def __init__(self, n=1000, seed=1, gap=0.05, radius=1e-3):
        self.pos, self.radii, self.box = packing.random_packing(n, seed=seed, radius=radius)
        self.pairs, self.d = packing.neighbour_pairs(self.pos, self.radii, self.box, gap)
        self._vol = {}

    def _volumetric(self, lam):
        """H, B, A of the volumetric term (independent of orientations: cached)."""
        if lam in self._vol:
            return self._vol[lam]
        N = len(self.pos)
        i, j, d = self.pairs[:, 0], self.pairs[:, 1], self.d
        sf = np.sum(4 / 3 * np.pi * self.radii ** 3) / self.box ** 3
        Vi = 4 / 3 * np.pi * self.radii ** 3 / sf
        nb = [[] for _ in range(N)]
        for b in range(len(i)):
            nb[i[b]].append((j[b], d[b]))
            nb[j[b]].append((i[b], -d[b]))
        t = np.array([1, 1, 1, 0, 0, 0.0])
        rr, cc, vv = [], [], []
        B = np.zeros((6 * N, 6))
        A = np.zeros((6, 6))
        for s in range(N):
            if len(nb[s]) < 3:
                continue
            ls = np.array([x[1] for x in nb[s]])
            Am = ls.T @ ls
            if not abs(np.linalg.det(Am)) > 1e-9 * np.trace(Am) ** 3:
                continue
            g = ls @ np.linalg.inv(Am)
            c = lam * Vi[s]
            idx = np.concatenate([[s], [x[0] for x in nb[s]]])
            vec = np.concatenate([[-g.sum(0)], g]).ravel()
            di = (6 * idx[:, None] + np.arange(3)).ravel()
            rr.append(np.repeat(di, len(di)))
            cc.append(np.tile(di, len(di)))
            vv.append(c * np.outer(vec, vec).ravel())
            np.add.at(B, di, c * np.outer(vec, t))
            A += c * np.outer(t, t)
        H = sp.coo_matrix((np.concatenate(vv), (np.concatenate(rr), np.concatenate(cc))), shape=(6 * N, 6 * N)).tocsr()
        self._vol[lam] = (H, B, A)
        return self._vol[lam]

    def stiffness(self, params, quats=None, rule="series", relax=True):
        """(C relaxed, C affine), 6x6 Voigt in the global frame [Pa]. params as for the RVE
        (C11, C12, C44 contact level, imposed formulation, lambdaV, bendingFactor,
        twistingFactor, radiusFactor); quats (N, 4) per-sphere (w, x, y, z) or None (one
        crystal, identity); rule: the grain-boundary rule (params['grainBoundaryRule'] wins)."""
        if params.get("formulation", "imposed") != "imposed":
            raise ValueError("network.stiffness: imposed formulation only")
        rule = params.get("grainBoundaryRule", rule)
        N = len(self.pos)
        i, j, d = self.pairs[:, 0], self.pairs[:, 1], self.d
        m = len(i)
        L = np.linalg.norm(d, axis=1)
        n = d / L[:, None]
        ra, rb = self.radii[i], self.radii[j]
        fa = ra / (ra + rb)
        Rc = params.get("radiusFactor", 1.0) * 2 * ra * rb / (ra + rb)
        area = np.pi * Rc ** 2
        C4 = cubic.voigt_to_tensor(cubic.voigt_cubic(params["C11"], params["C12"], params["C44"]))
        if quats is None:
            Q = np.repeat(np.eye(3)[None], N, 0)
        else:
            q = np.asarray(quats, float)
            Q = Rotation.from_quat(np.c_[q[:, 1:], q[:, :1]]).as_matrix()

        def T(Qs):  # Q Gamma(Q^T n) Q^T
            mc = np.einsum("mji,mj->mi", Qs, n)
            G = np.einsum("ijkl,mj,ml->mik", C4, mc, mc, optimize=True)
            return np.einsum("mia,mab,mkb->mik", Qs, G, Qs, optimize=True)

        K = (area / L)[:, None, None] * combine(rule, T(Q[i]), T(Q[j]), fa)
        kax = np.einsum("mi,mik,mk->m", n, K, n)
        ksh = 0.5 * (np.trace(K, axis1=1, axis2=2) - kax)
        fb = params.get("bendingFactor", 1.0)
        ft = params.get("twistingFactor", 1.0)
        P = np.einsum("mi,mj->mij", n, n)
        Krot = (fb * kax * Rc ** 2 / 4)[:, None, None] * (np.eye(3) - P) + (ft * ksh * Rc ** 2 / 2)[:, None, None] * P
        armA, armB = fa[:, None] * d, -(1 - fa)[:, None] * d
        I3 = np.repeat(np.eye(3)[None], m, 0)
        Gd = np.concatenate([-I3, _skew(armA), I3, -_skew(armB)], axis=2)  # d on (u_a, th_a, u_b, th_b)
        Gr = np.concatenate([0 * I3, -I3, 0 * I3, I3], axis=2)
        El = _strain_map(d)
        He = np.einsum("mai,mab,mbj->mij", Gd, K, Gd, optimize=True) + np.einsum("mai,mab,mbj->mij", Gr, Krot, Gr, optimize=True)
        Be = np.einsum("mai,mab,mbk->mik", Gd, K, El, optimize=True)
        A = np.einsum("mak,mab,mbl->kl", El, K, El, optimize=True)
        dof = np.concatenate([6 * i[:, None] + np.arange(6), 6 * j[:, None] + np.arange(6)], axis=1)
        H = sp.coo_matrix((He.ravel(), (np.repeat(dof[:, :, None], 12, 2).ravel(), np.repeat(dof[:, None, :], 12, 1).ravel())),
                          shape=(6 * N, 6 * N)).tocsr()
        B = np.zeros((6 * N, 6))
        np.add.at(B, dof.ravel(), Be.reshape(-1, 6))
        if params.get("lambdaV", 0) > 0:
            Hv, Bv, Av = self._volumetric(params["lambdaV"])
            H, B, A = H + Hv, B + Bv, A + Av
        V = self.box ** 3
        Ca = A / V
        if not relax:
            return Ca, Ca
        keep = np.ones(6 * N, bool)
        keep[:3] = False  # the uniform translation: pin particle 0
        Bk = B[keep]
        X = sla.splu(H[keep][:, keep].tocsc()).solve(Bk)
        C = (A - Bk.T @ X) / V
        return 0.5 * (C + C.T), Ca


def main(argv=None):
    """Command line: relaxed (exact) K, G, E of a polycrystal for each grain-boundary rule.
        PYTHONPATH=python /usr/bin/python3 -m crystal_dem.network --n 1000 --seed 1 --grains 50
    --grains spheres: every sphere its own grain; --grains 0: one crystal."""
    import argparse
    import json
    import os
    import time
    from . import polycrystal, reference
    ap = argparse.ArgumentParser(prog="crystal_dem.network")
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--grains", default="50")
    ap.add_argument("--grain-seed", type=int)
    ap.add_argument("--rules", default=",".join(RULES))
    ap.add_argument("--material", default="ni_600C")
    ap.add_argument("--affine", action="store_true")
    a = ap.parse_args(argv)
    params = json.load(open(os.path.join(reference.REPO_ROOT, "calibration", "params", f"{a.material}_imposed.json")))
    target = np.array(reference.elastic_target(a.material)) * 1e9
    b = polycrystal.hill_average(*target)
    print(f"{a.material}: Hill K {b['hill']['K']/1e9:.2f} G {b['hill']['G']/1e9:.2f} E {b['hill']['E']/1e9:.2f} GPa "
          f"(Voigt G {b['voigt']['G']/1e9:.2f}, Reuss G {b['reuss']['G']/1e9:.2f})")
    net = Network(a.n, a.seed)
    gs = a.seed if a.grain_seed is None else a.grain_seed
    if a.grains == "spheres":
        q = Rotation.random(a.n, random_state=gs).as_quat()
        quats, gb = np.c_[q[:, 3:], q[:, :3]], 1.0
    elif int(a.grains) == 0:
        quats, gb = None, 0.0
    else:
        pc = polycrystal.voronoi_grains(net.pos, net.box, n_grains=int(a.grains), seed=gs, radii=net.radii)
        quats = pc.quats
        gb = float(np.mean(pc.grain[net.pairs[:, 0]] != pc.grain[net.pairs[:, 1]]))
    print(f"{a.n} spheres (seed {a.seed}), {len(net.pairs)} bonds, grains {a.grains} (seed {gs}), "
          f"{100*gb:.1f} % grain-boundary bonds")
    for rule in a.rules.split(","):
        t0 = time.time()
        C, Ca = net.stiffness(params, quats, rule, relax=not a.affine)
        for name, M in (("relaxed", C), ("affine", Ca)) if not a.affine else (("affine", Ca),):
            iso = polycrystal.isotropic_projection(M)
            print(f"  {rule:9s} {name:8s} K {iso['K']/1e9:7.2f} ({100*(iso['K']/b['hill']['K']-1):+5.1f} %)  "
                  f"G {iso['G']/1e9:6.2f} ({100*(iso['G']/b['hill']['G']-1):+5.1f} %)  "
                  f"E {iso['E']/1e9:6.2f} ({100*(iso['E']/b['hill']['E']-1):+5.1f} %)  anisotropy {100*iso['anisotropy']:.1f} %"
                  + (f"  [{time.time()-t0:.0f} s]" if name == "relaxed" else ""), flush=True)
        if quats is None:
            break


if __name__ == "__main__":
    main()
