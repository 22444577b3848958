"""LIGGGHTS aniso_bond: two-particle bonds against the analytical stiffness (issue 4).

Independent pairs, far apart, in one LIGGGHTS run: particle b of each pair is moved by a
known translation u after the bond formed; the force on b must be -K u with K written here
from the textbook formulas (not from crystal_bond): imposed K = A/L Q Gamma(Q^T n) Q^T,
emergent spheroid moduli, series rule at a grain boundary, harmonic-mean bond radius.
A second run spins b for one step about the bond axis (twist) and across it (bending).
"""
import importlib.util
import os

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
_spec = importlib.util.spec_from_file_location("crosscheck", os.path.join(ROOT, "scripts", "crosscheck.py"))
cc = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(cc)

C11, C12, C44 = 221e9, 145e9, 102e9
AN, AS = 2.0, 0.5
MATS = [dict(C11=C11, C12=C12, C44=C44, formulation="imposed"),
        dict(C11=C11, C12=C12, C44=C44, formulation="emergent", aspectN=AN, aspectS=AS)]
R = 0.5e-3
U = 1e-7  # m; the law is exactly linear in translations (D = I)


def qmat(q):
    w, x, y, z = np.asarray(q) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def christoffel(m):
    G = np.diag([C11 * m[0] ** 2 + C44 * (m[1] ** 2 + m[2] ** 2),
                 C11 * m[1] ** 2 + C44 * (m[0] ** 2 + m[2] ** 2),
                 C11 * m[2] ** 2 + C44 * (m[0] ** 2 + m[1] ** 2)])
    for i, j in ((0, 1), (0, 2), (1, 2)):
        G[i, j] = G[j, i] = (C12 + C44) * m[i] * m[j]
    return G


def emergent(m):
    r = lambda d, a: a ** (2 / 3) / np.sqrt(np.dot(m, d) ** 2 + (1 - np.dot(m, d) ** 2) * a * a)
    d111 = [np.array(s) / np.sqrt(3) for s in ([1, 1, 1], [-1, 1, 1], [1, -1, 1], [1, 1, -1])]
    kn = C11 * max(r(d, AN) for d in d111)
    ks = C44 * max(r(e, AS) for e in np.eye(3))
    P = np.outer(m, m)
    return kn * P + ks * (np.eye(3) - P)


def K_ref(kind, n, qa, qb, ra, rb):
    T = christoffel if kind in ("imposed", "gb", "radii") else emergent
    Ta = qmat(qa) @ T(qmat(qa).T @ n) @ qmat(qa).T
    Tb = qmat(qb) @ T(qmat(qb).T @ n) @ qmat(qb).T
    Tm = Ta if np.allclose(qa, qb) else 2 * np.linalg.inv(np.linalg.inv(Ta) + np.linalg.inv(Tb))
    Rc = 2 * ra * rb / (ra + rb)
    return np.pi * Rc ** 2 / (ra + rb) * Tm


def make_cases(rng):
    def unit(v):
        return v / np.linalg.norm(v)
    cases = []
    for kind in ("imposed", "emergent", "gb", "radii"):
        n = unit(rng.normal(size=3))
        qa = unit(rng.normal(size=4))
        qb = unit(rng.normal(size=4)) if kind == "gb" else qa
        ra, rb = (R, 0.6 * R) if kind == "radii" else (R, R)
        cases.append(dict(kind=kind, n=n, qa=qa, qb=qb, ra=ra, rb=rb, type=2 if kind == "emergent" else 1))
    return cases


