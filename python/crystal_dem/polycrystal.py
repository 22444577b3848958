"""Polycrystals: periodic 3-D Voronoi grains over a sphere packing, grain orientations, and the
elastic averages (Voigt, Reuss, Hill) a polycrystal of cubic grains is judged against.

Pure numpy/scipy (no YADE): the builder runs before a scene exists.

Why the nearest seed: a Voronoi grain is the set of points closer to its seed than to any
other, so a sphere belongs to the grain of the seed nearest its centre. In a periodic cell the
distance is the minimum-image one; scipy's cKDTree with `boxsize` searches exactly that (it is
not an approximation of the Voronoi tessellation: it *is* the cell membership test, and grains
wrap across the cell faces as a periodic tessellation must).

Why Rotation.random: it samples the Haar (uniform) measure on SO(3), the orientation
distribution of an untextured polycrystal (twin-free, as the seeds' model). Orientations may
also come from an EBSD export of Bunge Euler angles (phi1, Phi, phi2, degrees).

Conventions. Quaternions are (w, x, y, z), the order YADE's Quaternion(w, x, y, z) takes, and
rotate crystal -> lab (the body's State.ori the bond law reads at formation). Bunge angles
(phi1, Phi, phi2) give the passive matrix g = Rz(phi2) Rx(Phi) Rz(phi1) (lab -> crystal, the
texture-analysis convention, e.g. Bunge 1982, MTEX); the crystal -> lab rotation is
g^T = Rz(phi1) Rx(Phi) Rz(phi2), scipy's intrinsic 'ZXZ' sequence.
"""
import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

__all__ = ["Polycrystal", "voronoi_grains", "read_euler_file", "misorientation", "cubic_symmetry",
           "bunge_matrix", "hill_average", "isotropic_projection"]


def cubic_symmetry():
    """The 24 proper rotations of the cube (point group 432) as a scipy Rotation."""
    return Rotation.create_group("O")


def _to_scipy(q):
    """(..., 4) quaternions (w, x, y, z) -> scipy Rotation (which stores x, y, z, w)."""
    q = np.asarray(q, float).reshape(-1, 4)
    return Rotation.from_quat(np.c_[q[:, 1:], q[:, :1]])


def _from_scipy(r):
    """scipy Rotation -> (n, 4) unit quaternions (w, x, y, z), w >= 0 (one of +-q)."""
    xyzw = np.atleast_2d(r.as_quat())
    q = np.c_[xyzw[:, 3:], xyzw[:, :3]]
    q[q[:, 0] < 0] *= -1
    return q


def bunge_matrix(phi1, Phi, phi2):
    """Passive orientation matrix g (lab -> crystal) of Bunge angles in degrees, written out
    from the textbook formula (Bunge, Texture Analysis in Materials Science, eq. 2.22) as an
    oracle independent of scipy; the crystal -> lab rotation is its transpose."""
    p1, P, p2 = np.radians([phi1, Phi, phi2])
    c1, s1, c, s, c2, s2 = np.cos(p1), np.sin(p1), np.cos(P), np.sin(P), np.cos(p2), np.sin(p2)
    return np.array([
        [c1 * c2 - s1 * s2 * c, s1 * c2 + c1 * s2 * c, s2 * s],
        [-c1 * s2 - s1 * c2 * c, -s1 * s2 + c1 * c2 * c, c2 * s],
        [s1 * s, -c1 * s, c],
    ])


def misorientation(qa, qb):
    """Misorientation angle (degrees) between crystal orientations qa and qb ((4,) or (n, 4),
    (w, x, y, z), crystal -> lab) with cubic symmetry: the smallest rotation angle of
    qa^-1 qb S over the 24 rotations S of the cube. 0 for equivalent orientations, at most
    62.8 deg (Mackenzie 1958)."""
    qa, qb = np.asarray(qa, float), np.asarray(qb, float)
    scalar = qa.ndim == 1 and qb.ndim == 1
    qa, qb = np.broadcast_arrays(np.atleast_2d(qa), np.atleast_2d(qb))
    d = _to_scipy(qa).inv() * _to_scipy(qb)
    S = cubic_symmetry()
    ang = np.full(len(d), np.inf)
    for k in range(len(S)):
        ang = np.minimum(ang, (d * S[k]).magnitude())
    ang = np.degrees(ang)
    return float(ang[0]) if scalar else ang


