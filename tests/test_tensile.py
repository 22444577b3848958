"""Tensile virtual test (issue 9 item 3) and the single-crystal Schmid test in tension
(issue 8 hard case) through crystal_dem.tensile, the library of scripts/tensile.py."""
import json
import os

import pytest
from conftest import ROOT, run_yade


@pytest.fixture(scope="module")
def schmid(tmp_path_factory):
    return run_yade("tests/yade/case_tensile_schmid.py", tmp_path_factory.mktemp("tensile_schmid"))


def predicted(r, ax, offset):
    """Offset yield of the closed form: all active systems at the Schmid factor m, plastic
    strain m Gamma along the axis, so sigma = (tau0 + h0 offset / m) / m."""
    m = r[ax]["schmid"]
    return (r["tau0"] + r["h0"] * offset / m) / m


def test_offset_yield_on_the_four_axes_follows_schmid(schmid):
    r = schmid
    for ax in ("001", "011", "111", "123"):
        d = r[ax]
        assert d["bonds"] == 648 and d["broken_end"] == 0, d
        # every bond slips once yielded, and the lateral and shear stresses are held at zero
        # (measured below 0.27 % of the axial stress on the plastic part)
        assert d["slipping_late_max"] == 648, d
        assert d["lateral_max"] < 5e-3, d
        # Rp0.2 and Rp0.5 against the closed form (measured -0.32 .. +0.06 % for Rp0.2 and
        # -0.76 .. -0.29 % for Rp0.5 at 4e-6 per step: the one-step lag of slip behind the
        # force, which the half-rate run bounds at 0.1 %, and the servo's transient)
        for k, off in (("Rp02", 0.002), ("Rp05", 0.005)):
            assert d[k] is not None, d
            assert abs(d[k] / predicted(r, ax, off) - 1) < 1.2e-2, (ax, k, d[k], predicted(r, ax, off))
    y = {ax: r[ax]["Rp02"] for ax in ("001", "011", "111", "123")}
    # Schmid ratios (issue bar: 10 %), hardening included in the expectation
    for ax, schmid_ratio in (("111", 1.5), ("011", 1.0), ("123", 0.875)):
        expect = predicted(r, ax, 0.002) / predicted(r, "001", 0.002)
        assert abs(expect / schmid_ratio - 1) < 0.02  # the hardening term changes the ratio by < 2 %
        assert abs(y[ax] / y["001"] / expect - 1) < 1e-2, (ax, y)  # measured within 0.35 %
        assert abs(y[ax] / y["001"] / schmid_ratio - 1) < 0.1, (ax, y)
    assert min(y, key=y.get) == "123", y  # single slip yields first


def test_yield_is_rate_independent_at_the_default_rate(schmid):
    # quasi-static: halving the strain per step from 4e-6 (this test) to 2e-6 (the default
    # of scripts/tensile.py) changes Rp0.2 by -0.10 %, and from 2e-6 to 1e-6 by +0.17 %
    # (measured, docs/validation.md); on the HEAD of 2026-12-15 4e-6 -> 2e-6 gave +0.33 %
    # (249.74 -> 250.55 MPa; cause not isolated, see docs/validation.md "Quasi-static"): the
    # bar is the spread of those measurements, inside the issue's 1 %
    r = schmid
    assert abs(r["001_halfrate"]["Rp02"] / r["001"]["Rp02"] - 1) < 5e-3, (r["001"]["Rp02"], r["001_halfrate"]["Rp02"])


def _tensile_cli(tmp_path, *args):
    """Run scripts/tensile.py as a user would; return (stdout, JSON)."""
    import subprocess
    out = tmp_path / "tensile.json"
    env = dict(os.environ, CRYSTAL_DEM_NO_BUILD="1")
    cmd = [os.path.join(ROOT, "scripts", "yade"), "-j1", os.path.join(ROOT, "scripts", "tensile.py"), *args,
           "--out", str(out)]
    p = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=1200, stdin=subprocess.DEVNULL)
    assert p.returncode == 0 and out.exists(), p.stdout[-3000:] + p.stderr[-3000:]
    return p.stdout, json.loads(out.read_text())


