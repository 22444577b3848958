# Creep sweeps in the analytic limit (issue 10): calibration/creep_sweep.py on a single crystal
# whose bonds all carry the default law, written to $CASE_OUT; tests/test_creep.py checks that
# it recovers the law's n = 5 and Q = 276 kJ/mol.
import os
import sys

from crystal_dem import reference

sys.argv = ["creep_sweep.py", "--out", os.environ["CASE_OUT"], "--stresses", "120,160,200",
            "--temperatures", "848.15,873.15,898.15", "--cells", "2", "--max-strain-increment", "1.6e-4"]
path = os.path.join(reference.REPO_ROOT, "calibration", "creep_sweep.py")
exec(compile(open(path).read(), path, "exec"), globals())  # as YADE runs a script (its labels need these globals)
