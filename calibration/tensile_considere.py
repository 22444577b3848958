"""The Considere point of the tensile virtual test (issue 9): why the engineering stress of the
polycrystal has no maximum before 45 % strain, and whether any Voce parameters within the
BCR-661 bars would give one.

    /usr/bin/python3 calibration/tensile_considere.py analyse RUN.json [--png fig.png]
    /usr/bin/python3 calibration/tensile_considere.py scan RUN.json [--png fig.png]

Considere: under uniaxial tension at constant volume, the engineering stress s = sigma e^-eps
(eps the true strain) has its maximum where the hardening rate theta = d sigma / d eps falls to
the true stress sigma. 'analyse' computes theta along a run of scripts/tensile.py (local
least-squares slope over +/- --half-width of true strain, so the +/-5 MPa steps of a 500-sphere
network do not swamp it) and splits it by the product rule of sigma = M tau(Gamma), tau the
bonds' Voce strength at their mean accumulated slip Gamma (calibration/tensile_study.py
'hardening'):

    theta = M dtau/deps  (the law's hardening)  +  tau dM/deps  (the aggregate factor's, the network's)

The maximum needs theta = sigma; with the law alone (M constant) theta_law falls as the bonds
saturate, so a rising M is what can hold it above sigma.

'scan' asks whether some parameters inside the bars would put a maximum before the end of the
run: it keeps the run's kinematics, M(eps) and Gamma(eps), and recomputes the curve
s(eps) = M(eps) tau(Gamma(eps)) e^-eps for tau0, h0, tauSat on a grid (the surrogate; its error
is measured in docs/validation.md by predicting one run from another). tau0 follows Rp0.2 through
the run's M_eff = Rp0.2 / tau0; Rp0.5 fixes h0 only loosely (Rp0.5 - Rp0.2 = gradual yield +
M_eff^2 h0 (0.005 - 0.002), tensile_calibrate.py), so h0 is scanned over the range the bars allow.

Pure functions (no YADE): tests/test_tensile.py checks them on closed forms (Hollomon:
eps_u = n; a Voce aggregate with constant M: voce_aggregate_considere).
"""
import argparse
import json
import math
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def local_slope(x, y, half_width):
    """d y / d x at every x: least-squares line through the points within +/- half_width."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    out = np.full(len(x), np.nan)
    for k, xk in enumerate(x):
        m = np.abs(x - xk) <= half_width
        if m.sum() >= 3:
            xm = x[m] - x[m].mean()
            out[k] = float(np.sum(xm * (y[m] - y[m].mean())) / np.sum(xm * xm))
    return out


def considere_point(eps, sigma, half_width=0.01, eps_min=0.02):
    """First true strain past eps_min where theta = d sigma/d eps falls to sigma (linear
    interpolation of theta - sigma between records), with the true stress there; None if
    theta stays above sigma to the end (no maximum of the engineering stress)."""
    eps = np.asarray(eps, float)
    sigma = np.asarray(sigma, float)
    theta = local_slope(eps, sigma, half_width)
    g = theta - sigma
    ok = (eps >= eps_min) & (eps <= eps[-1] - half_width) & np.isfinite(g)
    idx = np.nonzero(ok[:-1] & ok[1:] & (g[:-1] > 0) & (g[1:] <= 0))[0]
    if len(idx) == 0:
        return None
    k = idx[0]
    t = g[k] / (g[k] - g[k + 1])
    return dict(eps=float(eps[k] + t * (eps[k + 1] - eps[k])), sigma=float(sigma[k] + t * (sigma[k + 1] - sigma[k])))


RM_HALF_WIDTH = 0.025  # the Rm definition's window: the curve has +/-5 MPa steps, over +/-0.01 theta scatters by +/-500 MPa


def first_maximum(eps, sigma, half_width=RM_HALF_WIDTH):
    """Rm of the model (scripts/tensile.py, tensile_rm_seeds.py): the engineering stress
    sigma e^-eps at the first Considere point, with its engineering strain; None if there is none."""
    cp = considere_point(eps, sigma, half_width=half_width)
    if cp is None:
        return dict(Rm_first=None, Rm_first_at=None, Rm_half_width=half_width)
    return dict(Rm_first=float(cp["sigma"] * math.exp(-cp["eps"])), Rm_first_at=float(math.expm1(cp["eps"])),
                Rm_half_width=half_width)


def voce_tau(gamma, tau0, tauSat, h0):
    gamma = np.asarray(gamma, float)
    if tauSat <= tau0:
        return np.full_like(gamma, tau0)
    return tauSat - (tauSat - tau0) * np.exp(-h0 * gamma / (tauSat - tau0))


def voce_dtau(gamma, tau0, tauSat, h0):
    gamma = np.asarray(gamma, float)
    if tauSat <= tau0:
        return np.zeros_like(gamma)
    return h0 * np.exp(-h0 * gamma / (tauSat - tau0))


def voce_aggregate_considere(tau0, tauSat, h0, M, beta):
    """Closed form for an aggregate sigma = M tau(Gamma), Gamma = beta eps (constant M and beta,
    elastic strain neglected): theta = M beta h0 e^-x and sigma = M (tauSat - (tauSat - tau0) e^-x)
    with x = beta h0 eps / (tauSat - tau0), so theta = sigma at e^-x = tauSat / (beta h0 + tauSat - tau0).
    Returns the true strain eps_u, the engineering uniform elongation, sigma_u and Rm = sigma_u e^-eps_u."""
    a = tauSat - tau0
    x = math.log((beta * h0 + a) / tauSat)
    eps_u = a * x / (beta * h0)
    sig_u = M * (tauSat - a * math.exp(-x))
    return dict(eps_u=eps_u, e_u=math.expm1(eps_u), sigma_u=sig_u, Rm=sig_u * math.exp(-eps_u))


def kinematics(d):
    """(eps_true, sigma_true, Gamma_mean, Gamma's record spacing) of a tensile.py JSON: stress on
    the curve's records (about 400), the mean slip interpolated from the bond counts (every
    20th record, so about 25 points: a Python loop over the bonds)."""
    c, cur = d["curve"]["counts"], d["curve"]
    eps = np.array(cur["eps_true"])
    sig = np.array(cur["sigma_true"])
    e_c = np.log1p(np.array(c["e_eng"]))
    gam = np.interp(eps, e_c, np.array(c["gamma_mean"]))
    spacing = float(np.max(np.diff(e_c))) if len(e_c) > 1 else 0.0
    return eps, sig, gam, spacing


def split(d, half_width=0.01):
    """theta, its law and network parts, M, tau along a run (arrays on the curve's records).
    dGamma/deps and dM/deps are taken over a window of at least the bond counts' spacing."""
    p = d["plastic"]
    eps, sig, gam, spacing = kinematics(d)
    hw_c = max(half_width, 0.75 * spacing)
    tau = voce_tau(gam, p["tau0"], p.get("tauSat", p["tau0"]), p.get("h0", 0.0))
    M = sig / tau
    theta = local_slope(eps, sig, half_width)
    dGde = local_slope(eps, gam, hw_c)
    th_law = M * voce_dtau(gam, p["tau0"], p.get("tauSat", p["tau0"]), p.get("h0", 0.0)) * dGde
    th_net = theta - th_law  # the product rule's other term, tau dM/deps (checked in tests/test_tensile.py)
    return dict(eps=eps, sigma=sig, gamma=gam, tau=tau, M=M, theta=theta, theta_law=th_law, theta_net=th_net,
                dGamma_deps=dGde, theta_net_direct=tau * local_slope(eps, M, hw_c))


def surrogate_curve(d, tau0, tauSat, h0):
    """Engineering curve of the run's kinematics (M(eps), Gamma(eps)) with other Voce parameters."""
    s = split(d)
    tau = voce_tau(s["gamma"], tau0, tauSat, h0)
    return s["eps"], s["M"] * tau * np.exp(-s["eps"])


def max_of(eps, s_eng, end_margin=0.005):
    """(Rm, engineering strain at Rm, interior?) of a curve; interior = the maximum lies more than
    end_margin of true strain before the end and the curve falls by > 0.2 % after it."""
    k = int(np.argmax(s_eng))
    interior = bool(eps[k] < eps[-1] - end_margin and s_eng[-1] < 0.998 * s_eng[k])
    return float(s_eng[k]), float(math.expm1(eps[k])), interior


def bars(material):
    sys.path.insert(0, os.path.join(ROOT, "python"))
    from crystal_dem import reference
    r = reference.load()["tensile"]
    if material == "ni_rt":
        c = r["nimonic75_rt_bcr661"]
        return dict(Rp02=(c["Rp02"] - c["Rp02_unc"], c["Rp02"] + c["Rp02_unc"]),
                    Rp05=(c["Rp05"] - c["Rp05_unc"], c["Rp05"] + c["Rp05_unc"]), Rm=(0.95 * c["Rm"], 1.05 * c["Rm"]),
                    A=c.get("elongation_percent"))
    c = r["nimonic75_600C"]
    return dict(Rp02=tuple(c["Rp02_range"]), Rp05=None, Rm=tuple(c["Rm_range"]), A=None)


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("mode", choices=["analyse", "scan"])
    ap.add_argument("json")
    ap.add_argument("--half-width", type=float, default=0.01, help="true-strain half window of the local slopes")
    ap.add_argument("--png")
    ap.add_argument("--predict", help="scan: 'tauSat:Rm,...' (MPa) of other runs of the same RVE, predicted by the surrogate")
    a = ap.parse_args(argv)
    d = json.load(open(a.json))
    p = d["plastic"]
    s = split(d, a.half_width)
    cp = considere_point(s["eps"], s["sigma"], a.half_width)
    out = dict(json=a.json, plastic=p, considere=cp, Rm=d["Rm"], uniform_elongation=d["uniform_elongation"],
               Rm_at_end=d["Rm_at_end"])
    if a.mode == "analyse":
        print(f"{a.json}: Rm {d['Rm'] / 1e6:.1f} MPa at {100 * d['uniform_elongation']:.1f} %"
              + (" (the last point)" if d["Rm_at_end"] else ""))
        print(f"{'e_eng':>6s} {'sigma':>7s} {'theta':>7s} {'th/sig':>6s} {'th_law':>7s} {'th_net':>7s} {'M':>6s} {'tau':>6s} "
              f"{'Gamma':>6s} {'dG/de':>6s}")
        rows = []
        for k in range(len(s["eps"])):
            if not np.isfinite(s["theta"][k]):
                continue
            r = {key: float(s[key][k]) for key in s}
            rows.append(r)
            if k % max(1, len(s["eps"]) // 24) == 0:
                print(f"{math.expm1(r['eps']):6.3f} {r['sigma'] / 1e6:7.1f} {r['theta'] / 1e6:7.1f} {r['theta'] / r['sigma']:6.3f} "
                      f"{r['theta_law'] / 1e6:7.1f} {r['theta_net'] / 1e6:7.1f} {r['M']:6.3f} {r['tau'] / 1e6:6.1f} "
                      f"{r['gamma']:6.3f} {r['dGamma_deps']:6.2f}")
        print("Considere point (theta = sigma):", "none before the end" if cp is None else
              f"true strain {cp['eps']:.4f} (engineering {math.expm1(cp['eps']):.4f}), sigma {cp['sigma'] / 1e6:.1f} MPa")
        out["rows"] = rows
        if a.png:
            import matplotlib
            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
            fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 4))
            e = 100 * np.expm1(s["eps"])
            ax.plot(e, s["sigma"] / 1e6, "k", label="true stress sigma")
            ax.plot(e, s["theta"] / 1e6, "C0", label="theta = d sigma / d eps")
            ax.plot(e, s["theta_law"] / 1e6, "C1--", label="M d tau/d eps (the law)")
            ax.plot(e, s["theta_net"] / 1e6, "C2:", label="theta - M dtau/d eps = tau dM/d eps (the network)")
            ax.axhline(0, color="gray", lw=0.5)
            ax.plot(100 * np.array(d["curve"]["e_eng"]), np.array(d["curve"]["s_eng"]) / 1e6, "C3", lw=0.8,
                    label="engineering stress")
            if cp:
                ax.plot(100 * math.expm1(cp["eps"]), cp["sigma"] / 1e6, "rv", label="Considere point")
            ax.set_ylim(-600, max(2000.0, 1.3 * max(s["sigma"]) / 1e6))
            ax.set_xlabel("engineering strain (%)")
            ax.set_ylabel("MPa")
            ax.legend(fontsize=7)
            ax.set_title(f"{d['material']}, seed {d['seed']}, tauSat {p.get('tauSat', 0) / 1e6:.0f} MPa, dstrain {d['dstrain']:g}; "
                         f"slopes over +/-{a.half_width:g}", fontsize=9)
            ax2.plot(e, s["M"], "C2", label="M = sigma / tau(Gamma)")
            ax2.set_xlabel("engineering strain (%)")
            ax2.set_ylabel("aggregate factor M")
            ax3 = ax2.twinx()
            ax3.plot(e, s["tau"] / 1e6, "C1--", label="tau(Gamma_mean) (MPa)")
            ax3.set_ylabel("tau (MPa)")
            ax2.legend(loc="upper left", fontsize=7)
            ax3.legend(loc="lower right", fontsize=7)
            fig.tight_layout()
            fig.savefig(a.png, dpi=110)
            print(f"wrote {a.png}")
    else:
        b = bars(d["material"])
        hw = a.half_width
        Meff = d["Rp02"] / p["tau0"] if d.get("Rp02") else None
        tau0s = np.linspace(b["Rp02"][0], b["Rp02"][1], 5) * 1e6 / Meff
        # Rp0.5 - Rp0.2 = gradual yield + M^2 h0 0.003 (tensile_calibrate.py); the run's h0 gives the
        # run's difference, so the bars allow h0 +/- (their width of the difference) / (M^2 0.003)
        if b["Rp05"]:
            dlo = b["Rp05"][0] - b["Rp02"][1]
            dhi = b["Rp05"][1] - b["Rp02"][0]
            dnow = (d["Rp05"] - d["Rp02"]) / 1e6 if d.get("Rp05") else 0.0
            h_lo = max(0.0, p["h0"] + (dlo - dnow) * 1e6 / (Meff ** 2 * 0.003))
            h_hi = p["h0"] + (dhi - dnow) * 1e6 / (Meff ** 2 * 0.003)
        else:
            h_lo, h_hi = 0.25 * p["h0"], 2.0 * p["h0"]
        h0s = np.linspace(max(h_lo, 0.05 * p["h0"]), h_hi, 8)
        A = b.get("A")  # elongation after fracture: the specimen must neck before it
        e_lim = A / 100 if A else math.expm1(s["eps"][-1])
        first_in, global_in = [], []
        for t0 in tau0s:
            for h0 in h0s:
                for ts in np.linspace(t0 + 5e6, 3 * p.get("tauSat", 400e6), 120):
                    tau = voce_tau(s["gamma"], t0, ts, h0)
                    sig = s["M"] * tau
                    se = sig * np.exp(-s["eps"])
                    rm, eu, inner = max_of(s["eps"], se)
                    r = dict(tau0=t0 / 1e6, h0=h0 / 1e6, tauSat=ts / 1e6)
                    if b["Rm"][0] * 1e6 <= rm <= b["Rm"][1] * 1e6:
                        global_in.append(dict(r, Rm=rm / 1e6, e_u=eu, interior=inner))
                    c1 = considere_point(s["eps"], sig, hw)
                    if c1 is not None:
                        s1 = c1["sigma"] * math.exp(-c1["eps"])
                        if b["Rm"][0] * 1e6 <= s1 <= b["Rm"][1] * 1e6 and math.expm1(c1["eps"]) <= e_lim:
                            first_in.append(dict(r, first_max=s1 / 1e6, e_u=math.expm1(c1["eps"])))
        out.update(Meff=Meff, h0_range=[h_lo / 1e6, h_hi / 1e6], tau0_range=[tau0s[0] / 1e6, tau0s[-1] / 1e6],
                   global_max_in_bar=global_in, first_max_in_bar=first_in, elongation_limit=e_lim)
        print(f"surrogate of {a.json} (its M(eps), Gamma(eps)): M_eff {Meff:.3f}; tau0 {tau0s[0] / 1e6:.1f}-{tau0s[-1] / 1e6:.1f} MPa "
              f"(Rp0.2 bar), h0 {h_lo / 1e6:.0f}-{h_hi / 1e6:.0f} MPa (Rp0.5 bar), tauSat scanned; Rm bar "
              f"{b['Rm'][0]:.0f}-{b['Rm'][1]:.0f} MPa")
        if cp:
            print(f"  the run itself: first Considere point at e = {100 * math.expm1(cp['eps']):.1f} %, engineering stress there "
                  f"{cp['sigma'] * math.exp(-cp['eps']) / 1e6:.1f} MPa (Rm reported: the global maximum {d['Rm'] / 1e6:.1f})")
        gi = [r for r in global_in if r["interior"]]
        print(f"  sets with the global maximum inside the Rm bar: {len(global_in)}, of which {len(gi)} interior"
              + (f" (earliest at {100 * min(r['e_u'] for r in gi):.1f} %)" if gi else ""))
        if first_in:
            e = min(first_in, key=lambda r: r["e_u"])
            l = max(first_in, key=lambda r: r["e_u"])
            print(f"  sets whose FIRST Considere maximum is inside the Rm bar and before {100 * e_lim:.1f} %: {len(first_in)}; "
                  f"e_u {100 * e['e_u']:.1f}-{100 * l['e_u']:.1f} %; tauSat {min(r['tauSat'] for r in first_in):.0f}-"
                  f"{max(r['tauSat'] for r in first_in):.0f} MPa; e.g. {e}")
        else:
            print(f"  no set has its first Considere maximum inside the Rm bar before {100 * e_lim:.1f} %")
        if a.predict:
            for spec in a.predict.split(","):
                ts, rm_meas = (float(x) for x in spec.split(":"))
                tau = voce_tau(s["gamma"], p["tau0"], ts * 1e6, p["h0"])
                se = s["M"] * tau * np.exp(-s["eps"])
                rm, eu, inner = max_of(s["eps"], se)
                print(f"  prediction at tauSat {ts:g}: Rm {rm / 1e6:.1f} MPa at {100 * eu:.1f} % against the run's {rm_meas:.1f} "
                      f"({100 * (rm / 1e6 / rm_meas - 1):+.1f} %)")
                out.setdefault("predictions", []).append(dict(tauSat=ts, Rm=rm / 1e6, e_u=eu, measured=rm_meas))
    res = os.path.join(ROOT, "results", f"considere-{a.mode}-{os.path.splitext(os.path.basename(a.json))[0]}.json")
    os.makedirs(os.path.dirname(res), exist_ok=True)
    json.dump(out, open(res, "w"), indent=1, default=float)
    print(f"wrote {os.path.relpath(res, ROOT)}")
    return out


if __name__ == "__main__":
    main()
