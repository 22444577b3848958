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
from yade import O, PyRunner  # noqa: E402

_spec = importlib.util.spec_from_file_location("crosscheck", os.path.join(ROOT, "scripts", "crosscheck.py"))
cc = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(cc)

_engines = ys.engines


before_slip = {}


def record_before_slip():
    # O.energy after the law of this iteration and before its AnisoBondSlip: the re-formings
    # of the slip step of YADE's last iteration have no counterpart in the LIGGGHTS run (it
    # would make them at the start of its next pass), so the cross-check compares these
    before_slip.clear()
    before_slip.update({k: float(O.energy[k]) for k in O.energy.keys()})


def engines(*args, **kw):  # yade_side builds its engines after O.reset(): switch energy tracking on there
    O.trackEnergy = True
    kw["extra"] = [PyRunner(command="record_before_slip()", iterPeriod=1)] + list(kw.get("extra", ()))
    return _engines(*args, **kw)


ys.engines = engines
globals().update(locals())  # yade runs the script with separate locals: make its names visible to PyRunner
it0 = O.iter
cc.yade_side()
if not O.trackEnergy or O.iter <= it0:  # O.run can return without raising when the worker thread threw
    raise RuntimeError(f"energy tracking was not on or the scene did not run (iter {O.iter})")
out = json.load(open(os.environ["CROSSCHECK_OUT"]))
out["energy"] = {k: float(O.energy[k]) for k in O.energy.keys()}
out["energy_before_last_slip"] = dict(before_slip)
out["iter"] = O.iter
json.dump(out, open(os.environ["CROSSCHECK_OUT"], "w"))
