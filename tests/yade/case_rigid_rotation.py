# A pre-strained bonded cluster (two grains) rotated rigidly in 1-degree increments: at 90
# and 180 degrees the forces and torques must be the initial ones rotated (objectivity).
# Run twice: bonds alone, and bonds plus the many-body volumetric term.
import numpy as np
from common import *
from yade import AnisoBondVolumetric

out = {}


def run(vol, tag):
  rng = np.random.default_rng(7)
  O.reset()
  mat = O.materials.append(ys.material(*NI600))
  a0 = 2 * np.sqrt(2) * R  # FCC lattice constant for nearest neighbours at 2R
  pts = fcc_cluster(a0, cells=1)
  qa, qb = random_quat(rng), random_quat(rng)
  ids = []
  for p in pts:
      b = utils.sphere(tuple(p), R, material=mat, fixed=True)
      b.state.ori = qa if p[0] < 0.5 * a0 else qb  # two grains
      ids.append(O.bodies.append(b))
  O.engines = ys.engines(detection=1.01, extra=[AnisoBondVolumetric(lambdaV=100e9)] if vol else [])
  O.dt = 1e-9
  nb = ys.bond_now()
  # pre-strain: random small displacements and rotations
  for i in ids:
      s = O.bodies[i].state
      s.pos = s.pos + Vector3(*(1e-4 * R * rng.normal(size=3)))
      s.ori = Quaternion(Vector3(*random_unit(rng)), 1e-4) * s.ori
  O.step()
  f0 = np.array([vec(O.forces.f(i)) for i in ids])
  t0 = np.array([vec(O.forces.t(i)) for i in ids])
  x0 = [Vector3(O.bodies[i].state.pos) for i in ids]
  o0 = [Quaternion(O.bodies[i].state.ori) for i in ids]
  c = Vector3(*np.mean([vec(x) for x in x0], axis=0))
  axis = Vector3(*random_unit(rng))
  out[tag + "bonds"] = nb
  for deg in range(1, 181):
      P = Quaternion(axis, np.radians(deg))
      for i, x, o in zip(ids, x0, o0):
          O.bodies[i].state.pos = c + P * (x - c)
          O.bodies[i].state.ori = P * o
      O.step()
      if deg in (90, 180):
          PM = qmat(P)
          f = np.array([vec(O.forces.f(i)) for i in ids])
          t = np.array([vec(O.forces.t(i)) for i in ids])
          out[f"{tag}force_err_{deg}"] = float(np.abs(f - f0 @ PM.T).max() / np.abs(f0).max())
          out[f"{tag}torque_err_{deg}"] = float(np.abs(t - t0 @ PM.T).max() / np.abs(t0).max())
  out[tag + "bonds_after"] = len(ys.bonds())


run(False, "")
run(True, "vol_")
write(out)
