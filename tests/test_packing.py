"""Random packings (python/crystal_dem/packing.py): a seed gives the same packing bit for bit
whatever BLAS kernels or SIMD paths the machine uses, and the packing is the jammed,
force-balanced, isotropic state the RVE assumes. Python only (no engine)."""
import hashlib
import json
import os
import subprocess
import sys

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "python"))

from crystal_dem import packing  # noqa: E402

N = 300
# sha1 of the positions (float64 bytes) of random_packing(300, seed=1), measured on
# 2026-12-14 (numpy 1.24.2, scipy 1.10.1, Debian bookworm) and bit-identical under every
# BLAS/SIMD setting of test_same_bits_whatever_blas_and_simd. A different value means the
# seed no longer reproduces the published figures: see docs/validation.md, "Reproducibility".
PINNED_POS_SHA1 = "c1b1f9439840a32d83a3a70f48aa7982d4db5fb6"

_CHILD = """
import hashlib, json, sys, tempfile
sys.path.insert(0, {python!r})
from crystal_dem import packing
packing.CACHE = tempfile.mkdtemp(prefix="crystal-dem-packing-test-")
pos, radii, box = packing.random_packing({n}, seed=1)
print(json.dumps(dict(pos=hashlib.sha1(pos.tobytes()).hexdigest(), radii=hashlib.sha1(radii.tobytes()).hexdigest(), box=box)))
"""


def _child(env_extra):
    env = dict(os.environ, **env_extra)
    env.pop("PYTHONPATH", None)
    code = _CHILD.format(python=os.path.join(ROOT, "python"), n=N)
    p = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, (env_extra, p.stderr[-2000:])
    return json.loads(p.stdout.strip().splitlines()[-1])


def _variants():
    """Settings that change which floating-point kernels a process uses."""
    v = {"default": {},
         "openblas Haswell (AVX2) kernels": {"OPENBLAS_CORETYPE": "Haswell"},
         "openblas Prescott (SSE3) kernels": {"OPENBLAS_CORETYPE": "Prescott"},
         "2 BLAS/OpenMP threads": {"OPENBLAS_NUM_THREADS": "2", "OMP_NUM_THREADS": "2"}}
    ref = "/usr/lib/x86_64-linux-gnu/blas"
    if os.path.exists(os.path.join(ref, "libblas.so.3")):  # Debian's reference BLAS
        v["reference BLAS"] = {"LD_LIBRARY_PATH": ref + ":/usr/lib/x86_64-linux-gnu/lapack"}
    try:
        from numpy.core._multiarray_umath import __cpu_features__ as feats
    except ImportError:  # numpy >= 2
        from numpy._core._multiarray_umath import __cpu_features__ as feats
    simd = [f for f in ("AVX512_SKX", "AVX512_CLX", "AVX512_CNL", "AVX512_ICL", "AVX512F", "AVX512CD",
                        "AVX2", "FMA3", "F16C", "AVX") if feats.get(f)]
    if simd:
        v["numpy without " + "/".join(simd)] = {"NPY_DISABLE_CPU_FEATURES": " ".join(simd)}
    return v


def test_same_bits_whatever_blas_and_simd():
    """On the scipy L-BFGS-B generator these settings gave different packings (positions
    apart by up to a radius); each must now give the same bits."""
    results = {name: _child(env) for name, env in _variants().items()}
    assert len(results) >= 4
    ref = results["default"]
    differ = {k: r for k, r in results.items() if r != ref}
    assert not differ, (ref, differ)


def test_seed_reproduces_the_pinned_packing(tmp_path, monkeypatch):
    monkeypatch.setattr(packing, "CACHE", str(tmp_path))
    pos, radii, box = packing.random_packing(N, seed=1)
    assert hashlib.sha1(pos.tobytes()).hexdigest() == PINNED_POS_SHA1
    # the cache returns the same bits
    pos2, radii2, box2 = packing.random_packing(N, seed=1)
    assert np.array_equal(pos, pos2) and np.array_equal(radii, radii2) and box == box2
    # another seed is another packing
    pos3, _, _ = packing.random_packing(N, seed=2)
    assert not np.array_equal(pos, pos3)


def test_packing_is_jammed_force_balanced_and_isotropic(tmp_path, monkeypatch):
    monkeypatch.setattr(packing, "CACHE", str(tmp_path))
    info = {}
    radius = 1e-3
    pos, radii, box = packing.random_packing(N, seed=1, radius=radius, info=info)
    # radii 1 mm +- 10 %, solid fraction 0.655
    assert radii.min() >= 0.9 * radius and radii.max() <= 1.1 * radius
    phi = np.sum(4 / 3 * np.pi * radii ** 3) / box ** 3
    assert abs(phi - 0.655) < 1e-9, phi
    assert np.all((pos >= 0) & (pos < box))
    # force balance: largest residual overlap force (gradient of 1/2 sum overlap^2, in radii)
    E, g = packing._energy_grad((pos / radius).ravel(), radii / radius, box / radius, radii.max() / radius)
    assert np.abs(g).max() < 1e-5, np.abs(g).max()
    # jammed above random close packing: overlaps everywhere, small ones (mean ~1 % of r)
    pairs, d = packing.neighbour_pairs(pos, radii, box, gap=0.0)
    z_contact = 2 * len(pairs) / N
    assert 6.0 < z_contact < 8.0, z_contact  # isostatic is 6; measured 7.0
    dist = np.linalg.norm(d, axis=1)
    ov = (radii[pairs[:, 0]] + radii[pairs[:, 1]] - dist) / radius
    assert 0.003 < ov.mean() < 0.03 and ov.max() < 0.1, (ov.mean(), ov.max())
    # bonded coordination as used by the RVE (gap 0.05): measured 8.2-8.3
    bp, bd = packing.neighbour_pairs(pos, radii, box, gap=0.05)
    assert 7.8 < 2 * len(bp) / N < 8.8
    # isotropic fabric: sum n n^T / N close to I/3 (statistical std ~0.009 for 1231 bonds)
    n = bd / np.linalg.norm(bd, axis=1)[:, None]
    F = n.T @ n / len(n)
    assert np.abs(F - np.eye(3) / 3).max() < 0.04, F


