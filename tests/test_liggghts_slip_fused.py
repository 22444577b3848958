"""The fused slip step in LIGGGHTS (issue 8 "Speed"; docs/liggghts.md "Fused slip step"):
`pair_style ... aniso_bond slip_fused yes` runs each bond's slip step on its contact history in
place (crystal_bond::slipStepPacked, with a per-bond cache of 11 values) and evaluates the
force from a view of the history, in the same order as the default path (slip step of step n
at the start of the bond's evaluation in pass n+1). The contract (helpers' brief
fused_contract.md): the forces of every step are bit for bit those of the unfused mode, -np 2
equals -np 1, and a restart of a fused run continues as an unfused one does.
`slip_warm_start yes` additionally starts each bond's projection at the active set its last
plastic step was accepted on; accepted only by the full Kuhn-Tucker check, so the result is the
projection to round-off (not bit for bit: at a degenerate vertex another of the equivalent sets
may be accepted).

Scenes: the single crystal of test_liggghts_slip.py (slip_box.in, [001], 648 bonds, every bond
slipping past step ~200; an undamped crystal at yield amplifies a one-ulp difference about
1e7-fold in 20 steps, so equal bits at the end mean equal bits all along), and the two
prescribed paths of scripts/crosscheck.py (slip: 450 bonds of a two-grain cluster, grain-boundary
bonds included, linear hardening; slip + re-forming + breakage + plastic bending/twisting), with
every bond's force dumped at every step.
"""
import importlib.util
import json
import os

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _load(name, path):
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


cc = _load("crosscheck", os.path.join(ROOT, "scripts", "crosscheck.py"))
ts = _load("test_liggghts_slip_mod", os.path.join(ROOT, "tests", "test_liggghts_slip.py"))

FUSED = "slip_fused yes"
WARM = "slip_fused yes slip_warm_start yes"
# each mode explicit: slip_fused yes is the default since 2026-12-15 (ninth session)
MODES = {"unfused": "slip_fused no", "fused": FUSED, "warm": WARM}


NCACHE = 11  # crystal_bond::fusedslip::kDoubles, after the Force and Slip blocks (52 values)


def box(d, mode, steps=600, strain=0.003):
    """slip_box.in [001] (3^3 cells) with the pair_style extras of mode (mode "default": none);
    the bond dump also holds the fused step's cache (the last 11 history values) in a fused run"""
    os.makedirs(d, exist_ok=True)
    n = 9 + cc.history_layout(True, False)["_size"] + (NCACHE if mode != "unfused" else 0)
    cols = " ".join(f"c_bonds[{k}]" for k in range(1, n + 1))
    fmt = " ".join(["%.17g"] * n)
    open(os.path.join(d, "bonddump.in"), "w").write(f'write_dump all local ${{bname}} {cols} modify format "{fmt}"\n')
    args = ["-in", os.path.join(ROOT, "scripts", "liggghts_decks", "slip_box.in"), "-var", "out", "box.json",
            "-var", "cells", "3", "-var", "steps", str(steps), "-var", "strain", str(strain)]
    if MODES.get(mode):
        args += ["-var", "pairextra", MODES[mode]]
    _, stdout = ts.lmp(args, d)
    curve = [json.loads(l) for l in open(os.path.join(d, "box.json"))]
    return curve, cc.canonical_bonds(cc.read_dump(os.path.join(d, "box.json.bonds"))), stdout


@pytest.fixture(scope="module")
def boxes(tmp_path_factory):
    d = tmp_path_factory.mktemp("fusedbox")
    return {m: box(str(d / m), m) for m in MODES}