def read_euler_file(path):
    """Bunge Euler angles (phi1, Phi, phi2 in degrees), one grain a line; '#' starts a
    comment, blank lines are skipped; commas, tabs or spaces separate the numbers. Returns
    (G, 3). A malformed line raises ValueError naming the file and the line."""
    rows = []
    with open(path) as f:
        for no, raw in enumerate(f, 1):
            line = raw.split("#", 1)[0].replace(",", " ").strip()
            if not line:
                continue
            parts = line.split()
            if len(parts) != 3:
                raise ValueError(f"{path}, line {no}: expected 3 Euler angles (phi1 Phi phi2, degrees), "
                                 f"got {len(parts)} values: {raw.rstrip()!r}")
            try:
                v = [float(p) for p in parts]
            except ValueError:
                raise ValueError(f"{path}, line {no}: not a number in {raw.rstrip()!r}") from None
            if not all(np.isfinite(v)):
                raise ValueError(f"{path}, line {no}: Euler angles must be finite, got {raw.rstrip()!r}")
            if not 0.0 <= v[1] <= 180.0:
                raise ValueError(f"{path}, line {no}: Phi = {v[1]} deg outside [0, 180] (Bunge convention)")
            rows.append(v)
    if not rows:
        raise ValueError(f"{path}: no Euler angles found (one grain a line: phi1 Phi phi2 in degrees)")
    return np.array(rows)


class Polycrystal:
    """Grains of a packing. Attributes:
    grain (N,) int           grain of each sphere (0 .. G-1)
    quats (N, 4)             per-sphere orientation (w, x, y, z), crystal -> lab
    grain_quats (G, 4)       per-grain orientation, same convention
    euler_deg (G, 3)         per-grain Bunge angles (phi1, Phi, phi2), degrees
    seeds (G, 3)             Voronoi seed points (in the cell)
    cell (3,)                periodic box lengths
    """

    def __init__(self, grain, grain_quats, euler_deg, seeds, cell, volumes):
        self.grain = np.asarray(grain, int)
        self.grain_quats = np.asarray(grain_quats, float)
        self.euler_deg = np.asarray(euler_deg, float)
        self.seeds = np.asarray(seeds, float)
        self.cell = np.asarray(cell, float)
        self.quats = self.grain_quats[self.grain]
        self._vol = np.asarray(volumes, float)  # per-sphere share of the cell volume

    @property
    def n_grains(self):
        return len(self.grain_quats)

    def grain_volumes(self):
        return np.bincount(self.grain, weights=self._vol, minlength=self.n_grains)

    def stats(self):
        """Grain statistics, JSON-ready. The equivalent-sphere diameter of a grain is that of a
        sphere of the grain's volume, the grain's volume being its spheres' volumes divided by
        the solid fraction (so the grains tile the cell); equal shares of the cell when the
        builder had no radii."""
        counts = np.bincount(self.grain, minlength=self.n_grains)
        full = counts > 0
        esd = (6.0 / np.pi * self.grain_volumes()[full]) ** (1.0 / 3.0)
        c = counts[full]
        return dict(
            grains=int(self.n_grains), grains_with_spheres=int(full.sum()), spheres=int(len(self.grain)),
            esd_mean=float(esd.mean()), esd_std=float(esd.std()), esd_min=float(esd.min()), esd_max=float(esd.max()),
            spheres_per_grain_mean=float(c.mean()), spheres_per_grain_std=float(c.std()),
            spheres_per_grain_min=int(c.min()), spheres_per_grain_max=int(c.max()),
        )

    def misorientation(self, qa, qb):
        return misorientation(qa, qb)

    def bond_misorientation(self, i, j):
        """Misorientation (degrees) across sphere pairs (i, j) (index arrays)."""
        return misorientation(self.quats[np.asarray(i)], self.quats[np.asarray(j)])


