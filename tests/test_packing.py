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
