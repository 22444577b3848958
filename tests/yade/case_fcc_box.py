# YADE side of the LIGGGHTS elastic-box cross-check: the same periodic FCC crystal as
# scripts/liggghts_decks/elastic_box.in (cells^3 unit cells, R = 0.5 mm, a0 = 2 sqrt(2) R,
# Ni 600 C contact constants, orientation identity), stretched along x by the same strain;
# secant C11 = sxx/eps and C12 = syy/eps from the bond forces.
import os

import numpy as np
from common import write
from yade import O, Vector3, Matrix3

from crystal_dem import yadescene as ys

cells = int(os.environ.get("CASE_CELLS", "3"))
eps = float(os.environ.get("CASE_STRAIN", "2e-4"))
R = 0.5e-3
a0 = 2 * np.sqrt(2) * R
L = cells * a0
O.periodic = True
O.cell.setBox(L, L, L)
mat = O.materials.append(ys.material(221e9, 145e9, 102e9))
ys.fcc_lattice(cells, a0, R, mat)
O.engines = ys.engines(detection=1.001)
O.dt = 1e-12
nb = ys.bond_now()
F = np.diag([1 + eps, 1.0, 1.0])
O.cell.hSize = Matrix3(*F.ravel()) * O.cell.hSize
for b in O.bodies:
    p = b.state.pos
    b.state.pos = Vector3(*(F @ np.array([p[0], p[1], p[2]])))
O.step()
S = ys.bond_stress()
write(dict(bonds=nb, secant_xx=S[0, 0] / eps, secant_yy=S[1, 1] / eps, sxy=S[0, 1]))