def voronoi_grains(positions, cell, n_grains=None, grain_size=None, seed=0, euler_file=None, radii=None):
    """Periodic 3-D Voronoi grains over sphere centres `positions` (N, 3) in a periodic box of
    lengths `cell` (3,) (or a scalar for a cube). Exactly one of n_grains (number of grains)
    and grain_size (mean equivalent-sphere diameter, same length unit as the cell: the grain
    count is cell volume / (pi d^3 / 6), rounded) is given. Seeds are uniform in the cell
    (numpy generator `seed`); orientations uniform on SO(3) (scipy Rotation.random with the
    same seed) or read from `euler_file` (Bunge angles, one grain a line, as many lines as
    grains). radii (N,), optional, weight the grain volumes in stats()."""
    pos = np.asarray(positions, float)
    if pos.ndim != 2 or pos.shape[1] != 3 or len(pos) == 0:
        raise ValueError(f"positions must be an (N, 3) array of sphere centres, got shape {pos.shape}")
    cell = np.broadcast_to(np.asarray(cell, float), (3,)).copy()
    if not np.all(np.isfinite(cell)) or np.any(cell <= 0):
        raise ValueError(f"cell lengths must be finite and > 0, got {cell}")
    if (n_grains is None) == (grain_size is None):
        raise ValueError("give exactly one of n_grains and grain_size")
    V = float(np.prod(cell))
    if grain_size is not None:
        if not (np.isfinite(grain_size) and grain_size > 0):
            raise ValueError(f"grain_size must be finite and > 0, got {grain_size}")
        n_grains = int(round(V / (np.pi / 6.0 * grain_size ** 3)))
        if n_grains < 1:
            raise ValueError(f"grain_size {grain_size} is larger than the cell (volume {V:g}): "
                             f"no grain fits; at most d = {(6 * V / np.pi) ** (1 / 3):g}")
    if int(n_grains) != n_grains or n_grains < 1:
        raise ValueError(f"n_grains must be a positive integer, got {n_grains}")
    n_grains = int(n_grains)
    if n_grains > len(pos):
        raise ValueError(f"impossible grain count: {n_grains} grains for {len(pos)} spheres "
                         f"(each grain needs at least one sphere)" + (
                             f"; grain_size {grain_size} is too small" if grain_size is not None else ""))
    rng = np.random.default_rng(seed)
    seeds = rng.random((n_grains, 3)) * cell
    if euler_file is not None:
        eul = read_euler_file(euler_file)
        if len(eul) != n_grains:
            raise ValueError(f"{euler_file}: {len(eul)} grains (lines of Euler angles) but {n_grains} grains requested")
        rot = Rotation.from_euler("ZXZ", eul, degrees=True)
    else:
        rot = Rotation.random(n_grains, random_state=seed)
        eul = rot.as_euler("ZXZ", degrees=True)
        eul[:, 0] %= 360.0
        eul[:, 2] %= 360.0
    _, grain = cKDTree(seeds, boxsize=cell).query(np.mod(pos, cell))
    if radii is None:
        vol = np.full(len(pos), V / len(pos))
    else:
        r3 = np.asarray(radii, float) ** 3
        if r3.shape != (len(pos),):
            raise ValueError(f"radii must have one value per sphere ({len(pos)}), got shape {r3.shape}")
        vol = V * r3 / r3.sum()
    return Polycrystal(grain, _from_scipy(rot), eul, seeds, cell, vol)


# ---- the elastic averages of a cubic polycrystal, and the isotropic part of a measured C ----

