"""Calibration sweeps: resumable, and the same results through a Dask cluster."""
import json
import os

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture
def sweep(monkeypatch):
    # Dask workers are fresh interpreters: they must find the package too
    monkeypatch.setenv("PYTHONPATH", os.path.join(ROOT, "python"))
    from crystal_dem import sweeps
    return sweeps


def jobs(mod, tmp_path, tag):
    pts = [dict(C11=100e9, C12=0.0, C44=z * 50e9, formulation="imposed") for z in (1.0, 2.0)]
    return [dict(params=p, n=250, seed=1, tol=1e-4, material="ni_600C", relax_steps=0,
                 out=str(tmp_path / tag / f"{mod.key(p)}.json")) for p in pts]


def test_sweep_resumes_without_rerunning(sweep, tmp_path, capsys):
    js = jobs(sweep, tmp_path, "local")
    first = sweep.execute(js, workers=2)
    mtimes = [os.path.getmtime(j["out"]) for j in js]
    # C44 scales with C44* (affine): the second point is stiffer in shear
    assert first[1]["result"]["C44"] > first[0]["result"]["C44"]
    capsys.readouterr()
    again = sweep.execute(js, workers=2)
    assert "2 already done, 0 to run" in capsys.readouterr().out
    assert [os.path.getmtime(j["out"]) for j in js] == mtimes  # nothing was run again
    assert [r["result"] for r in again] == [r["result"] for r in first]
    # an interrupted point (only the .tmp written) is not taken as done
    os.replace(js[0]["out"], js[0]["out"] + ".tmp")
    capsys.readouterr()
    sweep.execute(js, workers=1)
    assert "1 already done, 1 to run" in capsys.readouterr().out


def test_sweep_through_dask_gives_the_same_results(sweep, tmp_path):
    from dask.distributed import LocalCluster
    local = sweep.execute(jobs(sweep, tmp_path, "local"), workers=2)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        remote = sweep.execute(jobs(sweep, tmp_path, "dask"), workers=2, dask_address=cluster.scheduler_address)
    for a, b in zip(local, remote):
        for k in ("C11", "C12", "C44"):
            assert b["result"][k] == pytest.approx(a["result"][k], rel=1e-12)
