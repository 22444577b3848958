"""Running sweep points: each point is one `scripts/yade scripts/elasticity.py` run with its
own JSON output; a point whose output exists is not run again (so an interrupted sweep
resumes), and a point is written atomically (.tmp, then renamed) so a half-written one is
never taken as done. Points go through a concurrent.futures executor: a local process pool,
or a Dask distributed cluster (its Client is itself a concurrent.futures executor).
"""
import concurrent.futures as cf
import hashlib
import json
import os
import subprocess
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def run_point(job):
    """One DEM virtual test (runs in a worker); returns the result dict."""
    out = job["out"]
    if os.path.exists(out):
        return json.load(open(out))
    os.makedirs(os.path.dirname(out), exist_ok=True)
    pfile = out[:-5] + ".params.json"
    json.dump(job["params"], open(pfile, "w"))
    cmd = [os.path.join(ROOT, "scripts", "yade"), os.path.join(ROOT, "scripts", "elasticity.py"), "--params", pfile,
           "--out", out + ".tmp", "--no-plot", "--n", str(job["n"]), "--seed", str(job["seed"]), "--material", job["material"],
           "--tol", str(job["tol"]), "--formulation", job["params"].get("formulation", "imposed")]
    if job.get("relax_steps") is not None:
        cmd += ["--relax-steps", str(job["relax_steps"])] if job["relax_steps"] > 0 else ["--affine"]
    env = dict(os.environ, CRYSTAL_DEM_NO_BUILD="1", OMP_NUM_THREADS="1")
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, stdin=subprocess.DEVNULL)
    if p.returncode != 0:
        raise RuntimeError(f"point failed: {' '.join(cmd)}\n{p.stdout[-2000:]}\n{p.stderr[-2000:]}")
    os.replace(out + ".tmp", out)  # atomic: a half-written point is never taken as done
    return json.load(open(out))


def run_tensile_cached(opts, out, extra=()):
    """One `scripts/yade -j1 scripts/tensile.py OPTS --out OUT` run of a calibration or study
    script, skipped when OUT exists (so a study resumes); exits with the run's output tail when
    it fails. Returns the run's JSON."""
    if not os.path.exists(out):
        cmd = [os.path.join(ROOT, "scripts", "yade"), "-j1", os.path.join(ROOT, "scripts", "tensile.py")] + list(opts) + [
            "--out", out] + list(extra)
        print("running", " ".join(opts), flush=True)
        t0 = time.time()
        p = subprocess.run(cmd, capture_output=True, text=True, stdin=subprocess.DEVNULL)
        if p.returncode != 0 or not os.path.exists(out):
            raise SystemExit(f"run failed:\n{p.stdout[-3000:]}\n{p.stderr[-3000:]}")
        print(f"  {time.time() - t0:.0f} s wall", flush=True)
    return json.load(open(out))


def key(d):
    return hashlib.sha1(json.dumps(d, sort_keys=True).encode()).hexdigest()[:12]


def execute(jobs, workers, dask_address=None):
    todo = [j for j in jobs if not os.path.exists(j["out"])]
    print(f"{len(jobs)} points, {len(jobs) - len(todo)} already done, {len(todo)} to run", flush=True)
    client = None
    if dask_address:
        from dask.distributed import Client  # optional dependency (Debian: python3-distributed)
        client = Client(dask_address)
        ex = client.get_executor()  # a concurrent.futures.Executor backed by the cluster
    else:
        ex = cf.ProcessPoolExecutor(max_workers=workers)
    t0 = time.time()
    results = {}
    with ex:
        futs = {ex.submit(run_point, j): j for j in jobs}
        for k, f in enumerate(cf.as_completed(futs), 1):
            j = futs[f]
            results[j["out"]] = f.result()
            print(f"[{k}/{len(jobs)}] {os.path.basename(j['out'])} done ({time.time() - t0:.0f} s)", flush=True)
    if client is not None:
        client.close()
    return [results[j["out"]] for j in jobs]