def hill_average(C11, C12, C44):
    """Voigt, Reuss and Hill bulk and shear moduli and Young's modulus of an untextured
    polycrystal of cubic grains: K = (C11 + 2 C12)/3 for all three (exact for any cubic
    polycrystal: a hydrostatic strain gives every grain the same hydrostatic stress);
    G_V = (C11 - C12 + 3 C44)/5, G_R = 5 (C11 - C12) C44 / (4 C44 + 3 (C11 - C12)),
    G_H = (G_V + G_R)/2; E = 9 K G / (3 K + G)."""
    K = (C11 + 2 * C12) / 3.0
    GV = (C11 - C12 + 3 * C44) / 5.0
    GR = 5 * (C11 - C12) * C44 / (4 * C44 + 3 * (C11 - C12))
    out = {}
    for name, G in (("voigt", GV), ("reuss", GR), ("hill", 0.5 * (GV + GR))):
        out[name] = dict(K=K, G=G, E=9 * K * G / (3 * K + G), nu=(3 * K - 2 * G) / (2 * (3 * K + G)))
    return out


def isotropic_projection(V):
    """Closest isotropic tensor (Frobenius norm of the 4th-order tensor) to a 6x6 Voigt
    stiffness V (engineering shear): K = C_iijj / 9, G = (C_ijij - C_iijj / 3) / 10.
    Returns dict(K, G, E, nu, anisotropy) with anisotropy = |C - C_iso| / |C|."""
    from .cubic import voigt_to_tensor
    V = 0.5 * (np.asarray(V, float) + np.asarray(V, float).T)
    C = voigt_to_tensor(V)
    a = np.einsum("iijj->", C)
    b = np.einsum("ijij->", C)
    K = a / 9.0
    G = (b - a / 3.0) / 10.0
    d = np.eye(3)
    Ciso = (K - 2 * G / 3) * np.einsum("ij,kl->ijkl", d, d) + G * (np.einsum("ik,jl->ijkl", d, d) + np.einsum("il,jk->ijkl", d, d))
    return dict(K=float(K), G=float(G), E=float(9 * K * G / (3 * K + G)), nu=float((3 * K - 2 * G) / (2 * (3 * K + G))),
                anisotropy=float(np.linalg.norm(C - Ciso) / np.linalg.norm(C)))


# ---- fourth-order texture, texture-free orientation sets, continuum references of one grain set ----
#
# Why these: a finite set of grains is never exactly untextured, and a cubic crystal's
# stiffness has only isotropic (degree 0) and degree-4 harmonic parts, C = C_iso + c H with
# c = C11 - C12 - 2 C44 and H the traceless part of A = sum_a e_a e_a e_a e_a (crystal
# axes e_a). The Voigt average of a grain set is therefore isotropic exactly when the
# volume-weighted degree-4 texture tensor T = sum_g w_g dev(R_g A) vanishes, and the same T
# decides the Reuss average (the compliance has the same shape). Its size relative to one
# crystal, |T| / |dev A|, is the texture index below: 1 for a single crystal, about
# 1/sqrt(G_eff) for G random grains. The residual anisotropy of a 50-grain aggregate is set
# by T first (docs/validation.md, "Polycrystal elasticity"), so an orientation set with T = 0
# separates the model's own anisotropy from the sample's.

_ISO4 = None


def _iso4():
    global _ISO4
    if _ISO4 is None:
        d = np.eye(3)
        _ISO4 = (np.einsum("ij,kl->ijkl", d, d) + np.einsum("ik,jl->ijkl", d, d) + np.einsum("il,jk->ijkl", d, d)) / 5.0
    return _ISO4


def texture_tensor(quats, weights=None):
    """Degree-4 texture tensor T = sum_g w_g (sum_a r_ga^4 - iso) / sum_g w_g (r_ga: the
    crystal axes of grain g in the lab, quats (G, 4) w,x,y,z crystal -> lab). Zero for an
    orientation set whose Voigt and Reuss averages of any cubic crystal are isotropic."""
    R = _to_scipy(quats).as_matrix()  # columns: crystal axes in the lab
    w = np.ones(len(R)) if weights is None else np.asarray(weights, float)
    w = w / w.sum()
    A = np.einsum("g,gia,gja,gka,gla->ijkl", w, R, R, R, R, optimize=True)
    return A - _iso4()


