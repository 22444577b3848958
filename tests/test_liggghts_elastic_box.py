"""LIGGGHTS aniso_bond: periodic FCC single crystal under fix deform (scripts/liggghts_decks/
elastic_box.in). For a crystal aligned with the lattice every particle is a centre of
symmetry, so the deformation stays affine and the stress from the pair virial must equal the
affine modulus of the bond network, C_ijkl = (1/V) sum_bonds L^2 K_ik n_j n_l, with
K = A/L Gamma(n) (docs/theory.md, "Imposed formulation: the Christoffel tensor" and "The affine
bound on the Cauchy pressure"), computed here independently."""
import json
import os
import subprocess

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
C11, C12, C44 = 221e9, 145e9, 102e9
R = 0.5e-3


def affine_C():
    def chris(m):
        G = np.diag([C11 * m[0] ** 2 + C44 * (m[1] ** 2 + m[2] ** 2), C11 * m[1] ** 2 + C44 * (m[0] ** 2 + m[2] ** 2),
                     C11 * m[2] ** 2 + C44 * (m[0] ** 2 + m[1] ** 2)])
        for i, j in ((0, 1), (0, 2), (1, 2)):
            G[i, j] = G[j, i] = (C12 + C44) * m[i] * m[j]
        return G
    a0, L, A = 2 * np.sqrt(2) * R, 2 * R, np.pi * R ** 2
    C = np.zeros((3, 3, 3, 3))
    for v in ([1, 1, 0], [1, -1, 0], [1, 0, 1], [1, 0, -1], [0, 1, 1], [0, 1, -1]):  # 6 bonds per atom
        n = np.array(v) / np.sqrt(2)
        C += np.einsum("ik,j,l->ijkl", A / L * chris(n), n, n) * L ** 2
    return C / (a0 ** 3 / 4)


def run_box(tmp_path, np_, name):
    out = tmp_path / f"{name}.json"
    cmd = [os.path.join(ROOT, "scripts", "liggghts"), "-np", str(np_), "-in",
           os.path.join(ROOT, "scripts", "liggghts_decks", "elastic_box.in"), "-log", "none",
           "-var", "cells", "3", "-var", "steps", "40", "-var", "out", str(out)]
    p = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, errors="replace", timeout=600,
                       stdin=subprocess.DEVNULL)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    lines = [json.loads(l) for l in out.read_text().splitlines() if l.startswith("{")]
    return lines[-1]["summary"], lines[:-1], p.stdout


def test_uniaxial_stretch_gives_affine_moduli(tmp_path):
    s1, hist, stdout = run_box(tmp_path, 1, "np1")
    assert "648 bonds formed at step 0" in stdout
    C = affine_C()
    # measured at strain 1.95e-4: C11 3.0e-13 (5.0e-6 before elastic_box.in divided the virial
    # by the volume the forces were computed in), C12 -1.95e-4 (the geometric nonlinearity,
    # = -strain to 2e-4 of itself: systematic, hence the 5x margin)
    assert abs(s1["secant_xx"] / C[0, 0, 0, 0] - 1) < 1e-11, (s1, C[0, 0, 0, 0])
    assert abs(s1["secant_yy"] / C[1, 1, 0, 0] - 1) < 1e-3, (s1, C[1, 1, 0, 0])
    # linear response along the way (measured 8.1e-13 at most), no shear stress (2.1e-18)
    for h in hist:
        assert abs(h["sxx"] / h["strain"] / C[0, 0, 0, 0] - 1) < 2e-11
        assert abs(h["sxy"]) < 1e-16 * abs(h["sxx"])
    s2, _, _ = run_box(tmp_path, 2, "np2")
    # measured 2.7e-15 and 0 (the same bonds and forces; the virial summed in another order)
    assert abs(s2["secant_xx"] / s1["secant_xx"] - 1) < 1e-13 and abs(s2["secant_yy"] / s1["secant_yy"] - 1) < 1e-13


def test_yade_and_liggghts_agree_on_the_elastic_box(tmp_path):
    """Same crystal, same strain in both engines: the secant C11 and C12 agree to round-off
    (both run the same core). Measured -8.2e-13 (C11) and -2.6e-13 (C12), repeatable; before
    elastic_box.in corrected the volume of its stress (see there) both were +5.0e-6. The issue's
    requirement was 1 %."""
    import sys
    sys.path.insert(0, os.path.join(ROOT, "tests"))
    from conftest import run_yade
    lig, _, _ = run_box(tmp_path, 1, "np1")
    os.environ["CASE_CELLS"], os.environ["CASE_STRAIN"] = "3", repr(lig["strain"])
    try:
        y = run_yade("tests/yade/case_fcc_box.py", tmp_path)
    finally:
        del os.environ["CASE_CELLS"], os.environ["CASE_STRAIN"]
    assert y["bonds"] == 648
    assert abs(y["secant_xx"] / lig["secant_xx"] - 1) < 2e-11, (y, lig)
    assert abs(y["secant_yy"] / lig["secant_yy"] - 1) < 2e-11, (y, lig)
    print(f"YADE/LIGGGHTS secant C11 {y['secant_xx'] / lig['secant_xx'] - 1:+.2e}, C12 {y['secant_yy'] / lig['secant_yy'] - 1:+.2e}")