def _read_legacy_vtk(path):
    """Minimal independent reader of a legacy ASCII VTK polydata file: point count, the
    points, line count, and the named data arrays (first value of each)."""
    lines = open(path).read().split("\n")
    d = {"arrays": {}}
    k = 0
    while k < len(lines):
        w = lines[k].split()
        if w and w[0] == "POINTS":
            d["points"] = [tuple(map(float, lines[k + 1 + j].split())) for j in range(int(w[1]))]
        elif w and w[0] == "LINES":
            d["lines"] = int(w[1])
        elif w and w[0] in ("SCALARS", "VECTORS", "TENSORS"):
            first = lines[k + (2 if w[0] == "SCALARS" else 1)].split()
            d["arrays"][w[1]] = float(first[0])
        k += 1
    return d


def test_cli_json_plot_and_vtk(tmp_path):
    # the user's command on a [123] single crystal (single slip) to 0.4 %: Rp0.2 against
    # the closed form, the JSON fields, the plot and the ParaView snapshots
    vtk = tmp_path / "vtk"
    stdout, r = _tensile_cli(tmp_path, "--axis", "123", "--tau0", "100", "--hardening", "linear", "--h0", "500",
                             "--strain", "0.004", "--vtk", str(vtk))
    m = r["schmid_factor"]
    assert abs(m - 0.4666) < 1e-4
    assert abs(r["Rp02"] / ((100e6 + 500e6 * 0.002 / m) / m) - 1) < 1.2e-2, r["Rp02"]  # measured +0.25 %
    assert r["Rp05"] is None  # not reached at 0.4 %: reported as missing, not extrapolated
    c = r["curve"]
    assert len(c["e_eng"]) == len(c["s_eng"]) == len(c["eps_true"]) > 100
    assert abs(c["e_eng"][-1] - 0.004) < 1e-4
    assert c["counts"]["intact"][-1] == 648 and c["counts"]["broken"][-1] == 0
    assert c["counts"]["gamma_mean"][-1] > 0 and not r["failed"]
    assert "Rp02" in stdout and "Schmid factor 0.4666" in stdout
    # still hardening at 0.4 %: no Considere maximum, so no Rm (not the last point relabelled)
    assert r["Rm_first"] is None and r["Rm_at_end"] and "Rm        n/a" in stdout
    assert "largest engineering stress" in stdout
    assert (tmp_path / "tensile.png").stat().st_size > 10000
    sph = _read_legacy_vtk(vtk / "tensile-spheres-00000000.vtk")
    bnd = _read_legacy_vtk(vtk / "tensile-intrs-00000000.vtk")
    assert len(sph["points"]) == 108 and sph["arrays"]["radius"] == 1e-3
    assert {"slipGamma", "ori"} <= set(sph["arrays"])
    assert bnd["lines"] == 648 and {"state", "slipGamma", "force"} <= set(bnd["arrays"])


def test_two_rates_strain_the_cell_at_each_rate(tmp_path):
    # the cheap large-strain setting of docs/validation.md "The tensile test at a converged rate":
    # damping 0.8, 4e-6 per step to --late-from, then 8e-6. The true strain is
    # ln(l/l0) and the cell is stretched by L_zz dt per step, so its slope against the step is
    # ln(1 + dstrain) exactly: 4e-6 and 8e-6 within 2e-6 and 4e-6 relative (measured -2.0e-6
    # before the switch; the switch lies on a servo call, so no step runs at a rate in between)
    import numpy as np
    stdout, r = _tensile_cli(tmp_path, "--axis", "001", "--tau0", "100", "--hardening", "linear", "--h0", "500",
                             "--strain", "0.012", "--dstrain", "4e-6", "--dstrain-late", "8e-6", "--late-from", "0.005",
                             "--damping", "0.8", "--no-plot")
    assert r["damping"] == 0.8 and r["dstrain"] == 4e-6 and r["late"]["dstrain"] == 8e-6, (r["damping"], r["late"])
    fs = r["late"]["from_step"]
    assert fs % 10 == 0 and abs(np.expm1(fs * 4e-6) - 0.005) < 4e-5, fs
    st, ep = np.array(r["curve"]["step"]), np.array(r["curve"]["eps_true"])
    per_step = np.diff(ep) / np.diff(st)  # between records (every 10 steps, at the servo calls)
    a, b = st[:-2], st[1:-1]  # without the final record (taken after the last step, off the servo grid)
    per_step = per_step[:-1]
    for m, ds in (((a >= 21) & (b <= fs), 4e-6), (a >= fs + 10, 8e-6)):  # the first block runs at rest
        assert m.sum() > 50 and np.abs(per_step[m] / ds - 1).max() < 1e-5, (ds, per_step[m].min(), per_step[m].max())
    assert r["steps"] == fs + int(np.ceil((np.log1p(0.012) - fs * 4e-6) / 8e-6))
    assert abs(r["curve"]["e_eng"][-1] - 0.012) < 1e-4  # the first servo block (10 steps at rest) is the deficit
    # yield lies before the switch (about 0.3 %): Rp0.2 on the closed form, as in the single-rate runs
    assert abs(r["Rp02"] / ((100e6 + 500e6 * 0.002 / 0.40825) / 0.40825) - 1) < 1.2e-2, r["Rp02"]
    assert "8.0e-06 per step" in stdout