def test_fused_slip_box_is_the_unfused_bit_for_bit(boxes):
    """slip_box [001]: the stress curve (every 20 steps) and every bond's force, torque and whole
    history at the end are identical bits with and without slip_fused."""
    cu, bu, _ = boxes["unfused"]
    cf, bf, _ = boxes["fused"]
    size = cc.history_layout(True, False)["_size"]
    # the fused path ran: every bond's cache was made (one grain; the grain's orientation matrix,
    # identity here) and holds no active set without the warm start
    cache = np.array([v["hist"][size:] for v in bf.values()])
    assert cache.shape == (648, NCACHE) and np.all(cache[:, 1] == 1) and np.all(cache[:, 0] == 0)
    assert np.array_equal(cache[:, 2:], np.tile(np.eye(3).ravel(), (648, 1)))
    gam = np.array([b["hist"][cc.HIST["slipGamma"]][0] for b in bu.values()])
    assert (gam > 0).sum() == len(bu) == 648  # every bond has slipped
    assert cu == cf
    assert set(bu) == set(bf)
    for k, v in bu.items():
        assert np.array_equal(v["force"], bf[k]["force"]) and np.array_equal(v["torque_i"], bf[k]["torque_i"]), k
        assert np.array_equal(v["hist"], bf[k]["hist"][:size]), k


def test_warm_start_gives_the_same_plateau(boxes):
    """With the warm start the run is the projection to round-off, and this undamped crystal at
    yield amplifies round-off about tenfold per 20 steps (docs/performance.md "Slip in stress
    space"). Measured 2026-12-15: the stress curve is identical bits until step 280 (slip began
    around step 200), 3.9e-15 apart at step 300, then growing by about 10x per block (2.0e-11 at
    340, 4.5e-7 at 420) to the servo's noise (5e-3 at 500-600): a round-off difference, not a
    change of the law (that would show at once, at the size of the slip increments). Asserted:
    the first block that differs differs by less than 1e-13 of szz and comes after slip began on
    every bond, and the plateau (last 20 %) is within 1 % of tau0 / m as the unfused one
    (test_liggghts_slip.py's bar)."""
    cu, bu, _ = boxes["unfused"]
    cw, bw, _ = boxes["warm"]
    size = cc.history_layout(True, False)["_size"]
    sets = np.array([v["hist"][size] for v in bw.values()])
    assert np.all(sets > 0) and np.all(sets < 2.0 ** 48) and np.all(sets == np.floor(sets))  # every bond keeps its last set
    diff = [abs(a["szz"] - b["szz"]) / abs(a["szz"]) for a, b in zip(cu, cw)]
    first = next((k for k, d in enumerate(diff) if d > 0), None)
    print("warm start vs cold start, relative szz difference per block: " + " ".join(f"{cu[k]['step']}:{d:.1e}" for k, d in enumerate(diff) if d > 0))
    if first is not None:
        assert diff[first] < 1e-13, (cu[first]["step"], diff[first])
        assert cu[first]["step"] > 200  # slip started on every bond by step ~200 (plastic steps warm-started)
    tail = lambda c: np.mean([x["szz"] for x in c[int(0.8 * len(c)):]])
    for c in (cu, cw):
        assert abs(tail(c) * ts.SCHMID["001"] / ts.TAU0 - 1) < 1e-2
    assert len(bw) == 648


def prescribed(path, d, mode, nproc=1, every=True):
    """run one of crosscheck's prescribed paths (slip_path / fail_path, FAIL_MAT) in LIGGGHTS with
    the pair_style extras of `mode`; with every: each bond's force dumped at every step (sorted
    by tags, full precision) to forces.dump; returns (run, per-step dump text)"""
    if path == "slip":
        p, vel, steps, dt = cc.slip_path()
        omega, mat = None, cc.SLIP_MAT
    else:
        p, vel, omega, steps, dt = cc.fail_path()
        mat = cc.FAIL_MAT
    extra = ["unfix integr", "fix integr all nve", "fix zero all setforce 0 0 0"]
    if every:
        extra += ['dump fd all local 1 forces.dump c_bonds[1] c_bonds[2] c_bonds[4] c_bonds[5] c_bonds[6]',
                  'dump_modify fd format "%.0f %.0f %.17g %.17g %.17g"']
    opts = f"bond_distance_factor {p['factor']} contact_distance_factor 1.2 volume_factor {cc.SLIP_VF!r} {MODES[mode]}"
    r = cc.run_liggghts(p, mat, str(d), nproc, steps=steps, dt=dt, vel=vel, omega=omega, bondopts=opts, extra=extra)
    text = open(os.path.join(str(d), "forces.dump")).read() if every else None
    return r, text