def texture_index(quats, weights=None):
    """|T| / |T of one crystal| (0 untextured, 1 single crystal)."""
    one = texture_tensor(np.array([[1.0, 0, 0, 0]]))
    return float(np.linalg.norm(texture_tensor(quats, weights)) / np.linalg.norm(one))


def untextured(quats, weights=None, tol=1e-10, maxiter=2000):
    """The orientation set closest to `quats` (a uniform random sample) whose degree-4
    texture tensor vanishes: each grain is turned by a small rotation vector, found by
    minimising |T|^2 + 1e-4 |T_0|^2 mean |dphi|^2 from zero (L-BFGS, analytic gradient).
    The small penalty keeps the turns minimal, so the set is still a sample of the uniform
    distribution (its misorientation statistics do not change, tested), with the 9 texture
    coefficients that a finite sample leaves over removed, as the texture-minimised
    orientation sets of crystal-plasticity RVEs. Returns (new quats (G, 4), info dict)."""
    from scipy.optimize import minimize
    q0 = np.asarray(quats, float)
    G = len(q0)
    w = np.ones(G) if weights is None else np.asarray(weights, float)
    w = w / w.sum()
    R0 = _to_scipy(q0).as_matrix()
    T0 = np.linalg.norm(texture_tensor(q0, w))
    lam = 1e-4 * T0 ** 2 / G
    iso = _iso4()
    eps = np.zeros((3, 3, 3))
    eps[0, 1, 2] = eps[1, 2, 0] = eps[2, 0, 1] = 1
    eps[0, 2, 1] = eps[2, 1, 0] = eps[1, 0, 2] = -1

    def fun(x):
        phi = x.reshape(G, 3)
        dR = Rotation.from_rotvec(phi).as_matrix()
        R = dR @ R0
        T = np.einsum("g,gia,gja,gka,gla->ijkl", w, R, R, R, R, optimize=True) - iso
        f = np.sum(T * T) + lam * np.sum(phi * phi)
        # gradient with respect to a small extra rotation of grain g (left), delta r = dtheta x r,
        # then mapped to the rotation vector by the (near-identity) Jacobian: adequate for the
        # small turns sought; L-BFGS only needs a descent direction of the right size
        TR = np.einsum("ijkl,gja,gka,gla->gia", T, R, R, R, optimize=True)  # T contracted thrice
        dfdr = 8 * w[:, None, None] * TR  # d|T|^2 / d r_ga (4 slots, symmetric T)
        # d r = e(theta) r: df/dtheta_m = sum_a dfdr_ia eps_imn r_na
        g = np.einsum("gia,imn,gna->gm", dfdr, eps, R, optimize=True)
        return f, (g + 2 * lam * phi).ravel()

    r = minimize(fun, np.zeros(3 * G), jac=True, method="L-BFGS-B",
                 options=dict(maxiter=maxiter, ftol=1e-30, gtol=1e-16, maxcor=30))
    phi = r.x.reshape(G, 3)
    q = _from_scipy(Rotation.from_rotvec(phi) * _to_scipy(q0))
    info = dict(texture_index_before=texture_index(q0, w), texture_index_after=texture_index(q, w),
                turn_mean_deg=float(np.degrees(np.linalg.norm(phi, axis=1)).mean()),
                turn_max_deg=float(np.degrees(np.linalg.norm(phi, axis=1)).max()), iterations=int(r.nit))
    if info["texture_index_after"] > max(tol, 1e-3 * info["texture_index_before"]):
        raise RuntimeError(f"untextured: texture index only reduced to {info['texture_index_after']:.2e} "
                           f"(from {info['texture_index_before']:.2e}); too few grains for 9 conditions?")
    return q, info


def grain_stiffnesses(quats, C11, C12, C44):
    """(G, 6, 6) Voigt stiffness (engineering shear) of each grain in the lab frame."""
    from .cubic import voigt_cubic, voigt_to_tensor, tensor_to_voigt
    C = voigt_to_tensor(voigt_cubic(C11, C12, C44))
    R = _to_scipy(quats).as_matrix()
    Cg = np.einsum("gia,gjb,gkc,gld,abcd->gijkl", R, R, R, R, C, optimize=True)
    return np.array([tensor_to_voigt(c) for c in Cg])