def test_specimen_failure_stops_with_a_message(tmp_path):
    # bonds far weaker in tension (30 MPa) than the slip strength: they break in the elastic
    # range, the cracks run through the block and the test stops (measured: at 0.04 %
    # strain, 432 of 648 bonds broken, stress 0)
    stdout, r = _tensile_cli(tmp_path, "--axis", "001", "--tau0", "100", "--tensile-strength", "30", "--strain", "0.01",
                             "--no-plot")
    assert "SPECIMEN FAILED" in stdout and r["failed"]
    c = r["curve"]
    assert c["s_eng"][-1] < 0.05 * r["Rm"]
    assert c["counts"]["broken"][-1] > 0.5 * r["bonds"]
    assert c["e_eng"][-1] < 0.005  # stopped long before the requested 1 %


def test_bad_input_gets_clear_errors(tmp_path):
    import subprocess
    env = dict(os.environ, CRYSTAL_DEM_NO_BUILD="1")
    for args, msg in ((["--axis", "1,2"], "axis '1,2'"), (["--tau0", "-5"], "tau0"),
                      (["--hardening", "voce", "--tau0", "100", "--tauSat", "50"], "tauSat >= tau0"),
                      (["--material", "unobtainium"], "unknown material"),
                      # new neighbours act in re-forming steps only: asked for without re-forming
                      # (the material files re-form at 0.1, so re-forming is switched off here)
                      (["--reform", "0", "--neighbours", "-1"], "act only when bonds re-form")):
        p = subprocess.run([os.path.join(ROOT, "scripts", "yade"), os.path.join(ROOT, "scripts", "tensile.py"),
                            "--tau0", "100", *args, "--out", str(tmp_path / "x.json")], env=env, capture_output=True,
                           text=True, timeout=600, stdin=subprocess.DEVNULL)
        assert msg in p.stdout + p.stderr, (args, p.stdout[-1500:], p.stderr[-1500:])
        assert not (tmp_path / "x.json").exists()


def _considere_module():
    import importlib.util
    spec = importlib.util.spec_from_file_location("tensile_considere",
                                                  os.path.join(ROOT, "calibration", "tensile_considere.py"))
    m = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(m)
    return m


def test_considere_point_against_closed_forms():
    # the analysis of docs/validation.md "The Considere point" on curves whose maximum is known
    import math

    import numpy as np
    c = _considere_module()
    eps = np.linspace(0.0, math.log(1.45), 400)  # a tensile.py run's record spacing (about 400 records)
    # Hollomon sigma = K eps^n: theta = n sigma / eps = sigma at eps = n exactly
    for n in (0.15, 0.24, 0.3):
        sig = 1.2e9 * np.maximum(eps, 1e-6) ** n
        cp = c.considere_point(eps, sig, half_width=0.01)
        # measured: |eps_c - n| <= 2.5e-4 (the window's curvature bias and the record spacing 9.3e-4)
        assert abs(cp["eps"] - n) < 1e-3, (n, cp)
        rm, eu, inner = c.max_of(eps, sig * np.exp(-eps))
        assert inner and abs(math.log1p(eu) - n) < 1e-3
    # a Voce aggregate sigma = M tau(beta eps): the closed form of voce_aggregate_considere
    # against the numerical theta = sigma crossing and the maximum of the engineering curve
    for tau0, ts, h0, M, beta in ((132e6, 403e6, 767e6, 2.26, 2.8), (86.4e6, 311e6, 1080e6, 2.38, 2.8),
                                  (132e6, 600e6, 300e6, 2.26, 2.5)):
        cf = c.voce_aggregate_considere(tau0, ts, h0, M, beta)
        sig = M * c.voce_tau(beta * eps, tau0, ts, h0)
        cp = c.considere_point(eps, sig, half_width=0.01)
        if cf["eps_u"] < eps[-1] - 0.01:
            assert abs(cp["eps"] - cf["eps_u"]) < 1e-3, (cf, cp)  # measured <= 1.5e-4
            rm, eu, inner = c.max_of(eps, sig * np.exp(-eps))
            assert inner and abs(rm / cf["Rm"] - 1) < 1e-5, (rm, cf)  # flat at the maximum: grid error ~1e-7
        else:
            assert cp is None  # the closed form puts the maximum past the end: none found
    # a monotonic curve whose theta stays above sigma has no Considere point (exponential)
    assert c.considere_point(eps, 3e8 * np.exp(1.5 * eps), half_width=0.01) is None


