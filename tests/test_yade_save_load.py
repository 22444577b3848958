"""O.save / O.load mid-run in YADE (issue 11, item 7): an elastic scene continues bit for bit;
with the volumetric term and slipping bonds it continues to round-off, not bit for bit
(measured 2026-12-15: bond forces 4.7e-9 N of 1172 N, positions 1.2e-17 m; docs/performance.md
"Save and restart")."""


def test_save_load_continues_the_run(yade):
    r = yade("tests/yade/case_save_load.py")
    e, f = r["elastic"], r["full"]
    assert e["bond_count"][0] == e["bond_count"][1] > 500, r
    for k in ("pos", "ori", "vel", "angvel", "bonds"):
        assert e[k] == 0.0, (k, r)  # bit for bit
    # slip and volumetric term active: the run really is plastic ...
    assert f["slipping_last_step"] > 500 and f["gamma_max"] > 1e-3, r
    assert f["bond_count"][0] == f["bond_count"][1], r
    # ... and continues to round-off (measured 4e-12 of the force scale, 1.2e-17 m): a missed
    # state (plastic displacement, hardening, volumetric sites) would show at 1e-3 and above
    assert f["bonds"] < 1e-10 * f["force_scale"], r
    assert f["pos"] < 1e-15, r
