"""Reference data (data/reference.toml): the FCC slip systems and Schmid factors are
consistent, and the data is read from the repository itself, with nothing beside it."""
import itertools
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "python"))

from crystal_dem import reference  # noqa: E402

# Paths that would mean the repository depends on files outside it (spelled in pieces so
# this file does not match itself).
OUTSIDE = ["../" + "shared", "shared/" + "data", "shared/" + "docs", "physics" + ".md"]


def test_default_path_is_inside_the_repository(monkeypatch):
    monkeypatch.delenv("CRYSTAL_DEM_REFERENCE", raising=False)
    p = os.path.realpath(reference.reference_path())
    assert p == os.path.realpath(os.path.join(ROOT, "data", "reference.toml"))
    assert os.path.exists(p)


def test_override_is_honoured(monkeypatch, tmp_path):
    f = tmp_path / "ref.toml"
    f.write_text('[elastic.x]\nC11 = 1.0\nC12 = 2.0\nC44 = 3.0\nsource = "test"\n')
    monkeypatch.setenv("CRYSTAL_DEM_REFERENCE", str(f))
    assert reference.elastic_target("x") == (1.0, 2.0, 3.0)
    monkeypatch.setenv("CRYSTAL_DEM_REFERENCE", str(tmp_path / "missing.toml"))
    with pytest.raises(FileNotFoundError, match="missing.toml"):
        reference.load()


def test_every_entry_names_its_source(monkeypatch):
    monkeypatch.delenv("CRYSTAL_DEM_REFERENCE", raising=False)
    data = reference.load()
    entries = [(g, k) for g in data for k in data[g]]
    assert len(entries) >= 16
    missing = [f"{g}.{k}" for g, k in entries if not str(data[g][k].get("source", "")).strip()]
    assert not missing, missing
    assert reference.elastic_target("ni_600C") == (221.0, 145.0, 102.0)


def _fcc_systems_from_crystallography():
    """The 12 {111}<110> systems built from scratch: each of the 4 {111} planes (up to sign)
    with the 3 <110> directions (up to sign) lying in it."""
    planes = [n for n in itertools.product((1, -1), repeat=3) if n[0] == 1]  # 4 planes up to sign
    dirs = set()
    for p in itertools.permutations((1, 1, 0)):
        for s in itertools.product((1, -1), repeat=3):
            d = tuple(a * b for a, b in zip(p, s))
            dirs.add(max(d, tuple(-x for x in d)))  # one representative of +-d
    out = set()
    for n in planes:
        for d in dirs:
            if np.dot(n, d) == 0:
                out.add((n, d))
    return out


def _canonical(n, d):
    n, d = tuple(int(x) for x in n), tuple(int(x) for x in d)
    n = max(n, tuple(-x for x in n))
    d = max(d, tuple(-x for x in d))
    return n, d


def test_fcc_slip_systems(monkeypatch):
    monkeypatch.delenv("CRYSTAL_DEM_REFERENCE", raising=False)
    systems = reference.slip_systems("fcc")
    assert len(systems) == 12
    for n, d in systems:
        n, d = np.array(n, float), np.array(d, float)
        assert sorted(np.abs(n)) == [1, 1, 1], n           # a {111} plane
        assert sorted(np.abs(d)) == [0, 1, 1], d           # a <110> direction
        assert abs(np.dot(n, d)) < 1e-12, (n, d)           # the direction lies in the plane
    canon = [_canonical(n, d) for n, d in systems]
    assert len(set(canon)) == 12, "duplicate slip systems (equal up to sign)"
    assert set(canon) == _fcc_systems_from_crystallography()


def _max_schmid(axis, systems):
    a = np.asarray(axis, float)
    a /= np.linalg.norm(a)
    best = 0.0
    for n, d in systems:
        n = np.asarray(n, float) / np.linalg.norm(n)
        d = np.asarray(d, float) / np.linalg.norm(d)
        best = max(best, abs(a @ n) * abs(a @ d))
    return best


def test_schmid_factors_follow_from_the_slip_systems(monkeypatch):
    monkeypatch.delenv("CRYSTAL_DEM_REFERENCE", raising=False)
    stored = reference.schmid_factors()
    systems = reference.slip_systems("fcc")
    assert set(stored) == {"001", "011", "111", "123"}
    for key, value in stored.items():
        axis = [int(c) for c in key]
        assert abs(_max_schmid(axis, systems) - value) < 1e-4, (key, _max_schmid(axis, systems), value)
    # closed forms for the symmetric axes: 1/sqrt(6) for <001> and <011>, 2/(3 sqrt(6)) for <111>
    assert abs(stored["001"] - 1 / np.sqrt(6)) < 1e-4
    assert abs(stored["111"] - 2 / (3 * np.sqrt(6))) < 1e-4


def test_elastic_fit_at_its_reference_temperature(monkeypatch):
    monkeypatch.delenv("CRYSTAL_DEM_REFERENCE", raising=False)
    c = reference.elastic_fit("ni_alers_fit", 293.15)
    assert np.allclose(c, (251.0, 150.0, 123.7), rtol=0, atol=1e-9)
    hot = reference.elastic_fit("ni_alers_fit", 593.15)
    assert hot[0] < c[0] and hot[2] < c[2]  # moduli soften with temperature
    with pytest.raises(KeyError):
        reference.elastic_target("ni_alers_fit")


def _tracked_files():
    p = subprocess.run(["git", "-C", ROOT, "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
                       capture_output=True, text=True)
    if p.returncode != 0:
        pytest.skip(f"not a git checkout: {p.stderr.strip()}")
    return [f for f in p.stdout.split("\0") if f and os.path.isfile(os.path.join(ROOT, f))]


def test_no_file_points_outside_the_repository():
    """Nothing in the repository (code, docs, scripts) names a path outside it."""
    me = os.path.relpath(os.path.abspath(__file__), ROOT)
    hits = []
    for f in _tracked_files():
        if f == me or f.endswith((".png", ".pdf", ".npz", ".xz", ".gz")):
            continue
        try:
            text = open(os.path.join(ROOT, f), encoding="utf-8").read()
        except UnicodeDecodeError:
            continue
        for pat in OUTSIDE:
            for lineno, line in enumerate(text.splitlines(), 1):
                if pat in line:
                    hits.append(f"{f}:{lineno}: {line.strip()}")
    assert not hits, "\n".join(hits)


def test_reference_data_in_a_copy_with_nothing_beside_it(tmp_path):
    """The repository's files copied into an empty folder (no ../shared next to it): the
    reference data still loads, from the copy."""
    copy = tmp_path / "crystal-dem"
    for f in _tracked_files():
        dst = copy / f
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(os.path.join(ROOT, f), dst)
    assert not (tmp_path / "shared").exists() and sorted(os.listdir(tmp_path)) == ["crystal-dem"]
    env = {k: v for k, v in os.environ.items() if k not in ("CRYSTAL_DEM_REFERENCE", "PYTHONPATH")}
    env["PYTHONPATH"] = str(copy / "python")
    code = ("import os; from crystal_dem import reference as r; "
            "print(os.path.realpath(r.reference_path())); print(r.elastic_target('ni_600C')); "
            "print(len(r.slip_systems()))")
    p = subprocess.run([sys.executable, "-c", code], cwd=copy, env=env, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    path, target, nsys = p.stdout.split("\n")[:3]
    assert path == os.path.realpath(copy / "data" / "reference.toml")
    assert target == "(221.0, 145.0, 102.0)"
    assert nsys == "12"
