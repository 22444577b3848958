# Schmid test in tension through the tensile virtual test (crystal_dem.tensile, the library
# of scripts/tensile.py; issue 8 hard case, issue 9 item 3): a 108-sphere FCC single crystal
# pulled along [001], [011], [111] and [123] at constant true strain rate, lateral and shear
# stresses held at zero, linear hardening tau_c = tau0 + h0 Gamma. Yield is the 0.2 % offset
# stress Rp0.2 (and Rp0.5), found by the offset line of the measured E.
#
# Closed form (docs/theory.md, Slip): with all active systems at the Schmid factor m, the
# plastic strain along the axis is eps_p = m Gamma, so at the offset eps_p = p
#     sigma(p) = (tau0 + h0 p / m) / m,
# ratios sigma[111]/sigma[001] = 1.50 for perfect plasticity (1.517 with this h0 at p=0.2 %).
# Also: [001] again at half the strain rate (quasi-static check of the default rate).
import numpy as np
from common import *
from crystal_dem import tensile

TAU0, H0 = 100e6, 500e6
# engineering strain: past Rp0.5 on every axis (at most 0.0061 along [111]), at twice the
# default strain per step (4e-6) to keep the test short; the half-rate run (the default
# 2e-6) only to past Rp0.2 (0.0029)
out = dict(tau0=TAU0, h0=H0)
for ax, dstrain, strain in (("001", 4e-6, 0.007), ("011", 4e-6, 0.007), ("111", 4e-6, 0.007), ("123", 4e-6, 0.007),
                            ("001", 2e-6, 0.0035)):
    spec = tensile.Specimen(NI600, dict(tau0=TAU0, hardening="linear", h0=H0), kind="lattice",
                            axis=tensile.parse_axis(ax), cells=3, damping=0.2, log=lambda *a, **k: None)
    rec = tensile.run_tension(spec, strain=strain, dstrain=dstrain, block=10, record_every=10,
                              log=lambda *a, **k: None)
    res = tensile.analyse(rec)
    key = ax if dstrain == 4e-6 else ax + "_halfrate"
    m = tensile.schmid_factor(tensile.parse_axis(ax))
    out[key] = dict(res, schmid=m, bonds=spec.nbonds0, steps=rec["steps"], wall_s=rec["wall_s"],
                    lateral_max=float(np.max(rec["lateral"][len(rec["lateral"]) // 2:])),
                    slipping_late_max=int(max(rec["slipping"][len(rec["slipping"]) // 2:])),
                    slipping_late_mean=float(np.mean(rec["slipping"][len(rec["slipping"]) // 2:])), broken_end=rec["counts"]["broken"][-1],
                    slipping_first_strain=float(next((e for e, n in zip(rec["e_eng"], rec["slipping"]) if n), -1)))
    print(key, {k: out[key][k] for k in ("E", "Rp02", "Rp05", "lateral_max", "wall_s")}, flush=True)
write(out)
