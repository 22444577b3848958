# The main job's summary: one table of the three virtual tests of a material (elasticity,
# tensile, creep) against the reference values, from the JSON files the tests wrote.
#     python3 scripts/summary.py results/main            (./run main calls it)
# Each figure is labelled with what it is compared against and whether that reference was a
# calibration target (in-sample) or not (held out); see docs/validation.md for each.
import json
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))
from crystal_dem import polycrystal, reference  # noqa: E402

d = sys.argv[1] if len(sys.argv) > 1 else os.path.join(reference.REPO_ROOT, "results", "main")
ref = reference.load()
rows = []


def row(test, quantity, model, target, note):
    rows.append((test, quantity, model, target, note))


def load(name):
    p = os.path.join(d, name + ".json")
    return json.load(open(p)) if os.path.exists(p) else None


el = load("elasticity")
if el:
    t = el["target"]
    for k in ("C11", "C12", "C44"):
        row("elasticity", f"{k} [GPa], seed {el['seed']}", f"{el['result'][k] / 1e9:.1f}", f"{t[k] / 1e9:.1f}",
            f"{100 * el['errors'][k]:+.1f} %, in-sample (calibration seed)")
        for h in el.get("held_out", []):
            row("elasticity", f"{k} [GPa], seed {h['seed']}", f"{h['result'][k] / 1e9:.1f}", f"{t[k] / 1e9:.1f}",
                f"{100 * h['errors'][k]:+.1f} %, held out")
te = load("tensile")
if te:
    C11, C12, C44 = te["crystal"]
    hill = polycrystal.hill_average(C11, C12, C44)
    E = te["E"]
    row("tensile", "E [GPa]", f"{E / 1e9:.1f}", f"Hill {hill['hill']['E'] / 1e9:.1f} (Reuss {hill['reuss']['E'] / 1e9:.1f})",
        f"{100 * (E / hill['hill']['E'] - 1):+.1f} % from Hill ({te.get('grain_boundary_rule', 'series')} grain-boundary rule, docs/validation.md)")
    band = ref["tensile"]["nimonic75_600C"] if te["material"] == "ni_600C" else None
    cert = ref["tensile"]["nimonic75_rt_bcr661"] if te["material"] == "ni_rt" else None
    for k, lab in (("Rp02", "Rp0.2"), ("Rp05", "Rp0.5")):
        v = te.get(k)
        vs = f"{v / 1e6:.1f}" if v else "n/a"
        if band and k == "Rp02":
            lo, hi = band["Rp02_range"]
            row("tensile", f"{lab} [MPa]", vs, f"{lo:.0f}-{hi:.0f} (estimate)",
                ("inside" if v and lo <= v / 1e6 <= hi else "OUTSIDE")
                + "; tau0 fitted to it on another specimen, this one held out")
        elif cert:
            c, u = cert[k], cert[k + "_unc"]
            row("tensile", f"{lab} [MPa]", vs, f"{c:.0f} +/- {u:.0f} (BCR-661)",
                (f"{100 * (v / 1e6 / c - 1):+.1f} %" if v else "")
                + ", tau0/h0 fitted to it on another specimen, this one held out")
        else:
            row("tensile", f"{lab} [MPa]", vs, "-", "no reference at this temperature")
    row("tensile", "Rm [MPa]", f"{te['Rm'] / 1e6:.1f}" + (" (not reached)" if te["Rm_at_end"] else ""),
        "550-620 (estimate)" if band else (f"{cert['Rm']:.0f} (BCR-661)" if cert else "-"),
        f"run to {te['curve']['e_eng'][-1] * 100:.0f} % strain only; Rm needs --strain 0.45 (docs/validation.md)"
        if te["Rm_at_end"] else "")
cr = load("creep")
if cr:
    tgt = ref["creep"]["target_600C_160MPa"]["min_creep_rate_per_s"]
    if cr.get("grains") is None:
        spec = (f"[{','.join(f'{v:g}' for v in cr['axis'])}] single crystal, {cr['spheres']} spheres",
                "scripts/creep.py --single-crystal (its default, the 500-sphere polycrystal, does not fit this job)")
    else:
        spec = (f"polycrystal, {cr['spheres']} spheres, {cr['grains']} grains, seed {cr['seed']}",
                f"{cr.get('grain_boundary_rule')} grain-boundary rule, as tensile; {cr.get('bonds_broken', 0)} bonds broken")
    row("creep", "specimen", spec[0], "", spec[1])
    # a polycrystal whose bonds broke: the intact network's minimum and end of primary (the whole
    # curve's are the damaged network's, docs/validation.md)
    intact = cr.get("intact") if cr.get("grains") is not None and cr.get("first_break_s") is not None else None
    if intact:
        cr = dict(cr, min_rate_per_s=intact["min_rate_per_s"], end_of_primary_s=intact["end_of_primary_s"])
    row("creep", "minimum rate [1/s]" + (" (intact network)" if intact else ""), f"{cr['min_rate_per_s']:.2e}",
        f"{tgt:.1e} (NOT certified)", "rate constant calibrated to it (in-sample)")
    for k, lab in (("time_to_2pct_s", "time to 2 % [h]"), ("time_to_4pct_s", "time to 4 % [h]"),
                   ("end_of_primary_s", "end of primary [h]")):
        v = cr.get(k)
        row("creep", lab, f"{v / 3600:.0f}" if v else "not reached", "BCR-425 certified (values not in the repo)",
            "prediction")

w = [max(len(str(r[i])) for r in rows + [("test", "quantity", "model", "reference", "")]) for i in range(5)]
print("\n== summary of the virtual tests (" + d + ")")
hdr = ("test", "quantity", "model", "reference", "")
for r in [hdr] + rows:
    print("  ".join(str(x).ljust(w[i]) for i, x in enumerate(r)))
