"""Crystallographic slip in LIGGGHTS (issue 8): the aniso_bond model with a fix crystal/material
tau0 > 0 keeps d_p and Gamma in the contact history (crystal_bond/state.hpp) and applies each
bond's slip step at the start of its evaluation from the particles' Love-Weber stresses of the
previous step (YADE's AnisoBondSlip sequence).

* Single crystal (scripts/liggghts_decks/slip_box.in, the LIGGGHTS version of
  tests/yade/case_slip.py): periodic FCC, 108 atoms, 648 bonds, uniaxial tension along [001],
  [011], [111] with the lateral stresses servo-controlled to zero: plateau at tau0 / Schmid factor.
* Restart: a two-grain periodic packing, free particles, pulled past yield with fix deform;
  100 + write_restart/read_restart + 100 steps against 200 steps (slip state, rotations and the
  per-atom stresses come back from the file).
* Input: the slip keywords are validated (bad values stop with the core's message).
"""
import importlib.util
import json
import os
import subprocess

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
_spec = importlib.util.spec_from_file_location("crosscheck", os.path.join(ROOT, "scripts", "crosscheck.py"))
cc = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(cc)

TAU0 = 100e6
SCHMID = {"001": 0.40824829046386296, "011": 0.40824829046386296, "111": 0.27216552697590868}


def axis_to_z(hkl):
    """Quaternion (w, x, y, z), crystal -> global, turning the crystal axis hkl onto z (as
    tests/yade/case_slip.py: rotation about hkl x z)."""
    a = np.array(hkl, float) / np.linalg.norm(hkl)
    v = np.cross(a, [0, 0, 1.0])
    s, c = np.linalg.norm(v), a[2]
    if s < 1e-12:
        return [1.0, 0, 0, 0]
    th = np.arctan2(s, c)
    return [np.cos(th / 2), *(np.sin(th / 2) * v / s)]


def lmp(args, d, np_=1, expect_ok=True):
    p = subprocess.run([os.path.join(ROOT, "scripts", "liggghts"), "-np", str(np_), *args, "-log", "none"], cwd=d,
                       capture_output=True, text=True, errors="replace", timeout=900, stdin=subprocess.DEVNULL)
    if expect_ok:
        assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-2000:]
    return p.returncode, p.stdout


def slip_box(d, hkl, np_=1, **var):
    os.makedirs(d, exist_ok=True)
    cc.bond_dump_include(d, slip=float(var.get("tau0", TAU0)) > 0)
    q = axis_to_z(hkl)
    args = ["-in", os.path.join(ROOT, "scripts", "liggghts_decks", "slip_box.in"), "-var", "out", "box.json"]
    for k, v in zip(("qw", "qx", "qy", "qz"), q):
        args += ["-var", k, repr(float(v))]
    for k, v in var.items():
        args += ["-var", k, str(v)]
    out = os.path.join(d, "box.json")
    if os.path.exists(out):
        os.remove(out)
    _, stdout = lmp(args, d, np_)
    curve = [json.loads(l) for l in open(out)]
    bonds = cc.canonical_bonds(cc.read_dump(out + ".bonds"))
    return curve, bonds, stdout


@pytest.fixture(scope="module")
def boxes(tmp_path_factory):
    d = tmp_path_factory.mktemp("slipbox")
    return {ax: slip_box(str(d / ax), [int(c) for c in ax]) for ax in ("001", "011", "111")}