def continuum_bounds(quats, weights, C11, C12, C44):
    """Voigt (mean stiffness) and Reuss (inverse mean compliance) 6x6 of THIS grain set
    (weights: grain volumes), their mean (Hill), each with isotropic_projection(): the
    continuum's own K, G, E and anisotropy residual for the sample at hand."""
    Cg = grain_stiffnesses(quats, C11, C12, C44)
    w = np.asarray(weights, float) / np.sum(weights)
    CV = np.einsum("g,gij->ij", w, Cg)
    CR = np.linalg.inv(np.einsum("g,gij->ij", w, np.linalg.inv(Cg)))
    out = {}
    for name, M in (("voigt", CV), ("reuss", CR), ("hill", 0.5 * (CV + CR))):
        out[name] = dict(C=M, **isotropic_projection(M))
    return out


def voxel_grains(seeds, cell, n):
    """Grain id of each voxel centre of an n^3 grid over the periodic cell (nearest seed,
    minimum image): the Voronoi tessellation the sphere assignment samples."""
    cell = np.broadcast_to(np.asarray(cell, float), (3,))
    ax = [(np.arange(n) + 0.5) * cell[k] / n for k in range(3)]
    X = np.stack(np.meshgrid(*ax, indexing="ij"), -1).reshape(-1, 3)
    return cKDTree(np.asarray(seeds, float), boxsize=cell).query(X)[1].reshape(n, n, n)


def fft_stiffness(grain_ids, Cg, tol=1e-9, maxiter=500):
    """Effective 6x6 stiffness (Voigt, engineering shear) of a periodic heterogeneous
    linear-elastic continuum on a voxel grid (grain_ids (n, n, n) into Cg (G, 6, 6)), by
    the basic FFT scheme of Moulinec & Suquet (1998): eps^(i+1) = eps^i - Gamma0 * sigma^i
    with the Green operator of an isotropic reference medium (K0 = the grains' common bulk
    modulus, 2 mu0 = the mean of the extreme shear eigenvalues), to equilibrium
    |div sigma| / |sigma| < tol in Fourier space. This is the exact continuum answer for the
    same grains (geometry and orientations) up to the voxel resolution, the reference a DEM
    polycrystal is judged against beyond the Hill estimate. Returns (C, iterations)."""
    n = grain_ids.shape[0]
    g = grain_ids.reshape(-1)
    Cv = Cg[g]  # (n^3, 6, 6)
    # reference medium from the grains' eigenvalues (Mandel form: 3K, C11 - C12 twice, 2 C44 thrice)
    em = _mandel_eigenvalues(Cg[0])
    K0 = em.max() / 3.0  # the hydrostatic eigenvalue 3K is the largest for a stable metal crystal
    shear = np.sort(em)[:-1]
    mu0 = 0.25 * (shear.min() + shear.max())
    lam0 = K0 - 2 * mu0 / 3
    f = np.fft.fftfreq(n)
    xi = np.stack(np.meshgrid(f, f, f, indexing="ij"), -1)
    xi2 = np.sum(xi * xi, -1)
    xi2[0, 0, 0] = 1.0
    c2 = (lam0 + mu0) / (mu0 * (lam0 + 2 * mu0))
    out = np.zeros((6, 6))
    its = 0
    for k in range(6):
        E = np.zeros(6)
        E[k] = 1.0
        e = np.tile(E, (n ** 3, 1))
        for it in range(maxiter):
            s = np.einsum("vij,vj->vi", Cv, e).reshape(n, n, n, 6)
            S = _voigt_to_mat(np.fft.fftn(s, axes=(0, 1, 2)), stress=True)  # (n,n,n,3,3)
            Sx = np.einsum("...ij,...j->...i", S, xi)
            div = np.sqrt(np.sum(np.abs(Sx) ** 2)) / np.abs(S[0, 0, 0]).max() / n ** 1.5
            if it > 0 and div < tol:
                break
            xSx = np.einsum("...i,...i->...", xi, Sx)
            dE = (np.einsum("...h,...k->...kh", xi, Sx) + np.einsum("...k,...h->...kh", xi, Sx)) / (2 * mu0 * xi2[..., None, None]) \
                - c2 * np.einsum("...k,...h->...kh", xi, xi) * (xSx / xi2 ** 2)[..., None, None]
            dE[0, 0, 0] = 0
            de = np.real(np.fft.ifftn(_mat_to_voigt(dE, strain=True), axes=(0, 1, 2))).reshape(-1, 6)
            e = e - de
        its = max(its, it)
        s = np.einsum("vij,vj->vi", Cv, e)
        out[:, k] = s.mean(0)
    return 0.5 * (out + out.T), its


