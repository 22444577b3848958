"""LIGGGHTS aniso_bond: bonds survive write_restart/read_restart. A bonded, spinning FCC
packing run 200 steps in one go must give the same forces and torques as 100 steps, restart,
100 steps (contact history, orientations and rotations since formation are restored)."""
import os
import subprocess

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

FIRST = """atom_style   sphere
atom_modify  map array sort 0 0
newton       off
communicate  single vel yes
units        si
boundary     p p p
variable a0 equal 2*sqrt(2)*0.5e-3
variable L equal 3*${a0}
region       box block 0 ${L} 0 ${L} 0 ${L} units box
create_box   1 box
lattice      fcc ${a0} origin 0.25 0.25 0.25
create_atoms 1 box
set          group all diameter 1e-3 density 8400
variable rvx atom normal(0.0,1.0,15485863)
variable rvy atom normal(0.0,1.0,32452843)
variable rvz atom normal(0.0,1.0,49979687)
set          group all vx v_rvx vy v_rvy vz v_rvz
set          group all omegax 1000 omegay -500
fix ori all property/atom crystalOrientation vector yes yes no 0.9238795325112867 0 0 0.3826834323650898
fix mat all crystal/material type 1 C11 221e9 C12 145e9 C44 102e9
neighbor     1e-4 bin
neigh_modify delay 0
pair_style   gran model off tangential off cohesion aniso_bond
pair_coeff   * *
fix          integr all nve/sphere
timestep     5e-9
run          100
write_restart r.100
run          100
write_dump   all custom full.atoms id fx fy fz tqx tqy tqz modify format "%d %.17g %.17g %.17g %.17g %.17g %.17g" sort id
"""

SECOND = """read_restart r.100
newton off
communicate  single vel yes
neighbor     1e-4 bin
neigh_modify delay 0
fix ori all property/atom crystalOrientation vector yes yes no 1 0 0 0
fix mat all crystal/material type 1 C11 221e9 C12 145e9 C44 102e9
pair_style   gran model off tangential off cohesion aniso_bond
pair_coeff   * *
fix          integr all nve/sphere
timestep     5e-9
run          100
write_dump   all custom restarted.atoms id fx fy fz tqx tqy tqz modify format "%d %.17g %.17g %.17g %.17g %.17g %.17g" sort id
"""


def run(deck, d):
    (d / "deck.in").write_text(deck)
    p = subprocess.run([os.path.join(ROOT, "scripts", "liggghts"), "-in", "deck.in", "-log", "none"], cwd=d,
                       capture_output=True, text=True, errors="replace", timeout=600, stdin=subprocess.DEVNULL)
    assert p.returncode == 0, p.stdout[-3000:]
    return p.stdout


def test_restart_continues_bonds_exactly(tmp_path):
    out1 = run(FIRST, tmp_path)
    assert "648 bonds formed at step 0" in out1
    out2 = run(SECOND, tmp_path)
    assert "bonds formed" not in out2  # nothing re-formed: the bonds came back from the restart file
    a = np.loadtxt(tmp_path / "full.atoms", skiprows=9)
    b = np.loadtxt(tmp_path / "restarted.atoms", skiprows=9)
    assert len(a) == len(b) == 108
    scale = np.max(np.abs(a[:, 1:4]))
    assert scale > 1.0  # the packing is strained by then (forces of order 100 N)
    assert np.max(np.abs(a[:, 1:] - b[:, 1:])) < 1e-12 * scale