def per_step(text):
    """{step: sorted rows} of a local dump (rows sorted, so the neighbour-list order drops out)"""
    out, lines, k = {}, text.splitlines(), 0
    while k < len(lines):
        if lines[k].startswith("ITEM: TIMESTEP"):
            step = int(lines[k + 1])
            k += 2
        elif lines[k].startswith("ITEM: ENTRIES"):
            k += 1
            rows = []
            while k < len(lines) and not lines[k].startswith("ITEM:"):
                rows.append(lines[k])
                k += 1
            out[step] = sorted(rows)
        else:
            k += 1
    return out


@pytest.fixture(scope="module")
def paths(tmp_path_factory):
    d = tmp_path_factory.mktemp("fusedpaths")
    res = {}
    for path in ("slip", "fail"):
        for mode in MODES:
            res[(path, mode)] = prescribed(path, d / f"{path}-{mode}", mode)
        res[(path, "fused-np2")] = prescribed(path, d / f"{path}-fused-np2", "fused", nproc=2, every=False)
    return res


@pytest.mark.parametrize("path", ["slip", "fail"])
def test_prescribed_path_forces_bit_for_bit_at_every_step(paths, path):
    """Every bond's force at every one of the 200 steps (dumped with %.17g, which round-trips
    doubles) is the same with and without slip_fused: the slip path (grain-boundary bonds on both
    grains' 24 systems, linear hardening) and the slip + re-forming + breakage path (the fused
    step hands the bond to re-forming, which reads the Slip block from the history)."""
    (ru, tu), (rf, tf) = paths[(path, "unfused")], paths[(path, "fused")]
    su, sf = per_step(tu), per_step(tf)
    assert len(su) >= 200 and set(su) == set(sf)
    assert all(su[k] == sf[k] for k in su), [k for k in su if su[k] != sf[k]][:5]
    bu = cc.liggghts_fail_bonds(ru) if path == "fail" else cc.liggghts_slip_bonds(ru)
    bf = cc.liggghts_fail_bonds(rf) if path == "fail" else cc.liggghts_slip_bonds(rf)
    assert set(bu) == set(bf)
    for k in bu:
        for q in ("force", "dp", "gamma"):
            assert np.array_equal(bu[k][q], bf[k][q]), (k, q)
    gam = np.array([v["gamma"] for v in bu.values()])
    assert (gam > 0).sum() > 0.5 * len(bu)  # most bonds slip
    if path == "fail":
        intact, broken, broke, reformed = cc.counts_line(ru["stdout"])
        assert broke > 50 and reformed > 300, (broke, reformed)  # measured 106 breaks, 535 re-formings
        assert cc.counts_line(rf["stdout"]) == (intact, broken, broke, reformed)


@pytest.mark.parametrize("path", ["slip", "fail"])
def test_fused_np2_equals_np1(paths, path):
    """-np 2 (domain cut in x; the fail path drifts atoms across it) against -np 1, both fused:
    the same bonds, per-bond force, d_p and Gamma identical bits."""
    r1, r2 = paths[(path, "fused")][0], paths[(path, "fused-np2")][0]
    if path == "fail":
        e, state, lost, extra = cc.compare_fail(cc.liggghts_fail_bonds(r1), cc.liggghts_fail_bonds(r2))
    else:
        e, lost, extra = cc.compare_slip(cc.liggghts_slip_bonds(r1), cc.liggghts_slip_bonds(r2))
        state = 0
    assert lost == extra == state == 0
    assert max(e.values()) == 0.0, e


