"""Elasticity virtual test on a periodic representative volume (runs inside YADE).

Procedure (docs/theory.md, "The elasticity virtual test"):
  1. dense isotropic random packing in a periodic cube (crystal_dem.packing), all spheres of
     one crystal orientation Q, bonded to neighbours closer than (1+gap)(r_i+r_j);
  2. the bonded state is the stress-free reference; for each of the six independent strains
     the cell and the particles are mapped affinely (x -> (I+eps) x) and the particles are
     then relaxed quasi-statically (damped dynamics until the unbalanced-force ratio and the
     stress change both fall below tolerance): the non-affine relaxation is what real
     packings do and what lets shear moduli fall below the affine bound;
  3. stress from bond forces, sigma = -(1/V) sum sym(f_b (x) l_ab), plus the many-body term;
  4. C (6x6, global) = stresses / strains; rotated to the crystal frame with Q^T; projected
     onto cubic symmetry: C11, C12, C44, Zener ratio, relative norm of the non-cubic rest.
"""
import time

import numpy as np
from yade import O, utils, Vector3, Matrix3, Quaternion, AnisoBondVolumetric

from . import cubic, packing
from . import yadescene as ys

VOIGT = cubic.VOIGT


def strain_tensor(k, amp):
    """Voigt strain k (engineering shear for k>=3) of amplitude amp as a 3x3 tensor."""
    e = np.zeros((3, 3))
    i, j = VOIGT[k]
    if i == j:
        e[i, i] = amp
    else:
        e[i, j] = e[j, i] = amp / 2  # engineering shear gamma = amp
    return e


def _m3(a):
    return Matrix3(*[float(v) for v in np.asarray(a).ravel()])


def _np3(m):
    return np.array([[m[i, j] for j in range(3)] for i in range(3)])