@pytest.mark.parametrize("ax", ["001", "011", "111"])
def test_single_crystal_plateau_at_tau0_over_schmid(boxes, ax):
    curve, bonds, stdout = boxes[ax]
    assert "648 bonds formed at step 0" in stdout
    assert len(bonds) == 648
    szz = np.array([c["szz"] for c in curve])
    tail = szz[int(0.8 * len(szz)):]
    plateau = tail.mean()
    # measured: 001 -0.08 %, 011 +0.11 %, 111 +0.02 % off tau0 / m; bar 1 %
    assert abs(plateau * SCHMID[ax] / TAU0 - 1) < 1e-2, (ax, plateau * SCHMID[ax] / TAU0)
    assert np.ptp(tail) / plateau < 1e-2, (ax, np.ptp(tail) / plateau)  # flat: perfectly plastic
    # uniaxial: lateral and shear stresses held below 1 % of the axial one on the plateau. Their
    # largest value is a property of one trajectory: this undamped crystal amplifies round-off
    # once it slips, so a run whose arithmetic differs by one ulp ends elsewhere on the servo's
    # noise. Measured 2026-12-15 (docs/performance.md "Slip in stress space"), largest lateral /
    # plateau over 4 runs per axis (two builds x dt and dt + 1 ulp): 001 0.0001-0.0016, 011
    # 0.00004-0.0051, 111 0.0014-0.0017 (the bar was 0.5 %, which 011 crossed in one of them)
    lat = max(max(abs(c[k]) for k in ("sxx", "syy", "sxy", "sxz", "syz")) for c in curve[int(0.8 * len(curve)):])
    assert lat < 1e-2 * plateau, (ax, lat / plateau)
    # elastic at first (0.04 % strain is below the yield strain of every axis here), then all
    # bonds slip: Gamma > 0 on every bond, d_p nonzero
    assert curve[0]["szz"] > 1e6 and curve[0]["szz"] < 0.3 * plateau
    gam = np.array([b["hist"][cc.HIST["slipGamma"]][0] for b in bonds.values()])
    dp = np.array([np.linalg.norm(b["hist"][cc.HIST["plasticDisp"]]) for b in bonds.values()])
    assert gam.min() > 1e-3 and dp.min() > 0, (gam.min(), dp.min())
    # the stored slip parameters are the material's
    tau = {b["hist"][cc.HIST["tau0"]][0] for b in bonds.values()}
    assert tau == {TAU0}


def test_schmid_ratios(boxes):
    p = {ax: np.mean([c["szz"] for c in boxes[ax][0][int(0.8 * len(boxes[ax][0])):]]) for ax in boxes}
    assert abs(p["111"] / p["001"] / 1.5 - 1) < 1e-2, p
    assert abs(p["011"] / p["001"] - 1) < 1e-2, p