def test_considere_split_adds_up_to_the_hardening_rate():
    # theta = M dtau/deps + tau dM/deps (product rule of sigma = M tau(Gamma)) on a synthetic run
    # whose M rises with strain, as the fixed network's does (docs/validation.md); the mean slip
    # comes on sparse records as in a tensile.py JSON (every 20th of about 400)
    import numpy as np
    c = _considere_module()
    e_eng = np.linspace(0, 0.45, 400)
    eps = np.log1p(e_eng)
    p = dict(tau0=132e6, tauSat=403e6, h0=767e6, hardening="voce")
    gam = 2.8 * eps
    M = 2.2 + 0.8 * eps ** 2
    sig = M * c.voce_tau(gam, p["tau0"], p["tauSat"], p["h0"])
    ic = list(range(0, 400, 20)) + [399]  # tensile.py counts the bonds at the last record as well
    d = dict(plastic=p, curve=dict(e_eng=list(e_eng), eps_true=list(eps), sigma_true=list(sig),
                                   counts=dict(e_eng=list(e_eng[ic]), gamma_mean=list(gam[ic]))))
    s = c.split(d)
    k = (eps > 0.03) & (eps < eps[-1] - 0.03)
    # the law's part from the Voce slope and dGamma/deps, the network's as the remainder of theta;
    # the remainder equals tau dM/deps taken directly (measured within 2.8e-3 of theta: the
    # windows' second-order error); it is up to 41 % of theta here, so dropping it would show
    rel = np.abs(s["theta_net"][k] - s["theta_net_direct"][k]) / s["theta"][k]
    assert rel.max() < 5e-3, rel.max()
    assert (s["theta_net"][k] / s["theta"][k]).max() > 0.3
    assert np.allclose(s["M"], M, rtol=1e-9)
    assert np.allclose(s["dGamma_deps"][k], 2.8, rtol=1e-6)


def test_rm_is_the_first_considere_maximum_not_the_late_rise():
    # Rm of scripts/tensile.py and tensile_rm_seeds.py (2026-12-15, eighth session): the FIRST
    # maximum of the engineering stress (theta = sigma, slopes over +/-0.025 of true strain), not
    # the largest value, which on the polycrystal is the fixed network's late rise. A Voce
    # aggregate (constant M up to 25 % true strain: closed form voce_aggregate_considere) whose
    # M then rises as the network's does (+12 % by the end) has a larger stress at the end;
    # first_maximum must return the closed form's maximum.
    import math

    import numpy as np
    c = _considere_module()
    assert c.RM_HALF_WIDTH == 0.025
    eps = np.linspace(0.0, math.log(1.45), 400)
    tau0, ts, h0 = 124.6e6, 470e6, 1350e6  # the room-temperature set's magnitudes
    M = 2.3 + 20 * np.maximum(eps - 0.25, 0) ** 2
    sig = M * c.voce_tau(2.8 * eps, tau0, ts, h0)
    cf = c.voce_aggregate_considere(tau0, ts, h0, 2.3, 2.8)
    fm = c.first_maximum(eps, sig)
    # measured -3.4e-6 in Rm (the maximum is flat) and +7.5e-4 in strain (window bias + records)
    assert abs(fm["Rm_first"] / cf["Rm"] - 1) < 2e-5, (fm, cf)
    assert abs(fm["Rm_first_at"] - cf["e_u"]) < 2e-3, (fm, cf)
    se = sig * np.exp(-eps)
    assert se.max() > 1.02 * fm["Rm_first"] and np.argmax(se) == len(se) - 1  # the late rise is larger (measured 1.023)
    # Hollomon sigma = K eps^n: Rm = K n^n e^-n at engineering strain e^n - 1 (measured within 3.5e-6 and 9.5e-4)
    for n in (0.12, 0.24):
        fm = c.first_maximum(eps, 1.2e9 * np.maximum(eps, 1e-6) ** n)
        assert abs(fm["Rm_first"] / (1.2e9 * n ** n * math.exp(-n)) - 1) < 2e-5 and abs(fm["Rm_first_at"] - math.expm1(n)) < 2e-3
    # a curve that keeps hardening faster than the stress has no Rm: None, not its last point
    assert c.first_maximum(eps, 3e8 * np.exp(1.5 * eps))["Rm_first"] is None