@pytest.mark.parametrize("path", ["slip", "fail"])
def test_warm_start_on_prescribed_paths_is_the_projection(paths, path):
    """On a prescribed path nothing amplifies round-off: with the warm start the per-bond force,
    d_p and Gamma equal the cold start's to round-off (bar 1e-12 of the largest; the crosscheck
    with YADE accepts 1e-9 and measured 5.7e-14 on the slip path). Measured 2026-12-15: force,
    d_p, Gamma 7.0e-15, 1.1e-14, 5.7e-15 (slip path), 3.5e-15, 1.9e-15, 1.2e-15 (fail path)."""
    ru, rw = paths[(path, "unfused")][0], paths[(path, "warm")][0]
    if path == "fail":
        e, state, lost, extra = cc.compare_fail(cc.liggghts_fail_bonds(ru), cc.liggghts_fail_bonds(rw), keys=("force", "dp", "gamma"))
    else:
        e, lost, extra = cc.compare_slip(cc.liggghts_slip_bonds(ru), cc.liggghts_slip_bonds(rw))
        state = 0
    print(f"{path}: warm start vs cold start: " + ", ".join(f"{k} {v:.2e}" for k, v in e.items()))
    assert lost == extra == state == 0
    assert max(e.values()) < 1e-12, e


def test_restart_of_a_fused_run_continues(tmp_path):
    """The pre-strained, vibrating two-grain crystal of test_liggghts_slip.py (runs P*): 100 steps,
    write_restart, 100 steps against read_restart + 100 steps, with slip_fused and the warm start
    (the per-bond cache and the last active set are in the contact history, the per-atom
    stresses in their fix): the same bars as the unfused restart test there (positions 5e-15 of
    a diameter, bond forces, d_p, Gamma 5e-12; LIGGGHTS sums atom forces in neighbour-list order,
    which a restart changes), and the state right after read_restart is bit for bit the one
    written. Measured 2026-12-15: positions 4.3e-16, bond forces 1.7e-13, d_p 6.1e-14, Gamma
    2.8e-14, atom forces 2.2e-13."""
    d = tmp_path
    ts.write_restart_scene(d)
    (d / "post.in").write_text((d / "pre" / "disp.in").read_text())
    pair = ts.PAIR + " " + WARM
    fresh = ts.FRESH.replace(ts.PAIR, pair).format(n1=100, neigh="delay 0", deform="", post="include post.in")
    (d / "A.in").write_text(fresh + ts.SDUMP.format(name="A100") + "write_restart r.100\nrun 100\n" + ts.ADUMP.format(name="A"))
    ts.lmp(["-in", "A.in"], d)
    restarted = ts.RESTARTED.replace(ts.PAIR, pair).format(neigh="delay 0", deform="", state=ts.SDUMP.format(name="B100"))
    (d / "B.in").write_text(restarted + ts.ADUMP.format(name="B"))
    ts.lmp(["-in", "B.in"], d)
    res = ts.read_restart_results(d, ("A", "B"))
    assert np.array_equal(res["A100"]["stress"], res["B100"]["stress"])
    for key, v in res["A100"]["bonds"].items():
        assert np.array_equal(v["hist"], res["B100"]["bonds"][key]["hist"]), key
    gam = np.array([b["hist"][cc.HIST["slipGamma"]][0] for b in res["A"]["bonds"].values()])
    assert len(res["A"]["bonds"]) == 648 and (gam > 0).sum() > 0.5 * 648
    assert set(res["A"]["bonds"]) == set(res["B"]["bonds"])
    e = ts.restart_errors(res["A"], res["B"])
    print("fused restart: " + ", ".join(f"{k} {v:.2e}" for k, v in e.items()))
    assert e["positions"] < 5e-15 and e["plastic_disp"] < 5e-12 and e["gamma"] < 5e-12, e
    assert e["bond_force"] < 5e-12 and e["atom_force"] < 5e-12, e


@pytest.mark.parametrize("pair,tau0,msg", [
    ("slip_warm_start yes", 0, "slip_warm_start yes needs slip"),
    ("slip_fused no slip_warm_start yes", 100e6, "slip_warm_start yes needs slip_fused yes"),
])
def test_fused_keywords_are_refused_where_they_do_not_apply(tmp_path, pair, tau0, msg):
    d = str(tmp_path)
    cc.bond_dump_include(d, slip=tau0 > 0)
    args = ["-in", os.path.join(ROOT, "scripts", "liggghts_decks", "slip_box.in"), "-var", "cells", "3", "-var", "steps", "20",
            "-var", "tau0", str(tau0), "-var", "pairextra", pair]
    rc, out = ts.lmp(args, d, expect_ok=False)
    assert rc != 0 and msg in out, out[-1500:]


