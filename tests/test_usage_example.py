"""docs/usage.md's complete slip scene, run from the document itself (issue 8 "Done when": a user
can write a YADE scene with slipping, re-forming and breaking bonds from docs/usage.md alone).

The block after the marker is extracted verbatim and run through scripts/yade; the test judges
the curve it writes. So the example cannot rot: if the document's code stops working, or stops
showing the physics the text around it claims, this test fails."""
import json
import os
import re
import subprocess

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MARKER = "<!-- example: slip_scene"


def example_code():
    doc = open(os.path.join(ROOT, "docs", "usage.md")).read()
    assert MARKER in doc, "docs/usage.md lost its tested example"
    m = re.search(r"```python\n(.*?)```", doc[doc.index(MARKER):], re.S)
    return m.group(1)


def test_usage_example_slips_hardens_reforms_and_breaks(tmp_path):
    script = tmp_path / "example.py"
    script.write_text(example_code())
    env = dict(os.environ, CRYSTAL_DEM_NO_BUILD="1")
    p = subprocess.run([os.path.join(ROOT, "scripts", "yade"), str(script)], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=900, stdin=subprocess.DEVNULL)
    assert p.returncode == 0 and (tmp_path / "example.json").exists(), p.stdout[-3000:] + p.stderr[-3000:]
    d = json.loads((tmp_path / "example.json").read_text())
    c = d["curve"]
    assert d["bonds"] == 648  # 108 spheres x 12 neighbours / 2
    shear = [r for r in c if r["step"] <= d["shear_end"]]
    assert len(shear) >= 99 and len(c) - len(shear) >= 39  # 2500 + 1000 steps, a record every 25
    # Schmid under pure shear: sigma_xz = sqrt(6) tau_c on the flow plateau. Mean of the ratio over
    # the last fifth of the shear: measured +0.8 % (single records -0.2 ... +1.4 %, the one-step lag
    # of slip behind the strain and the re-formings' ripple); an isotropic criterion would not tie
    # the flow stress to tau_c by sqrt(6).
    ratio = [r["s_xz"] / (np.sqrt(6) * np.mean(r["tau_c"])) for r in shear[-len(shear) // 5:]]
    assert abs(np.mean(ratio) - 1) < 0.015, ratio
    # Voce hardening of every bond, from its own accumulated slip (kept through re-forming):
    # measured 2e-16 of tauSat over all records (the same formula in numpy: round-off only)
    t0, ts, h0 = 100e6, 150e6, 1e9
    err = max(abs(tc - (ts - (ts - t0) * np.exp(-h0 * g / (ts - t0)))) / ts
              for r in c for tc, g in zip(r["tau_c"], r["gamma"]))
    assert err < 1e-14, err
    # it hardened (the plateau's tau_c is past 95 % of the way to tauSat) and every bond slipped
    assert np.mean(shear[-1]["tau_c"]) > t0 + 0.95 * (ts - t0)
    assert shear[-1]["slipping"] == 648
    # re-forming: every bond re-formed at least once by the end of the shear (measured 648-756)
    # and none broke in shear
    assert shear[-1]["reformed"] >= 648 and shear[-1]["broken"] == 0
    # breakage in tension: bonds break (279 of 648 measured), never while the shear ran, and no
    # intact bond ever holds a normal traction above the tensile strength (1.2 GPa)
    assert c[-1]["broken"] > 100
    assert max(r["max_sigma_n"] for r in c) <= 1.2e9 * (1 + 1e-9)
    # the tension built up to the strength before the first break (measured 0.990 of it: the
    # largest intact traction over the records before the first break; records are 25 steps apart)
    first = next(k for k, r in enumerate(c) if r["broken"] > 0)
    assert max(r["max_sigma_n"] for r in c[:first]) > 0.95 * 1.2e9
