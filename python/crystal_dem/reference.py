"""Reference data from data/reference.toml in this repository (elastic targets, tensile,
creep, FCC slip systems). Every entry there names its source.

CRYSTAL_DEM_REFERENCE=<path> reads another file instead (same layout).
"""
import os

try:  # Python >= 3.11
    import tomllib as _toml
except ImportError:  # pragma: no cover
    import tomli as _toml

_HERE = os.path.dirname(os.path.abspath(__file__))
REPO_ROOT = os.path.dirname(os.path.dirname(_HERE))
DEFAULT_PATH = os.path.join(REPO_ROOT, "data", "reference.toml")


def reference_path():
    return os.environ.get("CRYSTAL_DEM_REFERENCE") or DEFAULT_PATH


def load():
    path = reference_path()
    if not os.path.exists(path):
        hint = "CRYSTAL_DEM_REFERENCE is set to it" if os.environ.get("CRYSTAL_DEM_REFERENCE") else \
            "it is part of the repository: is the checkout complete?"
        raise FileNotFoundError(f"reference data not found at {path} ({hint})")
    with open(path, "rb") as f:
        return _toml.load(f)


def elastic_target(name="ni_600C"):
    """(C11, C12, C44) in GPa for a named [elastic.*] entry; raises KeyError with choices."""
    el = load()["elastic"]
    if name not in el:
        raise KeyError(f"unknown material '{name}'; choose one of: {', '.join(sorted(el))}")
    e = el[name]
    if isinstance(e["C11"], list):  # temperature fit c0 + c1 (T - Tref) + c2 (T - Tref)^2, Pa
        raise KeyError(f"'{name}' is a temperature fit; evaluate it with elastic_fit('{name}', T)")
    return float(e["C11"]), float(e["C12"]), float(e["C44"])


def elastic_fit(name, T):
    """(C11, C12, C44) in GPa at temperature T (K) from a fitted [elastic.*] entry
    (C = c0 + c1 (T - Tref) + c2 (T - Tref)^2, coefficients in Pa)."""
    e = load()["elastic"][name]
    if not isinstance(e["C11"], list):
        raise KeyError(f"'{name}' is not a temperature fit; use elastic_target('{name}')")
    dT = T - e["Tref"]
    return tuple((c[0] + c[1] * dT + c[2] * dT * dT) / 1e9 for c in (e["C11"], e["C12"], e["C44"]))


def slip_systems(name="fcc"):
    """[slip.<name>] systems as a list of (plane normal, slip direction), integer triples as
    stored (unnormalised)."""
    return [(tuple(n), tuple(d)) for n, d in load()["slip"][name]["systems"]]


def schmid_factors():
    """{'001': m, '011': m, ...}: stored largest Schmid factors per loading axis."""
    sf = load()["slip"]["schmid_factors"]
    return {k[len("axis_"):]: float(v) for k, v in sf.items() if k.startswith("axis_")}
