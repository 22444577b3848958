import json
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "python"))


def run_yade(script, tmp_path, args=(), timeout=1200, threads=1):
    """Run a YADE script through scripts/yade; return the JSON it wrote to $CASE_OUT."""
    out = tmp_path / (os.path.basename(script) + ".json")
    env = dict(os.environ, CASE_OUT=str(out), CRYSTAL_DEM_NO_BUILD="1",
               PYTHONPATH=os.path.join(ROOT, "tests", "yade"))
    cmd = [os.path.join(ROOT, "scripts", "yade"), f"-j{threads}", os.path.join(ROOT, script), *args]
    p = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout, stdin=subprocess.DEVNULL)
    if p.returncode != 0 or not out.exists():
        raise AssertionError(f"{script} failed (rc={p.returncode}):\n{p.stdout[-3000:]}\n{p.stderr[-3000:]}")
    return json.loads(out.read_text())


@pytest.fixture
def yade(tmp_path):
    return lambda script, **kw: run_yade(script, tmp_path, **kw)