def pairs_packing(cases, copies):
    """Each case `copies` times; pairs 10R apart on a line (no cross bonds)."""
    pos, rad, ori, typ = [], [], [], []
    for c in cases:
        for k in range(copies):
            x0 = np.array([10 * R * (len(pos) // 2 + 1), 0.0, 0.0])
            pos += [x0, x0 + (c["ra"] + c["rb"]) * c["n"]]
            rad += [c["ra"], c["rb"]]
            ori += [c["qa"], c["qb"]]
            typ += [c["type"]] * 2
    pos = np.array(pos)
    box = [[pos[:, k].min() - 5 * R, pos[:, k].max() + 5 * R] for k in range(3)]
    return dict(box=box, periodic=[False] * 3, pos=pos.tolist(), radius=rad, ori=[list(q) for q in ori],
                type=typ, density=8400.0, factor=1.001)


@pytest.fixture(scope="module")
def translation_run(tmp_path_factory):
    rng = np.random.default_rng(4)
    cases = make_cases(rng)
    p = pairs_packing(cases, 3)
    x0 = np.asarray(p["pos"])
    newpos = x0.copy()
    for c in range(len(cases)):
        for k in range(3):
            newpos[2 * (3 * c + k) + 1, k] += U  # b of copy k moves along e_k
    out = cc.run_liggghts(p, MATS, str(tmp_path_factory.mktemp("two")), 1, newpos=newpos,
                          extra_env={"CRYSTAL_DEM_NO_BUILD": os.environ.get("CRYSTAL_DEM_NO_BUILD", "0")})
    return cases, p, out


def test_bonds_formed_once_per_pair(translation_run):
    cases, p, out = translation_run
    assert sorted(out["formed"]) == [(2 * i + 1, 2 * i + 2) for i in range(len(cases) * 3)]
    assert "12 bonds formed at step 0" in out["stdout"]


@pytest.mark.parametrize("kind", ["imposed", "emergent", "gb", "radii"])
def test_force_is_minus_K_u(translation_run, kind):
    cases, p, out = translation_run
    c = next(i for i, cs in enumerate(cases) if cs["kind"] == kind)
    cs = cases[c]
    Kref = K_ref(kind, cs["n"], cs["qa"], cs["qb"], cs["ra"], cs["rb"])
    K = np.zeros((3, 3))
    x0 = np.asarray(p["pos"])
    for k in range(3):
        a, b = 2 * (3 * c + k) + 1, 2 * (3 * c + k) + 2
        row = out["atoms"][b - 1]
        u = row[2:5] - x0[b - 1]  # displacement as LIGGGHTS saw it
        assert abs(u[k] - U) < 1e-12 and np.all(np.abs(np.delete(u, k)) < 1e-15)
        f_b = out["bonds"][(a, b)]["force"]
        K[:, k] = -f_b / u[k]
        # per-atom totals: action = reaction (measured: exactly, 0)
        assert np.allclose(out["atoms"][a - 1][8:11], -f_b, rtol=0, atol=1e-15 * np.linalg.norm(f_b))
        assert np.allclose(row[8:11], f_b, rtol=0, atol=1e-15 * np.linalg.norm(f_b))
    err = np.linalg.norm(K - Kref) / np.linalg.norm(Kref)
    # measured 5.6e-16 (imposed), 1.5e-15 (emergent), 3.1e-15 (grain boundary, radii)
    assert err < 1e-13, (kind, err, K, Kref)
    # the stored tensor (contact history, row-major; offsets from the state table) is the same (same figures)
    Kst = np.array(out["formed"][(2 * 3 * c + 1, 2 * 3 * c + 2)]["hist"][cc.HIST["stiffness"]]).reshape(3, 3)
    assert np.linalg.norm(Kst - Kref) / np.linalg.norm(Kref) < 1e-13


def test_twist_and_bending_moments(tmp_path):
    """One step with b spinning at omega: twist about n gives torque -k_t theta n on b (exact),
    bending about e (perp. n) gives arm_b x F - k_b theta e to O(theta)."""
    rng = np.random.default_rng(5)
    cases = [c for c in make_cases(rng) if c["kind"] in ("imposed", "gb")]
    p = pairs_packing(cases, 2)
    n_pairs = len(cases) * 2
    W, dt = 1000.0, 1e-9
    omega = np.zeros((2 * n_pairs, 3))
    for c, cs in enumerate(cases):
        e = np.cross(cs["n"], [0.3, -0.5, 0.8]); e /= np.linalg.norm(e)
        omega[2 * (2 * c) + 1] = W * cs["n"]   # twist
        omega[2 * (2 * c + 1) + 1] = W * e     # bending
    out = cc.run_liggghts(p, MATS, str(tmp_path), 1, steps=1, dt=dt, omega=omega,
                          extra_env={"CRYSTAL_DEM_NO_BUILD": os.environ.get("CRYSTAL_DEM_NO_BUILD", "0")})
    theta = W * dt
    for c, cs in enumerate(cases):
        K = K_ref(cs["kind"], cs["n"], cs["qa"], cs["qb"], cs["ra"], cs["rb"])
        kax = cs["n"] @ K @ cs["n"]
        ksh = 0.5 * (np.trace(K) - kax)
        Rc = 2 * cs["ra"] * cs["rb"] / (cs["ra"] + cs["rb"])
        k_twist, k_bend = ksh * Rc ** 2 / 2, kax * Rc ** 2 / 4
        # twist
        a, b = 2 * (2 * c) + 1, 2 * (2 * c) + 2
        tb, ta = out["atoms"][b - 1][11:14], out["atoms"][a - 1][11:14]
        ref = -k_twist * theta * cs["n"]
        # measured 4.1e-16 / 2.6e-15 (imposed / grain boundary), 2.1e-16 / 1.2e-15, force 1.5e-15
        assert np.linalg.norm(tb - ref) < 1e-13 * np.linalg.norm(ref), (tb, ref)
        assert np.linalg.norm(ta + ref) < 1e-13 * np.linalg.norm(ref)
        assert np.linalg.norm(out["atoms"][b - 1][8:11]) < 5e-14 * k_twist * theta / Rc
        # the rotation integrated in the history is exp(omega dt)
        Db = out["bonds"][(a, b)]["hist"][cc.HIST["rotB"]]
        assert abs(Db[0] - np.cos(theta / 2)) < 1e-15 and np.allclose(Db[1:], np.sin(theta / 2) * cs["n"], atol=1e-15)
        # bending
        a, b = 2 * (2 * c + 1) + 1, 2 * (2 * c + 1) + 2
        e = omega[b - 1] / W
        armB = -cs["rb"] * cs["n"]
        F = -K @ np.cross(theta * e, armB)
        fb = out["atoms"][b - 1][8:11]
        # the reference is first order in theta = 1e-6: measured 5.0e-7 (= theta/2, the
        # second-order term), torque 2.6e-8 / 1.2e-8
        assert np.linalg.norm(fb - F) < 1e-5 * np.linalg.norm(F), (fb, F)
        ref = np.cross(armB, F) - k_bend * theta * e
        tb = out["atoms"][b - 1][11:14]
        assert np.linalg.norm(tb - ref) < 1e-6 * np.linalg.norm(ref), (tb, ref)
        # angular momentum balance about the origin: sum of torques + x x f = 0
        xa, xb = out["atoms"][a - 1][2:5], out["atoms"][b - 1][2:5]
        L = out["atoms"][a - 1][11:14] + tb + np.cross(xa, out["atoms"][a - 1][8:11]) + np.cross(xb, fb)
        assert np.linalg.norm(L) < 1e-14 * np.linalg.norm(ref)  # measured 1.3e-16 / 2.6e-16


def test_bad_constants_and_missing_orientation_are_reported(tmp_path):
    p = pairs_packing(make_cases(np.random.default_rng(6))[:1], 1)
    with pytest.raises(RuntimeError) as e:
        cc.run_liggghts(p, [dict(C11=100e9, C12=150e9, C44=50e9)], str(tmp_path / "bad"), 1,
                        extra_env={"CRYSTAL_DEM_NO_BUILD": "1"})
    assert "not positive definite" in str(e.value)
    with pytest.raises(RuntimeError) as e:
        cc.run_liggghts(p, [dict(C11=100e9, C12=50e9, C44=50e9, formulation="other")], str(tmp_path / "form"), 1,
                        extra_env={"CRYSTAL_DEM_NO_BUILD": "1"})
    assert "imposed" in str(e.value)
    q0 = dict(p, ori=[[0, 0, 0, 0]] * 2)
    with pytest.raises(RuntimeError) as e:
        cc.run_liggghts(q0, MATS[:1], str(tmp_path / "nan"), 1, extra_env={"CRYSTAL_DEM_NO_BUILD": "1"})
    assert "quaternion" in str(e.value) and "bond 1-2" in str(e.value)


def test_critical_timestep_is_safe_and_enforced(tmp_path):
    """The bound printed at formation (crystal_bond's Gershgorin bound over the bonds of each
    atom, summed across processors) is stable at dt = bound, refused above it, and not
    uselessly small: at 4x the bound the bonded packing blows up."""
    import re
    # 3 cells: with contact_distance_factor 1.5 (below) the box must be longer than twice the
    # neighbour cutoff 1.6 mm (2 cells, 2.83 mm, are refused)
    p = cc.fcc_packing(cells=3, periodic=True)
    x0 = np.asarray(p["pos"])
    rng = np.random.default_rng(7)
    vel, omega = rng.normal(scale=0.1, size=x0.shape), rng.normal(scale=100.0, size=x0.shape)
    env = {"CRYSTAL_DEM_NO_BUILD": "1"}
    out = cc.run_liggghts(p, MATS[:1], str(tmp_path / "probe"), 1, extra_env=env)
    crit = float(re.search(r"critical time step ([0-9.eE+-]+)", out["stdout"]).group(1))
    assert 1e-9 < crit < 1e-6

    def vmax_after(dt, steps, check="yes"):
        try:
            r = cc.run_liggghts(p, MATS[:1], str(tmp_path / f"dt{dt:.3e}"), 1, steps=steps, dt=dt, vel=vel, omega=omega,
                                bondopts=f"bond_distance_factor 1.001 contact_distance_factor 1.5 check_timestep {check}",
                                extra_env=env)
        except RuntimeError as e:
            if check == "yes":
                raise
            return float("inf")  # lost atoms / stretched bond: blown up
        v = np.linalg.norm(r["atoms"][:, 5:8], axis=1)
        return float(np.max(v)) if np.all(np.isfinite(v)) else float("inf")

    v0 = float(np.max(np.linalg.norm(vel, axis=1)))
    assert vmax_after(crit, 3000) < 20 * v0
    with pytest.raises(RuntimeError) as e:
        vmax_after(1.01 * crit, 1)
    assert "exceeds the critical time step" in str(e.value)
    assert vmax_after(4 * crit, 3000, check="no") > 1e3 * v0


def test_missing_fixes_are_reported(tmp_path):
    p = pairs_packing(make_cases(np.random.default_rng(8))[:1], 1)
    env = {"CRYSTAL_DEM_NO_BUILD": "1"}
    drop = lambda key: (lambda s: "\n".join(l for l in s.splitlines() if key not in l) + "\n")
    with pytest.raises(RuntimeError) as e:
        cc.run_liggghts(p, MATS[:1], str(tmp_path / "nomat"), 1, extra_env=env, edit_scene=drop("crystal/material"))
    assert "needs the crystal constants: fix ID all crystal/material" in str(e.value)
    renamed = lambda s: s.replace("crystalOrientation", "grainQuaternion")
    with pytest.raises(RuntimeError) as e:
        cc.run_liggghts(p, MATS[:1], str(tmp_path / "noori"), 1, extra_env=env, edit_scene=renamed)
    assert "needs the crystal orientation of each atom: fix ID all property/atom crystalOrientation" in str(e.value)
    noghost = lambda s: s.replace("crystalOrientation vector yes yes no", "crystalOrientation vector yes no no")
    with pytest.raises(RuntimeError) as e:
        cc.run_liggghts(p, MATS[:1], str(tmp_path / "noghost"), 1, extra_env=env, edit_scene=noghost)
    assert "must communicate ghost values" in str(e.value)
    with pytest.raises(RuntimeError) as e:
        cc.run_liggghts(p, MATS[:1], str(tmp_path / "cdf"), 1, extra_env=env,
                        bondopts="bond_distance_factor 1.3 contact_distance_factor 1.2")
    assert "contact_distance_factor must be >= 1 and > bond_distance_factor" in str(e.value)


def test_overstretched_bond_stops_instead_of_vanishing(tmp_path):
    p = pairs_packing(make_cases(np.random.default_rng(9))[:1], 1)
    x = np.asarray(p["pos"]).copy()
    x[1] = x[0] + 1.195 * (x[1] - x[0])  # beyond 0.99 * 1.2 (ri + rj)
    with pytest.raises(RuntimeError) as e:
        cc.run_liggghts(p, MATS[:1], str(tmp_path), 1, newpos=x, extra_env={"CRYSTAL_DEM_NO_BUILD": "1"})
    assert "bond 1-2: stretched to r" in str(e.value) and "Increase contact_distance_factor" in str(e.value)


def test_standalone_two_particle_deck(tmp_path):
    """scripts/liggghts_decks/two_particles.in (the user-facing demo) prints the force and the
    twisting torque next to their analytical values; they must agree."""
    import re
    import subprocess
    deck = os.path.join(ROOT, "scripts", "liggghts_decks", "two_particles.in")
    for var, val in (("ux", "1e-7"), ("uy", "1e-7")):
        args = ["-var", "ux", "0", "-var", "uy", "0"]
        args[args.index(var) + 1] = val
        p = subprocess.run([os.path.join(ROOT, "scripts", "liggghts"), "-in", deck, "-log", "none", *args], cwd=tmp_path,
                           capture_output=True, text=True, errors="replace", timeout=300, stdin=subprocess.DEVNULL)
        assert p.returncode == 0, p.stdout[-2000:]
        f = [float(v) for v in re.search(r"force on 2 after u = \([^)]*\): (\S+) (\S+) (\S+) N", p.stdout).groups()]
        ref = re.search(r"-\(A/L\) C11 ux = (\S+) N, -\(A/L\) C44 uy = (\S+) N", p.stdout).groups()
        k = 0 if var == "ux" else 1
        # measured 5.6e-13 (ux: round-off of the set position, eps |x| / u ~ 2e-12 at most) and
        # 1e-15 (uy, limited by the 15 printed digits); the other components are exactly 0
        assert abs(f[k] / float(ref[k]) - 1) < 1e-11 and abs(f[1 - k]) < 1e-15 * abs(f[k]) and abs(f[2]) < 1e-15 * abs(f[k])
        t = float(re.search(r"omega_x = \S+: (\S+) N m", p.stdout).group(1))
        tref = float(re.search(r"omega_x dt = (\S+) N m", p.stdout).group(1))
        assert abs(t / tref - 1) < 1e-13  # measured 3.6e-15 (15 printed digits)
