"""O.save / O.load mid-run in YADE (issue 11, item 7): the run continues bit for bit, also
with the volumetric term and slipping bonds (docs/performance.md "Save and restart")."""


def test_save_load_continues_the_run_bit_for_bit(yade):
    r = yade("tests/yade/case_save_load.py")
    for name, c in r.items():
        assert c["bond_count"][0] == c["bond_count"][1] > 500, (name, c)
        for k in ("pos", "ori", "vel", "angvel", "bonds"):
            assert c[k] == 0.0, (name, k, c)
    # the second scene really is plastic (581 of 592 bonds slipping in the last step)
    assert r["full"]["slipping_last_step"] > 500 and r["full"]["gamma_max"] > 1e-3, r
