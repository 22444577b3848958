"""LIGGGHTS aniso_bond: write_restart / read_restart in the middle of a tension-to-failure path
with slip and re-forming (issue 8: "restart continues exactly with slipped and broken bonds").

The path is scripts/crosscheck.py's fail_path (two-grain cluster of 108 atoms, 450 bonds,
prescribed velocities and spins past yield, drift across the processor boundary; slip with
linear hardening, re-forming at 0.004 of the bond radius, breakage in tension, plastic
bending/twisting with breakage at the rotation limit). Reference A: 100 steps, write_restart, 100 steps (np 1). B: read_restart at step 100
and 100 steps, on 1 and on 2 processes. Before the restart 8 bonds broke, 128 re-formed and
the intact ones slip; after it 98 more break and 407 re-form (344 intact at the end). Every bond (intact and broken) must continue
with the same state: flag, mode, force, d_p, Gamma, psi_p, accumulated plastic rotation.
"""
import importlib.util
import os
import subprocess

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
_spec = importlib.util.spec_from_file_location("crosscheck", os.path.join(ROOT, "scripts", "crosscheck.py"))
cc = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(cc)

HALF = 100
MOTION = ["unfix integr", "fix integr all nve", "fix zero all setforce 0 0 0"]


def restarted_deck(mat, bondopts, dt):
    kw = "type 1 " + " ".join(f"{k} {v}" for k, v in mat.items())
    return f"""processors   * 1 1
read_restart r.{HALF}
newton       off
communicate  single vel yes
neighbor     1e-4 bin
neigh_modify delay 0
fix ori all property/atom crystalOrientation vector yes yes no 1 0 0 0
fix mat all crystal/material {kw}
pair_style   gran model off tangential off cohesion aniso_bond bond_step 0 {bondopts}
pair_coeff   * *
compute      bonds all pair/gran/local id force torque history
fix          integr all nve
fix          zero all setforce 0 0 0
timestep     {dt!r}
run          {HALF}
write_dump   all custom out.atoms id type x y z vx vy vz fx fy fz tqx tqy tqz modify format "%d %d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g"
variable     bname string out.bonds
include      bonddump.in
"""


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("failrestart")
    p, vel, omega, steps, dt = cc.fail_path()
    assert steps == 2 * HALF
    mat = cc.FAIL_MAT
    bondopts = f"bond_distance_factor {p['factor']} contact_distance_factor 1.2 volume_factor {cc.SLIP_VF!r}"
    # A: uninterrupted (two runs with a write_restart between them)
    A = cc.run_liggghts(p, mat, str(d / "A"), 1, steps=HALF, dt=dt, vel=vel, omega=omega, bondopts=bondopts,
                        extra=MOTION + [f"run {HALF}", f"write_restart r.{HALF}"])
    out = dict(A=A, A_bonds=cc.liggghts_fail_bonds(A), p=p)
    for n in (1, 2):
        w = d / f"B{n}"
        w.mkdir()
        (w / f"r.{HALF}").write_bytes((d / "A" / f"r.{HALF}").read_bytes())
        (w / "bonddump.in").write_text((d / "A" / "bonddump.in").read_text())
        (w / "in.restart").write_text(restarted_deck(mat, bondopts, dt))
        pr = subprocess.run([os.path.join(ROOT, "scripts", "liggghts"), "-np", str(n), "-in", "in.restart", "-log", "log.liggghts"], cwd=w,
                            capture_output=True, text=True, errors="replace", timeout=1800, stdin=subprocess.DEVNULL)
        assert pr.returncode == 0, pr.stdout[-3000:] + pr.stderr[-2000:]
        B = dict(bonds=cc.canonical_bonds(cc.read_dump(str(w / "out.bonds"))), stdout=pr.stdout)
        out[f"B{n}"] = B
        out[f"B{n}_bonds"] = cc.liggghts_fail_bonds(B)
    return out


def test_the_path_breaks_bonds_before_and_after_the_restart(runs):
    first = cc.counts_line(runs["A"]["stdout"].split("aniso_bond: step 100:")[0] + "aniso_bond: step 100:" +
                           runs["A"]["stdout"].split("aniso_bond: step 100:")[1].split("\n")[0])
    last = cc.counts_line(runs["A"]["stdout"])
    assert first is not None and last is not None
    assert first[2] >= 5 and last[2] >= 50, (first, last)  # breaks in both halves (measured 8 and 98 of 450)
    assert first[3] >= 50 and last[3] >= 200, (first, last)  # re-formings (measured 128 and 407)
    b = runs["A_bonds"]
    assert sum(v["gamma"] > 0 for v in b.values()) > 400  # slipped
    assert sum(v["pracc"] > 0 for v in b.values()) > 100  # plastic bending/twisting


@pytest.mark.parametrize("n", [1, 2])
def test_restart_continues_exactly(runs, n):
    A, B = runs["A_bonds"], runs[f"B{n}_bonds"]
    e, state, onlyA, onlyB = cc.compare_fail(A, B)
    assert state == 0 and onlyA == 0 and onlyB == 0, (state, onlyA, onlyB)
    assert len(A) == len(runs["p"]["bonds"])  # intact + broken = formed: none lost or duplicated
    # prescribed motion: positions after the restart are the written ones, so the state
    # continues bit for bit (measured 0.0 for every quantity, np 1 and np 2)
    for k, v in e.items():
        assert v == 0.0, (k, v)
    # the counts printed at the end: intact bonds, broken pairs, breaks and re-formings of the second half
    assert cc.counts_line(runs[f"B{n}"]["stdout"]) == cc.counts_line(runs["A"]["stdout"])
    # and the re-forming count of every bond
    assert all(A[k]["reforms"] == B[k]["reforms"] for k in A)
