# Bad input gives clear Python errors, and the process survives to run a valid scene.
import math
import numpy as np
from common import *

out = {}


def expect(fn, name):
    out[name] = errtext(fn)


expect(lambda: ys.material(100e9, 120e9, 50e9), "C12_above_C11")
expect(lambda: ys.material(221e9, 145e9, -1e9), "negative_C44")
expect(lambda: ys.material(221e9, -150e9, 102e9), "negative_bulk")
expect(lambda: ys.material(float("nan"), 145e9, 102e9), "nan_constant")
expect(lambda: ys.material(*NI600, formulation="isotropic"), "bad_formulation")
expect(lambda: ys.material(*NI600, formulation="emergent", aspectN=-2), "bad_aspect")
for d in (0.0, -8400.0, math.nan):
    expect(lambda: ys.material(*NI600, density=d), f"density_{d}")
from yade import Ip2_CubicCrystalMat_CubicCrystalMat_AnisoBondPhys as Ip2, AnisoBondVolumetric as Vol
for rf in (0.0, -1.0, math.nan):
    expect(lambda: Ip2(radiusFactor=rf), f"radius_factor_{rf}")
expect(lambda: setattr(Ip2(), "radiusFactor", -2.0), "radius_factor_set")
for lv in (-1e9, math.nan):
    expect(lambda: Vol(lambdaV=lv), f"lambdaV_{lv}")
for vf in (0.0, -1.0):
    expect(lambda: Vol(lambdaV=1e9, volumeFactor=vf), f"volumeFactor_{vf}")


def nan_orientation():
    pair_scene(np.array([1.0, 0, 0]), Quaternion(math.nan, 0, 0, 0), Quaternion(1, 0, 0, 0))


expect(nan_orientation, "nan_orientation")
# a valid scene still runs afterwards
ids = pair_scene(np.array([0.0, 0, 1]), Quaternion(1, 0, 0, 0), Quaternion(1, 0, 0, 0))
O.bodies[1].state.pos = O.bodies[1].state.pos + Vector3(0, 0, 1e-9)
O.step()
out["after_force_z"] = O.forces.f(1)[2]
write(out)
