"""Reference data from shared/data/reference.toml (elastic targets, tensile, creep).

The file lives outside the repository (../shared relative to the checkout, as laid out for
developers and CI). CRYSTAL_DEM_REFERENCE overrides its path.
"""
import os

try:  # Python >= 3.11
    import tomllib as _toml
except ImportError:  # pragma: no cover
    import tomli as _toml

_HERE = os.path.dirname(os.path.abspath(__file__))
REPO_ROOT = os.path.dirname(os.path.dirname(_HERE))


def reference_path():
    p = os.environ.get("CRYSTAL_DEM_REFERENCE")
    if p:
        return p
    return os.path.join(os.path.dirname(REPO_ROOT), "shared", "data", "reference.toml")


def load():
    path = reference_path()
    if not os.path.exists(path):
        raise FileNotFoundError(f"reference data not found at {path} (set CRYSTAL_DEM_REFERENCE)")
    with open(path, "rb") as f:
        return _toml.load(f)


def elastic_target(name="ni_600C"):
    """(C11, C12, C44) in GPa for a named [elastic.*] entry; raises KeyError with choices."""
    el = load()["elastic"]
    if name not in el:
        raise KeyError(f"unknown material '{name}'; choose one of: {', '.join(sorted(el))}")
    e = el[name]
    if isinstance(e["C11"], list):  # temperature fit c0 + c1 (T - Tref) + c2 (T - Tref)^2, Pa
        raise KeyError(f"'{name}' is a temperature fit; evaluate it with elastic_fit()")
    return float(e["C11"]), float(e["C12"]), float(e["C44"])
