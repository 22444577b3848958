"""Polycrystal builder (pure Python, fast): Voronoi assignment, periodicity, uniform SO(3),
Bunge Euler angles, cubic misorientation, malformed input, Voigt/Reuss/Hill."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from crystal_dem import polycrystal as pc


def _cloud(n=3000, cell=(4.0, 5.0, 6.0), seed=3):
    rng = np.random.default_rng(seed)
    return rng.random((n, 3)) * np.asarray(cell), np.asarray(cell)


def test_voronoi_assignment_is_brute_force_nearest_seed_under_minimum_image():
    pos, cell = _cloud()
    pos[:10] += cell * np.array([1, -1, 2])  # centres outside the box are wrapped
    p = pc.voronoi_grains(pos, cell, n_grains=37, seed=5)
    d = pos[:, None, :] - p.seeds[None, :, :]
    d -= cell * np.round(d / cell)
    brute = np.argmin(np.einsum("nki,nki->nk", d, d), axis=1)
    assert np.array_equal(p.grain, brute)
    assert p.n_grains == 37 and p.grain_quats.shape == (37, 4) and p.quats.shape == (len(pos), 4)
    assert np.array_equal(p.quats, p.grain_quats[p.grain])
    s = p.stats()
    assert s["grains"] == 37 and s["spheres"] == len(pos) and sum([s["spheres_per_grain_mean"] * s["grains_with_spheres"]]) == len(pos)
    # equal shares: the grains tile the cell, so the ESDs add up to the cell volume
    assert s["esd_min"] <= s["esd_mean"] <= s["esd_max"]


def test_grains_wrap_across_the_cell():
    # a seed near a corner: its grain holds spheres near the opposite faces as well
    pos, cell = _cloud(4000, (3.0, 3.0, 3.0))
    p = pc.voronoi_grains(pos, cell, n_grains=8, seed=1)
    wrapped = 0
    for g in range(p.n_grains):
        x = pos[p.grain == g]
        # a grain that wraps has spheres within 0.3 of both faces along some axis
        wrapped += any((x[:, k].min() < 0.3) and (x[:, k].max() > cell[k] - 0.3) for k in range(3))
    assert wrapped >= 1
    # and shifting every centre and seed by a lattice vector changes nothing
    p2 = pc.voronoi_grains(pos + cell * np.array([2, -3, 1]), cell, n_grains=8, seed=1)
    assert np.array_equal(p.grain, p2.grain)


def test_grain_size_sets_the_count_and_esd():
    pos, cell = _cloud(8000, (10.0, 10.0, 10.0))
    p = pc.voronoi_grains(pos, cell, grain_size=4.0, seed=2)
    assert p.n_grains == round(1000 / (np.pi / 6 * 64))  # 30
    s = p.stats()
    # the ESD of Poisson-Voronoi cells has a mean slightly below d (cube-root of the volume)
    assert 0.9 * 4.0 < s["esd_mean"] < 4.0
    radii = np.full(len(pos), 0.1)
    assert abs(pc.voronoi_grains(pos, cell, grain_size=4.0, seed=2, radii=radii).stats()["esd_mean"] - s["esd_mean"]) < 1e-12


def test_orientations_uniform_on_so3():
    n = 20000
    pos, cell = _cloud(n, (1.0, 1.0, 1.0))
    p = pc.voronoi_grains(pos, cell, n_grains=n, seed=11)
    q = p.grain_quats
    assert np.allclose(np.linalg.norm(q, axis=1), 1, atol=1e-12)
    # Haar measure: each entry of the rotation matrix has mean 0 and variance 1/3; nine
    # entries, so 4 sigma each (false alarm 6e-4 for the nine; this seed: largest 3.4 sigma)
    R = Rotation.from_quat(np.c_[q[:, 1:], q[:, :1]]).as_matrix()
    assert np.all(np.abs(R.mean(axis=0)) < 4 * np.sqrt(1 / 3 / n))
    # E|w| = E cos(theta/2) = 4/(3 pi) for the Haar angle density (1 - cos theta)/pi
    w = np.abs(q[:, 0])
    assert abs(w.mean() - 4 / (3 * np.pi)) < 3 * w.std() / np.sqrt(n)
    # Mackenzie (1958): misorientation of random cubic pairs, mean 40.74 deg, max 62.80 deg
    m = pc.misorientation(q[: n // 2], q[n // 2:])
    assert abs(m.mean() - 40.74) < 3 * m.std() / np.sqrt(len(m))
    assert m.max() <= 62.81 and m.max() > 60.0 and m.min() >= 0


def test_misorientation_cubic_symmetry():
    rng = np.random.default_rng(0)
    a = Rotation.random(50, random_state=1)
    S = pc.cubic_symmetry()
    wxyz = lambda r: np.c_[np.atleast_2d(r.as_quat())[:, 3:], np.atleast_2d(r.as_quat())[:, :3]]
    # symmetry-equivalent orientations (a S) are 0 apart
    assert np.all(pc.misorientation(wxyz(a), wxyz(a * S[rng.integers(24, size=50)])) < 1e-6)
    # a rotation of 30 deg about [001] is 30 deg; 60 deg about [111] is the Sigma-3 twin, 60 deg
    r30 = Rotation.from_rotvec([0, 0, np.radians(30)])
    assert abs(pc.misorientation(wxyz(a[:1])[0], wxyz(a[:1] * r30)[0]) - 30) < 1e-9
    r60 = Rotation.from_rotvec(np.radians(60) * np.ones(3) / np.sqrt(3))
    assert abs(pc.misorientation([1, 0, 0, 0], wxyz(r60)[0]) - 60) < 1e-9
    # 90 deg about [001] is a symmetry of the cube; 45 deg about [001] stays 45
    assert pc.misorientation([1, 0, 0, 0], wxyz(Rotation.from_rotvec([0, 0, np.pi / 2]))[0]) < 1e-6
    assert abs(pc.misorientation([1, 0, 0, 0], wxyz(Rotation.from_rotvec([0, 0, np.pi / 4]))[0]) - 45) < 1e-9
    # symmetric in the two grains
    b = Rotation.random(50, random_state=2)
    assert np.allclose(pc.misorientation(wxyz(a), wxyz(b)), pc.misorientation(wxyz(b), wxyz(a)), atol=1e-9)


def test_euler_file_round_trip_against_scipy_and_bunge(tmp_path):
    rng = np.random.default_rng(4)
    eul = np.c_[rng.uniform(0, 360, 12), rng.uniform(0, 180, 12), rng.uniform(0, 360, 12)]
    f = tmp_path / "grains.txt"
    f.write_text("# phi1 Phi phi2 (deg), exported by EBSD software\n\n" +
                 "\n".join((", " if i % 2 else "\t").join(f"{v:.10f}" for v in e) + ("  # grain" if i == 3 else "")
                           for i, e in enumerate(eul)) + "\n")
    pos, cell = _cloud(500, (1.0, 1.0, 1.0))
    p = pc.voronoi_grains(pos, cell, n_grains=12, euler_file=str(f))
    assert np.allclose(p.euler_deg, eul)
    R = Rotation.from_quat(np.c_[p.grain_quats[:, 1:], p.grain_quats[:, :1]]).as_matrix()
    for k, e in enumerate(eul):
        # crystal -> lab is the transpose of Bunge's passive g, written out from the textbook
        assert np.allclose(R[k], pc.bunge_matrix(*e).T, atol=1e-12)
        assert np.allclose(R[k], Rotation.from_euler("ZXZ", e, degrees=True).as_matrix(), atol=1e-12)
    # random orientations report their angles, which reproduce them
    p2 = pc.voronoi_grains(pos, cell, n_grains=12, seed=9)
    R2 = Rotation.from_quat(np.c_[p2.grain_quats[:, 1:], p2.grain_quats[:, :1]]).as_matrix()
    assert np.allclose(R2, np.array([pc.bunge_matrix(*e).T for e in p2.euler_deg]), atol=1e-10)
    assert np.all((p2.euler_deg[:, 1] >= 0) & (p2.euler_deg[:, 1] <= 180))


@pytest.mark.parametrize("text, match", [
    ("10 20 30\n10 20\n", "line 2: expected 3"),
    ("10 20 30\n# c\n10 abc 30\n", "line 3: not a number"),
    ("10 200 30\n", "line 1: Phi = 200"),
    ("10 nan 30\n", "line 1: Euler angles must be finite"),
    ("# nothing\n\n", "no Euler angles"),
])
def test_malformed_euler_file(tmp_path, text, match):
    f = tmp_path / "bad.txt"
    f.write_text(text)
    with pytest.raises(ValueError, match=match):
        pc.voronoi_grains(np.zeros((5, 3)) + 0.5, 1.0, n_grains=1, euler_file=str(f))


def test_bad_counts(tmp_path):
    pos, cell = _cloud(100, (1.0, 1.0, 1.0))
    f = tmp_path / "two.txt"
    f.write_text("0 0 0\n10 20 30\n")
    with pytest.raises(ValueError, match="2 grains .* but 3 grains requested"):
        pc.voronoi_grains(pos, cell, n_grains=3, euler_file=str(f))
    with pytest.raises(ValueError, match="impossible grain count: 101 grains for 100 spheres"):
        pc.voronoi_grains(pos, cell, n_grains=101)
    with pytest.raises(ValueError, match="impossible grain count"):
        pc.voronoi_grains(pos, cell, grain_size=0.01)
    with pytest.raises(ValueError, match="larger than the cell"):
        pc.voronoi_grains(pos, cell, grain_size=10.0)
    with pytest.raises(ValueError, match="exactly one"):
        pc.voronoi_grains(pos, cell)
    with pytest.raises(ValueError, match="exactly one"):
        pc.voronoi_grains(pos, cell, n_grains=3, grain_size=0.5)
    with pytest.raises(ValueError, match="positive integer"):
        pc.voronoi_grains(pos, cell, n_grains=0)


def test_hill_average_and_isotropic_projection():
    # Ni at 600 C (221, 145, 102 GPa): K 170.33, G_V 76.4, G_R 60.94, Hill G 68.67, E 181.6 (issue 9)
    h = pc.hill_average(221.0, 145.0, 102.0)
    assert abs(h["voigt"]["K"] - 170.333333) < 1e-5 and abs(h["voigt"]["G"] - 76.4) < 1e-12
    assert abs(h["reuss"]["G"] - 38760 / 636) < 1e-12
    assert abs(h["hill"]["E"] - 181.6) < 0.05 and abs(h["hill"]["G"] - 68.67) < 0.01
    # the Voigt average of the cubic tensor over random rotations is Voigt's G, K exactly
    from crystal_dem import cubic
    V = cubic.voigt_cubic(221.0, 145.0, 102.0)
    rots = Rotation.random(4000, random_state=3).as_matrix()
    Cm = np.mean([cubic.voigt_to_tensor(cubic.rotate_voigt(V, Q)) for Q in rots[:400]], axis=0)
    iso = pc.isotropic_projection(cubic.tensor_to_voigt(Cm))
    assert abs(iso["K"] / h["voigt"]["K"] - 1) < 1e-12  # every rotation keeps C_iijj
    assert abs(iso["G"] / h["voigt"]["G"] - 1) < 1e-12  # and C_ijij
    assert iso["anisotropy"] < 0.05  # 400 samples of a Zener-2.7 crystal
    # an isotropic tensor projects onto itself with no remainder
    E, nu = 200.0, 0.3
    lam, mu = E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))
    iso2 = pc.isotropic_projection(cubic.voigt_cubic(lam + 2 * mu, lam, mu))
    assert abs(iso2["E"] - E) < 1e-9 and abs(iso2["nu"] - nu) < 1e-12 and iso2["anisotropy"] < 1e-14


# ---- texture-free orientation sets and the continuum references of one grain set ----

NI600 = (221e9, 145e9, 102e9)


def test_untextured_set_has_isotropic_voigt_and_reuss_averages_and_stays_uniform():
    """The 9 degree-4 texture coefficients of 40 random grains are removed by small turns:
    the Voigt and Reuss averages of the set (computed by rotating C, independent of the
    texture tensor) become isotropic, and the set keeps the statistics of a uniform sample."""
    q = pc._from_scipy(Rotation.random(40, random_state=7))
    w = np.random.default_rng(7).uniform(0.5, 1.5, 40)  # unequal grain volumes
    before = pc.continuum_bounds(q, w, *NI600)
    assert pc.texture_index(np.array([[1.0, 0, 0, 0]])) == pytest.approx(1.0)
    assert 0.05 < pc.texture_index(q, w) < 0.4  # a finite random sample is textured (about 1/sqrt(40))
    assert before["voigt"]["anisotropy"] > 0.01
    qu, info = pc.untextured(q, w)
    assert info["texture_index_after"] < 1e-6
    after = pc.continuum_bounds(qu, w, *NI600)
    h = pc.hill_average(*NI600)
    for k in ("voigt", "reuss"):
        assert after[k]["anisotropy"] < 1e-6
        assert after[k]["G"] == pytest.approx(h[k]["G"], rel=1e-6)  # the untextured Reuss G is the textbook one
    assert info["turn_mean_deg"] < 10.0  # small turns (measured 6.0 deg for 50 grains)
    # still a uniform sample: mean misorientation of neighbouring pairs near Mackenzie's 40.7 deg
    mis = pc.misorientation(qu[:-1], qu[1:])
    assert abs(mis.mean() - 40.74) < 3 * 7.5 / np.sqrt(len(mis))  # Mackenzie sd 7.5 deg


def test_fft_homogenisation_exact_for_one_crystal_and_for_a_laminate():
    """Moulinec-Suquet FFT: one crystal returns its own stiffness; two grains whose Voronoi
    cells are layers (seeds stacked along z) return the closed-form laminate (in-plane strains
    and out-of-plane tractions continuous), exactly since the voxel faces are the interfaces."""
    q = pc._from_scipy(Rotation.random(2, random_state=3))
    Cg = pc.grain_stiffnesses(q, *NI600)
    C1, _ = pc.fft_stiffness(np.zeros((6, 6, 6), int), Cg[:1])
    assert np.abs(C1 - Cg[0]).max() / np.abs(Cg[0]).max() < 1e-12
    gid = pc.voxel_grains(np.array([[0.5, 0.5, 0.25], [0.5, 0.5, 0.75]]), 1.0, 8)
    assert np.array_equal(gid[:, :, :4], np.zeros((8, 8, 4), int)) and np.all(gid[:, :, 4:] == 1)
    C, its = pc.fft_stiffness(gid, Cg, tol=1e-11)
    P, N = [0, 1, 5], [2, 3, 4]  # in-plane (11 22 12) and out-of-plane (33 23 13) Voigt slots
    Ceff = np.zeros((6, 6))
    for k in range(6):
        E = np.zeros(6)
        E[k] = 1.0
        Sinv = sum(0.5 * np.linalg.inv(c[np.ix_(N, N)]) for c in Cg)
        sN = np.linalg.solve(Sinv, E[N] + sum(0.5 * np.linalg.inv(c[np.ix_(N, N)]) @ c[np.ix_(N, P)] @ E[P] for c in Cg))
        sig = np.zeros(6)
        for c in Cg:
            eN = np.linalg.solve(c[np.ix_(N, N)], sN - c[np.ix_(N, P)] @ E[P])
            e = E.copy()
            e[N] = eN
            sig += 0.5 * c @ e
        Ceff[:, k] = sig
    assert np.abs(C - Ceff).max() / np.abs(Ceff).max() < 1e-8


def test_fft_aggregate_keeps_the_bulk_modulus_and_lies_between_the_bounds_of_its_set():
    """Any cubic polycrystal has the crystal's bulk modulus exactly (the hydrostatic strain
    is the exact field), and its effective G lies between the Reuss and Voigt averages of the
    same grains."""
    seeds = np.random.default_rng(2).random((8, 3))
    q = pc._from_scipy(Rotation.random(8, random_state=2))
    gid = pc.voxel_grains(seeds, 1.0, 12)
    C, _ = pc.fft_stiffness(gid, pc.grain_stiffnesses(q, *NI600), tol=1e-8)
    iso = pc.isotropic_projection(C)
    b = pc.continuum_bounds(q, np.bincount(gid.ravel(), minlength=8), *NI600)
    assert iso["K"] == pytest.approx((NI600[0] + 2 * NI600[1]) / 3, rel=1e-9)
    assert b["reuss"]["G"] < iso["G"] < b["voigt"]["G"]


def test_self_consistent_shear_modulus():
    """Hershey-Kroener G: exact for an isotropic crystal, between Reuss and Voigt, and for
    Ni 600 C above Hill (69.47 against 68.67 GPa), the continuum value a polycrystal model's G
    is to be compared with beyond the Hill estimate."""
    C11, C12 = 250e9, 150e9
    assert pc.self_consistent_shear(C11, C12, (C11 - C12) / 2) == pytest.approx((C11 - C12) / 2, rel=1e-12)
    g = pc.self_consistent_shear(*NI600)
    h = pc.hill_average(*NI600)
    assert h["reuss"]["G"] < g < h["voigt"]["G"]
    assert g / h["hill"]["G"] - 1 == pytest.approx(0.01157, abs=2e-4)


def test_model_residual_is_the_samples_texture_and_g_lies_above_the_full_field_continuum():
    """The exact relaxed bonded polycrystal (crystal_dem.network, = YADE to 8e-6; 500 spheres,
    50 Voronoi grains, rule 'dominant', single-crystal parameters) against the full-field FFT
    continuum of the same grains: with the random orientation set the model's anisotropy
    residual is the continuum's (measured 4.55 against 4.36 %); with the texture removed it
    falls to 1.73 % (FFT 0.50 %), so a residual above 3 % at 50 grains is the sample's.
    The model's G lies above the continuum's by the boundary layer (measured +0.50 and +0.61
    points at 10 spheres per grain on this packing, whose single crystal is itself soft)."""
    import json
    import os
    from crystal_dem import network, reference
    params = json.load(open(os.path.join(reference.REPO_ROOT, "calibration", "params", "ni_600C_imposed.json")))
    H = pc.hill_average(*NI600)["hill"]
    net = network.Network(500, 1)
    p = pc.voronoi_grains(net.pos, net.box, n_grains=50, seed=1, radii=net.radii)
    qu, info = pc.untextured(p.grain_quats, p.grain_volumes())
    gid = pc.voxel_grains(p.seeds, net.box, 16)
    out = {}
    for name, q in (("random", p.grain_quats), ("untextured", qu)):
        C, _ = net.stiffness(params, q[p.grain], "dominant")
        F, _ = pc.fft_stiffness(gid, pc.grain_stiffnesses(q, *NI600), tol=1e-6)
        out[name] = pc.isotropic_projection(C), pc.isotropic_projection(F)
    (mr, fr), (mu, fu) = out["random"], out["untextured"]
    assert fr["anisotropy"] > 0.035 and abs(mr["anisotropy"] - fr["anisotropy"]) < 0.005  # 4.55 vs 4.36 %
    assert fu["anisotropy"] < 0.007 and mu["anisotropy"] < 0.022  # 0.50 %, 1.73 %
    for m, f in ((mr, fr), (mu, fu)):
        assert 0.002 < m["G"] / f["G"] - 1 < 0.012  # +0.50, +0.61 points
        assert f["G"] / H["G"] - 1 == pytest.approx(0.0116, abs=0.006)  # near self-consistent (+1.16 %): 1.02, 0.64 %
