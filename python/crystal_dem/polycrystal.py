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