def _mandel_eigenvalues(V):
    """Eigenvalues of a Voigt (engineering shear) stiffness in Mandel form, C_M = D C D with
    D = diag(1, 1, 1, sqrt2, sqrt2, sqrt2) (sigma_M = D sigma_V, e_V = D eps_M)."""
    D = np.diag(np.r_[1, 1, 1, np.sqrt(2), np.sqrt(2), np.sqrt(2)])
    M = D @ np.asarray(V, float) @ D
    return np.linalg.eigvalsh(0.5 * (M + M.T))


def _voigt_to_mat(v, stress=True):
    """(..., 6) Voigt -> (..., 3, 3); strain=True halves the shear (engineering -> tensor)."""
    f = 1.0 if stress else 0.5
    m = np.empty(v.shape[:-1] + (3, 3), dtype=v.dtype)
    for I, (i, j) in enumerate(VOIGT_PAIRS):
        m[..., i, j] = m[..., j, i] = v[..., I] * (1.0 if i == j else f)
    return m


def _mat_to_voigt(m, strain=True):
    f = 2.0 if strain else 1.0
    return np.stack([m[..., i, j] * (1.0 if i == j else f) for (i, j) in VOIGT_PAIRS], -1)


VOIGT_PAIRS = [(0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1)]


def self_consistent_shear(C11, C12, C44):
    """Self-consistent (Hershey 1954, Kroener 1958) shear modulus of an untextured
    polycrystal of cubic grains with spherical grains: the positive root of
        8 G^3 + (5 C11 + 4 C12) G^2 - C44 (7 C11 - 4 C12) G - C44 (C11 - C12)(C11 + 2 C12) = 0.
    It lies between Reuss and Voigt and is what full-field (FFT) solutions of many random
    grains approach (Ni 600 C: 69.47 GPa, Hill + 1.16 %; the FFT of 50 Voronoi grains +1.18 %)."""
    r = np.roots([8.0, 5 * C11 + 4 * C12, -C44 * (7 * C11 - 4 * C12), -C44 * (C11 - C12) * (C11 + 2 * C12)])
    r = r[np.abs(r.imag) < 1e-9 * abs(C11)].real
    return float(r[r > 0].max())


# ---------------------------------------------------------------------------------------
# The grain-boundary rule of the polycrystal virtual tests (elasticity, tensile, creep). One
# place, so the three tests build the same solid: 'dominant' is the rule that meets the
# polycrystal elasticity bar (docs/theory.md, "Which rule for a polycrystal"; measured in
# docs/validation.md, "Polycrystal elasticity"); the material's own default stays 'series'.
# crystal_dem.tensile.DEFAULT_GB_RULE and scripts/elasticity.py take it from here (tests/test_creep.py
# checks that the creep polycrystal's bonds are the tensile specimen's).
VIRTUAL_TEST_GB_RULE = "dominant"


def virtual_test_gb_rule(contact=None, override=None):
    """Grain-boundary rule of a polycrystal virtual test: `override` if given, else the contact
    parameter file's 'grainBoundaryRule', else VIRTUAL_TEST_GB_RULE (the same precedence as
    crystal_dem.tensile.Specimen)."""
    if override:
        return override
    return (contact or {}).get("grainBoundaryRule", VIRTUAL_TEST_GB_RULE)