def test_no_slip_below_tau0_and_zero_tau0_is_elastic(tmp_path):
    """tau0 = 0 (no slip): the same box stays elastic (stress grows linearly with strain far
    past the slipping plateau); the history holds no slip values at all (the Force block of the
    state table only: 2 + 31 values, which keeps an elastic scene as fast as before issue 8)."""
    curve, bonds, _ = slip_box(str(tmp_path), [0, 0, 1], tau0=0, steps=1000, strain=0.002)
    s = np.array([c["szz"] for c in curve]); e = np.array([c["strain"] for c in curve])
    assert s[-1] > 1.2 * TAU0 / SCHMID["001"]  # beyond the plateau of the slipping crystal
    assert abs((s[-1] / e[-1]) / (s[len(s) // 2] / e[len(e) // 2]) - 1) < 2e-3  # linear (secant constant)
    assert all(len(b["hist"]) == cc.HIST["_size_elastic"] == 33 for b in bonds.values())


# ----------------------------------------------------------------------------- restart

HEAD = """atom_style   sphere
atom_modify  map array sort 0 0
newton       off
communicate  single vel yes
units        si
"""
MAT = "fix mat all crystal/material type 1 C11 221e9 C12 145e9 C44 102e9 tau0 50e6 hardening linear h0 2e9"
PAIR = "pair_style   gran model off tangential off cohesion aniso_bond bond_step 0 bond_distance_factor 1.001 contact_distance_factor 1.2 volume_factor 1.35"
FRESH = HEAD + """include      scene.in
neighbor     1e-4 bin
neigh_modify {neigh}
fix          integr all nve/sphere
timestep     5e-9
run          0
include      orient.in
include      disp.in
""" + PAIR + """
pair_coeff   * *
compute      bonds all pair/gran/local id force torque history
run          0
{post}
{deform}
run          {n1}
"""
RESTARTED = """read_restart r.100
newton       off
communicate  single vel yes
neighbor     1e-4 bin
neigh_modify {neigh}
fix ori all property/atom crystalOrientation vector yes yes no 1 0 0 0
""" + MAT + "\n" + PAIR + """
pair_coeff   * *
fix          integr all nve/sphere
timestep     5e-9
compute      bonds all pair/gran/local id force torque history
{deform}
run          0
{state}
run          100
"""
SDUMP = ('write_dump   all custom {name}.stress id f_aniso_bond_stress[1] f_aniso_bond_stress[2] f_aniso_bond_stress[3] '
         'f_aniso_bond_stress[4] f_aniso_bond_stress[5] f_aniso_bond_stress[6] modify format "%d %.17g %.17g %.17g %.17g %.17g %.17g" sort id\n'
         'variable bname string {name}.bonds\ninclude bonddump.in\n')
# 'run 0' first: refreshes the ghosts (after a run they still have the positions before fix deform's
# remap), a setup pass changes no state
DEFORM = "fix          def all deform 1 z erate 2e4 x erate -0.6e4 remap x"
ADUMP = ('run 0\nwrite_dump   all custom {name}.atoms id x y z fx fy fz tqx tqy tqz modify format '
         '"%d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g" sort id\nvariable bname string {name}.bonds\ninclude bonddump.in\n')


def write_restart_scene(d):
    """The restart tests' crystal (here and in test_liggghts_slip_fused.py): 3^3 FCC cells, two
    grains, random velocities and spins, linear hardening; d/pre/disp.in displaces it after
    formation (random displacements of 2 um, bond strains up to 0.4 %: far past yield). Returns
    the packing."""
    p = cc.fcc_packing(cells=3, R=0.5e-3, periodic=True, seed=4)
    rng = np.random.default_rng(9)
    x0 = np.asarray(p["pos"])
    vel = rng.normal(scale=0.05, size=x0.shape)
    omega = rng.normal(scale=100.0, size=x0.shape)
    mat = dict(C11=221e9, C12=145e9, C44=102e9, tau0=50e6, hardening="linear", h0=2e9)
    cc.write_liggghts_inputs(p, mat, str(d), vel=vel, omega=omega)
    os.makedirs(d / "pre", exist_ok=True)
    cc.write_liggghts_inputs(p, mat, str(d / "pre"), newpos=x0 + 2e-6 * np.random.default_rng(3).uniform(-1, 1, size=x0.shape), vel=vel, omega=omega)
    return p


def read_restart_results(d, runs):
    """Final atoms and bonds of each run, and the stress and bonds at step 100 (the restart)."""
    res = {}
    for k in runs:
        res[k] = dict(atoms=np.loadtxt(d / f"{k}.atoms", skiprows=9), bonds=cc.canonical_bonds(cc.read_dump(str(d / f"{k}.bonds"))))
        res[k + "100"] = dict(stress=np.loadtxt(d / f"{k}100.stress", skiprows=9), bonds=cc.canonical_bonds(cc.read_dump(str(d / f"{k}100.bonds"))))
    return res


@pytest.fixture(scope="module")
def restart_runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("sliprestart")
    p = write_restart_scene(d)
    out = {}
    # runs A, B, B2: pulled by fix deform; runs PA, PB, PB2: no box change, the crystal starts
    # pre-strained (d/pre/disp.in) and slips while it vibrates
    for tag, neigh, deform in (("", "delay 0", DEFORM), ("P", "delay 0", "")):
        if tag == "P":
            for f in ("scene.in", "orient.in", "disp.in"):  # the same scene; displaced after formation
                (d / f"P{f}").write_text((d / f).read_text())
            (d / "post.in").write_text((d / "pre" / "disp.in").read_text())
        post = "include post.in" if tag == "P" else ""
        (d / f"{tag}A.in").write_text(FRESH.format(n1=100, neigh=neigh, deform=deform, post=post).replace("include      ", f"include      {tag}").replace("r.100", f"r{tag}.100") + SDUMP.format(name=f"{tag}A100") + f"write_restart r{tag}.100\nrun 100\n" + ADUMP.format(name=f"{tag}A"))
        _, out[tag + "A"] = lmp(["-in", f"{tag}A.in"], d)
        (d / f"{tag}B.in").write_text(RESTARTED.format(neigh=neigh, deform=deform, state=SDUMP.format(name=f"{tag}B100")).replace("r.100", f"r{tag}.100") + ADUMP.format(name=f"{tag}B"))
        _, out[tag + "B"] = lmp(["-in", f"{tag}B.in"], d)
        (d / f"{tag}B2.in").write_text(RESTARTED.format(neigh=neigh, deform=deform, state=SDUMP.format(name=f"{tag}B2100")).replace("r.100", f"r{tag}.100") + ADUMP.format(name=f"{tag}B2"))
        _, out[tag + "B2"] = lmp(["-in", f"{tag}B2.in"], d, np_=2)
    res = read_restart_results(d, ("A", "B", "B2", "PA", "PB", "PB2"))
    return dict(d=d, out=out, res=res, nb=len(p["bonds"]))


def test_slip_state_survives_the_restart_bit_for_bit(restart_runs):
    """At step 100, right after read_restart (np 1 and np 2), every bond's history (d_p, Gamma,
    rotations, all of the state table) and every atom's stress of the last step are the ones the
    uninterrupted run had when it wrote the file: identical bits (the per-atom stresses are a
    fix property/atom with restart yes, created by the pair style under the ID
    aniso_bond_stress, so read_restart gives them back when the pair_style line is repeated)."""
    res = restart_runs["res"]
    for t in ("", "P"):
        A = res[t + "A100"]
        assert np.abs(A["stress"][:, 1:]).max() > 1e6  # the crystal is stressed and slipping at step 100
        assert max(b["hist"][cc.HIST["slipGamma"]][0] for b in A["bonds"].values()) > 0
        for k in (t + "B100", t + "B2100"):
            B = res[k]
            assert np.array_equal(A["stress"], B["stress"]), k
            assert set(A["bonds"]) == set(B["bonds"])
            for key, v in A["bonds"].items():
                # (not the force column: right after a run, ghosts still have the positions
                # before fix deform's remap, so A's dump evaluates bonds across the box with
                # stale images)
                assert np.array_equal(v["hist"], B["bonds"][key]["hist"]), (k, key)


def restart_errors(A, B):
    keys = sorted(A["bonds"])
    fmax = np.max(np.abs(A["atoms"][:, 4:7]))
    col = lambda R, name: np.array([R["bonds"][k]["hist"][cc.HIST[name]] for k in keys])
    fa = np.array([A["bonds"][k]["force"] for k in keys]); fb = np.array([B["bonds"][k]["force"] for k in keys])
    pa, pb, ga, gb = col(A, "plasticDisp"), col(B, "plasticDisp"), col(A, "slipGamma"), col(B, "slipGamma")
    return dict(positions=float(np.max(np.abs(A["atoms"][:, 1:4] - B["atoms"][:, 1:4])) / 1e-3),  # / diameter
                atom_force=float(np.max(np.abs(A["atoms"][:, 4:7] - B["atoms"][:, 4:7])) / fmax),
                bond_force=float(np.max(np.linalg.norm(fa - fb, axis=1)) / np.max(np.linalg.norm(fa, axis=1))),
                plastic_disp=float(np.max(np.linalg.norm(pa - pb, axis=1)) / np.max(np.linalg.norm(pa, axis=1))),
                gamma=float(np.max(np.abs(ga - gb)) / np.max(ga)))


def test_restart_continues_with_slipped_bonds(restart_runs):
    """100 steps + write_restart/read_restart + 100 steps against 200 steps (linear hardening,
    free spinning particles). The state at the restart is exact (test above), and the per-atom
    stresses are summed in partner-tag order (independent of the neighbour list); what remains
    is LIGGGHTS' own summation of the per-atom forces in neighbour-list order, which differs
    after the restart: an ulp of a force flips an ulp of a position now and then, and a bond
    force is a small difference of positions (eps |x| / |u| ~ 1e-13). Pre-strained crystal,
    fixed box (runs P*), np 1 and np 2: positions 4.3e-16 of a diameter (2 ulp), bond forces
    2.0e-13, d_p 1.3e-13, Gamma 8.5e-14. Pulled by fix deform (runs A, B, B2):
    LIGGGHTS itself does not continue fix deform bit for bit (the elastic model, tau0 = 0,
    shows positions 4e-19 m apart after the same restart), and slip amplifies that to bond
    forces 2.6e-12, d_p 1.6e-12, Gamma 1.4e-12 of their largest values (atom totals 4.2e-11
    of the largest atom force, a small net sum); np 2: 1.4e-12, 8.2e-13, 7.2e-13."""
    res, nb = restart_runs["res"], restart_runs["nb"]
    for A in (res["A"], res["PA"]):
        gam = np.array([b["hist"][cc.HIST["slipGamma"]][0] for b in A["bonds"].values()])
        assert len(A["bonds"]) == nb == 648
        assert (gam > 0).sum() > 0.5 * nb, (gam > 0).sum()  # most bonds have slipped by step 200
    for a, b in (("PA", "PB"), ("PA", "PB2"), ("A", "B"), ("A", "B2")):
        assert set(res[b]["bonds"]) == set(res[a]["bonds"]), b  # no bond lost or added
        e = restart_errors(res[a], res[b])
        print(f"restart {a} vs {b}: " + ", ".join(f"{k} {v:.2e}" for k, v in e.items()))
        if a == "PA":  # measured positions 4.3e-16 (2 ulp), bond forces 2.0e-13, d_p 1.3e-13, Gamma 8.5e-14
            assert e["positions"] < 5e-15 and e["plastic_disp"] < 5e-12 and e["gamma"] < 5e-12, (b, e)
            assert e["bond_force"] < 5e-12 and e["atom_force"] < 5e-12, (b, e)
        else:
            assert e["bond_force"] < 5e-10 and e["plastic_disp"] < 5e-10 and e["gamma"] < 5e-10, (b, e)
            assert e["atom_force"] < 1e-8 and e["positions"] < 1e-13, (b, e)


# ----------------------------------------------------------------------------- input

@pytest.mark.parametrize("kw,msg", [
    ("tau0 -1e6", "tau0 must be finite and >= 0"),
    ("tau0 nan", "not a finite number"),
    ("tau0 1e8 hardening voce h0 1e9 tauSat 5e7", "voce hardening needs a finite tauSat >= tau0"),
    ("tau0 1e8 hardening soft", "hardening law must be 'perfect', 'linear' or 'voce'"),
    ("tau0 1e8 h0 -1", "h0 must be finite and >= 0"),
    ("tau0 1e8 crystal_constants 100e9 150e9 50e9", "crystal_constants"),
])
def test_bad_slip_parameters_are_refused(tmp_path, kw, msg):
    deck = HEAD + f"""region box block 0 1 0 1 0 1 units box
create_box 1 box
fix mat all crystal/material type 1 C11 221e9 C12 145e9 C44 102e9 {kw}
"""
    (tmp_path / "bad.in").write_text(deck)
    rc, out = lmp(["-in", "bad.in"], tmp_path, expect_ok=False)
    assert rc != 0 and msg in out, out[-1500:]