def test_rejects_fewer_than_two_spheres():
    with pytest.raises(ValueError, match="at least 2"):
        packing.random_packing(1, seed=1)


# ---- fast_packing: FIRE over a Verlet list, cost growing as N (issue 11, item 5) ----

NF = 2000


@pytest.fixture(scope="module")
def fast():
    info = {}
    pos, radii, box = packing.fast_packing(NF, seed=1, info=info, cache=False)
    return pos, radii, box, info


def test_fast_packing_density_overlaps_and_force_balance(fast):
    pos, radii, box, info = fast
    radius = 1e-3
    assert radii.min() >= 0.9 * radius and radii.max() <= 1.1 * radius
    phi = np.sum(4 / 3 * np.pi * radii ** 3) / box ** 3
    assert abs(phi - 0.655) < 1e-9, phi
    assert np.all((pos >= 0) & (pos < box))
    # residual force from random_packing's own energy gradient (an independent implementation
    # of the same energy, k-d tree instead of the Verlet list): its rms is the stopping rule
    _, gr = packing._energy_grad((pos / radius).ravel(), radii / radius, box / radius, radii.max() / radius)
    frms = np.sqrt(np.mean(np.sum(gr.reshape(-1, 3) ** 2, axis=1)))
    assert frms < 5e-4 * (1 + 1e-6), frms  # ftol; measured 4.9e-4 (the last iteration stops just below)
    # no overlap beyond a tolerance: measured mean 1.2e-2, max 5.3e-2..5.9e-2 radius (N 800..1e5)
    pairs, d = packing.neighbour_pairs(pos, radii, box, gap=0.0)
    ov = (radii[pairs[:, 0]] + radii[pairs[:, 1]] - np.linalg.norm(d, axis=1)) / radius
    assert 0.008 < ov.mean() < 0.017 and ov.max() < 0.08, (ov.mean(), ov.max())
    assert 6.0 < 2 * len(pairs) / NF < 8.0  # jammed: contact coordination above isostatic 6; measured 6.9


def test_fast_packing_bond_network_like_random_packing(fast):
    # the bonded coordination (gap 0.05) and fabric random_packing gives the RVE: 8.2-8.3
    # there; measured 8.23-8.27 here (N 800..1e5)
    pos, radii, box, _ = fast
    bp, bd = packing.neighbour_pairs(pos, radii, box, gap=0.05)
    z = 2 * len(bp) / NF
    assert 8.0 < z < 8.5, z
    n = bd / np.linalg.norm(bd, axis=1)[:, None]
    F = n.T @ n / len(n)
    assert np.abs(F - np.eye(3) / 3).max() < 0.03, F  # statistical std ~0.006 for 8000 bonds


@pytest.fixture(scope="module")
def fast_small():
    info = {}
    pos, radii, box = packing.fast_packing(500, seed=1, info=info, cache=False)
    return pos, radii, box, info


def test_fast_packing_same_seed_same_bits(fast_small, tmp_path, monkeypatch):
    pos, radii, box, _ = fast_small
    p2, r2, b2 = packing.fast_packing(500, seed=1, cache=False)
    assert np.array_equal(pos, p2) and np.array_equal(radii, r2) and box == b2
    monkeypatch.setattr(packing, "CACHE", str(tmp_path))
    p3, _, _ = packing.fast_packing(500, seed=2)
    assert not np.array_equal(pos, p3)
    p4, _, _ = packing.fast_packing(500, seed=2)  # from the cache
    assert np.array_equal(p3, p4)


def test_fast_packing_iterations_do_not_grow_with_n(fast, fast_small):
    # the cost is (iterations) x O(N): linear in N when the iteration count is not. Measured
    # 998 (N 500), 794 (2000), 809 (800), 830 (1e4), 840 (1e5), 792 (15,625); a count, not a
    # timing, so the load of the machine cannot move it. Timings: docs/scaling.md
    info, small = fast[3], fast_small[3]
    assert 0.7 < info["iterations"] / small["iterations"] < 1.4, (info["iterations"], small["iterations"])
    assert info["rebuilds"] < 0.2 * info["iterations"]


def test_fast_packing_rejects_bad_input():
    with pytest.raises(ValueError, match="at least 2"):
        packing.fast_packing(1)
    with pytest.raises(ValueError, match="at least ~50"):
        packing.fast_packing(10, cache=False)
    with pytest.raises(ValueError, match="fraction"):
        packing.fast_packing(100, fraction=0.8, cache=False)
    with pytest.raises(ValueError, match="fuzz"):
        packing.fast_packing(100, fuzz=1.5, cache=False)
