"""YADE side of the LIGGGHTS energy cross-check (tests/test_liggghts_energy.py): the scene and
prescribed path of scripts/crosscheck.py's YADE side (yade_side, unchanged), with O.trackEnergy
on; writes crosscheck's JSON plus O.energy at the end. Internal:
    CROSSCHECK_IN=in.json CROSSCHECK_OUT=out.json scripts/yade -j1 tests/yade/case_liggghts_energy.py
"""
import importlib.util
import json
import os
import sys

import crystal_dem  # noqa: E402  (scripts/yade puts ROOT/python on the path; YADE's __file__ is not this script)
from crystal_dem import yadescene as ys  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(crystal_dem.__file__))))
from yade import O  # noqa: E402

_spec = importlib.util.spec_from_file_location("crosscheck", os.path.join(ROOT, "scripts", "crosscheck.py"))
cc = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(cc)

_engines = ys.engines


def engines(*args, **kw):  # yade_side builds its engines after O.reset(): switch energy tracking on there
    O.trackEnergy = True
    return _engines(*args, **kw)


ys.engines = engines
it0 = O.iter
cc.yade_side()
if not O.trackEnergy or O.iter <= it0:  # O.run can return without raising when the worker thread threw
    raise RuntimeError(f"energy tracking was not on or the scene did not run (iter {O.iter})")
out = json.load(open(os.environ["CROSSCHECK_OUT"]))
out["energy"] = {k: float(O.energy[k]) for k in O.energy.keys()}
out["iter"] = O.iter
json.dump(out, open(os.environ["CROSSCHECK_OUT"], "w"))