def test_issue_command_runs_at_the_calibrated_setting_and_yield_is_converged_in_record_spacing(tmp_path):
    # `tensile.py --grains 50 --material ni_rt` (the issue's command) to 0.8 %, on the 500-sphere
    # RVE of the calibration: the ni_rt file re-forms, so the defaults are the setting its plastic
    # parameters were calibrated at (4e-6 per step, damping 0.8, the Gershgorin step; before
    # 2026-12-15 ninth session: 2e-6, 0.2, Lanczos, a different trajectory of the network).
    # Records: every servo call (10 steps) up to 1 % strain, whatever the run's length; the offset
    # yields are converged in that spacing (every 2nd record: measured below 0.05 %), while the
    # spacing of a 30 % run (every 160 steps) put E and the yields off (measured +0.4 to +0.6 %).
    import numpy as np
    stdout, r = _tensile_cli(tmp_path, "--grains", "50", "--material", "ni_rt", "--n", "500", "--strain", "0.008",
                             "--no-plot")
    assert r["dstrain"] == 4e-6 and r["damping"] == 0.8 and r["dt_estimate"] == "gershgorin" and r["calibrated_setting"]
    assert r["plastic"]["reformDistance"] > 0 and "calibrated at" in stdout
    c = r["curve"]
    assert np.all(np.diff(c["step"])[:-1] == 10)  # every servo call recorded (the last record: after the last step)
    e, s = np.array(c["e_eng"]), np.array(c["s_eng"])
    slip = np.array(c["slipping"])

    def analyse(k):
        # crystal_dem.tensile.analyse (which imports YADE) on every k-th record, written out: E
        # through the origin on the records before the first slip, the offset lines at 0.2 and 0.5 %
        ee, ss, sl = e[::k], s[::k], slip[::k]
        first = np.nonzero(sl > 0)[0]
        kel = max(first[0] if len(first) else len(ee), 3)
        E = float(np.sum(ee[1:kel] * ss[1:kel]) / np.sum(ee[1:kel] ** 2))
        out = [E]
        for off in (0.002, 0.005):
            g = ss - E * (ee - off)
            j = np.nonzero((g[:-1] > 0) & (g[1:] <= 0))[0][0]
            t = g[j] / (g[j] - g[j + 1])
            out.append(ss[j] + t * (ss[j + 1] - ss[j]))
        return np.array(out)
    a1 = analyse(1)
    assert abs(a1[1] / r["Rp02"] - 1) < 1e-12 and abs(a1[2] / r["Rp05"] - 1) < 1e-12  # the same analysis as the script's
    # every 2nd record: E -0.06 %, Rp0.2 +0.003 %, Rp0.5 +0.002 % (measured)
    assert np.all(np.abs(analyse(2)[1:] / a1[1:] - 1) < 3e-4), (analyse(2), a1)
    # every 16th (a 30 % run's spacing before): E -9.3 %, Rp0.2 +0.42 %, Rp0.5 +0.33 % (measured)
    coarse = analyse(16)
    assert coarse[0] < 0.95 * a1[0] and coarse[1] > 1.002 * a1[1] and coarse[2] > 1.002 * a1[2], (coarse, a1)
    # the user's command reproduces the calibration's in-sample run of this RVE (seed 1, the file's
    # result, 0.1 MPa rounding): the same setting, the same trajectory (measured: every digit of E,
    # Rp0.2 and Rp0.5 equal to the calibration's 30 % run, whose records are as dense to 1 %)
    cal = json.load(open(os.path.join(ROOT, "calibration", "params", "ni_rt_plastic.json")))
    s1 = next(x for x in cal["result"]["seeds"] if x["seed"] == 1)
    assert r["plastic"]["tau0"] == cal["tau0"] and r["plastic"]["h0"] == cal["h0"], r["plastic"]
    assert abs(r["Rp02"] / 1e6 - s1["Rp02"]) < 0.06 and abs(r["Rp05"] / 1e6 - s1["Rp05"]) < 0.06, (r["Rp02"], r["Rp05"], s1)