class RVE:
    def __init__(self, params, n=2000, seed=1, orientation=(1, 0, 0, 0), gap=0.05, radius=1e-3, log=print,
                 orientations=None):
        """params: dict with C11, C12, C44 (Pa, contact level), formulation, aspectN, aspectS,
        bendingFactor, twistingFactor, radiusFactor, lambdaV (Pa, 0 = no volumetric term).
        orientations: per-sphere crystal orientations (N, 4) (w, x, y, z), crystal -> lab, for
        a polycrystal (crystal_dem.polycrystal.voronoi_grains(...).quats), overriding the single
        `orientation`; or a callable (positions, radii, box) -> (N, 4), called with the packing
        (the packing is only known here). self.Q is then the identity (global frame)."""
        self.log = log
        t0 = time.time()
        pos, radii, box = packing.random_packing(n, seed=seed, radius=radius)
        self.t_packing = time.time() - t0
        O.reset()
        O.periodic = True
        O.cell.setBox(box, box, box)
        mat = O.materials.append(ys.material(
            params["C11"], params["C12"], params["C44"], params.get("formulation", "imposed"),
            aspectN=params.get("aspectN", 1.0), aspectS=params.get("aspectS", 1.0),
            bendingFactor=params.get("bendingFactor", 1.0), twistingFactor=params.get("twistingFactor", 1.0),
            **{k: params[k] for k in ("grainBoundaryRule", "grainBoundaryStrength") if k in params}))
        q = Quaternion(*orientation)
        q.normalize()
        self.Q = _np3(q.toRotationMatrix())
        oris = [q] * len(pos)
        self.orientations = None
        if orientations is not None:
            qs = orientations(pos, radii, box) if callable(orientations) else orientations
            qs = np.asarray(qs, float)
            if qs.shape != (len(pos), 4) or not np.all(np.isfinite(qs)) or np.any(np.linalg.norm(qs, axis=1) < 1e-12):
                raise ValueError(f"orientations must be {len(pos)} finite non-zero quaternions (w, x, y, z), "
                                 f"one per sphere; got shape {qs.shape}")
            self.orientations = qs / np.linalg.norm(qs, axis=1)[:, None]
            oris = [Quaternion(*[float(v) for v in qq]) for qq in self.orientations]
            self.Q = np.eye(3)
        self.positions, self.radii, self.box = pos, radii, box
        for p, r, qq in zip(pos, radii, oris):
            b = utils.sphere(tuple(p), r, material=mat)
            b.state.ori = qq
            O.bodies.append(b)
        extra = []
        self.solid_fraction = float(np.sum(4 / 3 * np.pi * radii ** 3) / box ** 3)
        if params.get("lambdaV", 0) > 0:
            extra = [AnisoBondVolumetric(lambdaV=params["lambdaV"], volumeFactor=1 / self.solid_fraction, label="volumetric")]
        O.engines = ys.engines(detection=1 + gap, damping=0.8, radius_factor=params.get("radiusFactor", 1.0),
                               extra=extra)
        O.dt = 1e-12
        self.nbonds = ys.bond_now()
        self.vol = extra[0] if extra else None
        self.coordination = 2 * self.nbonds / len(O.bodies)
        self.dt = ys.set_critical_dt(0.9)
        self.ref = [(Vector3(b.state.pos), Quaternion(b.state.ori)) for b in O.bodies]
        self.h0 = _np3(O.cell.hSize)
        self.n = len(O.bodies)
        log(f"RVE: {self.n} spheres, {self.nbonds} bonds, coordination {self.coordination:.2f}, "
            f"solid fraction {self.solid_fraction:.3f}, dt {self.dt:.3e} s (0.9 x critical)")

    def stress(self):
        """Cauchy stress (tension positive) from bond forces and the many-body term."""
        S = ys.bond_stress()
        if self.vol is not None:
            S += _np3(self.vol.stress)
        return S

    def reset(self):
        O.cell.hSize = _m3(self.h0)
        for b, (x, q) in zip(O.bodies, self.ref):
            b.state.pos, b.state.ori = x, q
            b.state.vel = b.state.angVel = Vector3(0, 0, 0)

    def apply(self, eps, tol=1e-4, block=100, max_steps=200000, fixed_steps=None):
        """Affine strain eps, then relax; returns (stress, affine stress, steps). tol:
        relative stress change per block and unbalanced-force ratio; fixed_steps: relax
        exactly that many steps instead (for speed/error studies)."""
        self.reset()
        F = np.eye(3) + eps
        O.cell.hSize = _m3(F @ self.h0)
        for b, (x, q) in zip(O.bodies, self.ref):
            b.state.pos = Vector3(*(F @ np.array([x[0], x[1], x[2]])))
        O.step()
        s_prev = self.stress()
        s_aff = s_prev.copy()
        steps = 1
        if tol is None and not fixed_steps:  # affine only
            return s_aff, s_aff, steps
        if fixed_steps:
            O.run(fixed_steps, True)
            return self.stress(), s_aff, steps + fixed_steps
        while steps < max_steps:
            O.run(block, True)
            steps += block
            s = self.stress()
            change = np.abs(s - s_prev).max() / max(np.abs(s).max(), 1e-30)
            s_prev = s
            if change < tol and utils.unbalancedForce() < 10 * tol:
                break
        return s, s_aff, steps

    def stiffness(self, amp=1e-5, tol=1e-4, progress=True, fixed_steps=None):
        """6x6 stiffness (global frame), its affine counterpart, and steps used."""
        C = np.zeros((6, 6))
        Ca = np.zeros((6, 6))
        total = 0
        for k in range(6):
            t0 = time.time()
            s, sa, steps = self.apply(strain_tensor(k, amp), tol=tol, fixed_steps=fixed_steps)
            total += steps
            for I, (i, j) in enumerate(VOIGT):
                C[I, k] = s[i, j] / amp
                Ca[I, k] = sa[i, j] / amp
            if progress:
                self.log(f"  strain {k + 1}/6 ({'e11 e22 e33 g23 g13 g12'.split()[k]}): {steps} steps, {time.time() - t0:.1f} s")
        self.reset()
        return C, Ca, total

    def isotropic_constants(self, C):
        """A polycrystal's 6x6 (global frame) projected onto isotropy: K, G, E, nu and the
        anisotropy residual |C - C_iso| / |C| (crystal_dem.polycrystal.isotropic_projection)."""
        from .polycrystal import isotropic_projection
        out = isotropic_projection(C)
        out["C6x6_global"] = (0.5 * (C + C.T)).tolist()
        return out

    def crystal_constants(self, C):
        """Rotate a global-frame 6x6 to the crystal frame and project onto cubic symmetry."""
        Cc = cubic.rotate_voigt(0.5 * (C + C.T), self.Q.T)
        C11, C12, C44, rem = cubic.cubic_projection(Cc)
        return dict(C11=C11, C12=C12, C44=C44, zener=2 * C44 / (C11 - C12), noncubic=rem, C6x6_crystal=Cc.tolist())