BASELINE = os.environ.get("CRYSTAL_DEM_BASELINE_LMP")  # another build's lmp binary, e.g. main's


@pytest.mark.skipif(not BASELINE, reason="set CRYSTAL_DEM_BASELINE_LMP to another build's lmp binary (e.g. main's) to compare with it")
@pytest.mark.parametrize("mode", ["unfused", "fused"])
def test_same_bits_as_the_baseline_build(boxes, tmp_path, mode):
    """A change of the adapter that must not change results (issue 8 "Speed", eighth session:
    the Love-Weber records and the mean stress, on the fused and the unfused path alike) against
    the build it replaces: slip_box [001] run by CRYSTAL_DEM_BASELINE_LMP with the same deck and
    pair_style extras; the stress curve and every bond's force, torque and whole history (the
    fused cache included) after 600 steps are identical bits. (On by hand: CI has one build.)"""
    d = str(tmp_path / mode)
    os.makedirs(d)
    n = 9 + cc.history_layout(True, False)["_size"] + (NCACHE if mode != "unfused" else 0)
    cols = " ".join(f"c_bonds[{k}]" for k in range(1, n + 1))
    open(os.path.join(d, "bonddump.in"), "w").write(f'write_dump all local ${{bname}} {cols} modify format "{" ".join(["%.17g"] * n)}"\n')
    args = ["-in", os.path.join(ROOT, "scripts", "liggghts_decks", "slip_box.in"), "-var", "out", "box.json",
            "-var", "cells", "3", "-var", "steps", "600", "-var", "strain", "0.003"]
    args += ["-var", "pairextra", MODES[mode]]  # every mode has its keyword
    import subprocess
    p = subprocess.run([BASELINE, *args, "-log", "none"], cwd=d, capture_output=True, text=True, errors="replace", timeout=900,
                       stdin=subprocess.DEVNULL)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-2000:]
    curve = [json.loads(l) for l in open(os.path.join(d, "box.json"))]
    bonds = cc.canonical_bonds(cc.read_dump(os.path.join(d, "box.json.bonds")))
    c, b, _ = boxes[mode]
    assert curve == c
    assert set(bonds) == set(b) and len(b) == 648
    for k, v in b.items():
        assert np.array_equal(v["force"], bonds[k]["force"]) and np.array_equal(v["torque_i"], bonds[k]["torque_i"]), k
        assert np.array_equal(v["hist"], bonds[k]["hist"]), k


def test_default_is_fused_and_elastic_scenes_are_untouched(boxes, tmp_path):
    """slip_fused yes is the default (2026-12-15, ninth session): slip_box [001] with no
    slip_fused keyword has the fused step's cache in its history (every bond's, made at its
    first slip step) and the fused run's bits; without slip (tau0 0) the keyword is accepted and
    changes nothing: the same stress curve bit for bit with slip_fused yes, no and without it
    (until then slip_fused yes was refused there)."""
    c, b, _ = box(str(tmp_path / "default"), "default")
    cd, bd, _ = boxes["fused"]
    assert c == cd and set(b) == set(bd)
    for k, v in bd.items():
        assert np.array_equal(v["hist"], b[k]["hist"]), k
    curves = {}
    for name, extra in (("none", ""), ("yes", "slip_fused yes"), ("no", "slip_fused no")):
        d = str(tmp_path / f"elastic-{name}")
        os.makedirs(d)
        cc.bond_dump_include(d, slip=False)
        args = ["-in", os.path.join(ROOT, "scripts", "liggghts_decks", "slip_box.in"), "-var", "out", "e.json", "-var", "cells", "3",
                "-var", "steps", "40", "-var", "tau0", "0"] + (["-var", "pairextra", extra] if extra else [])
        ts.lmp(args, d)
        curves[name] = [json.loads(l) for l in open(os.path.join(d, "e.json"))]
    assert curves["none"] == curves["yes"] == curves["no"] and len(curves["none"]) >= 2
