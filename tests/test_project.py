"""The project's metadata: pyproject.toml's dependencies against requirements.txt and the code's imports."""
import ast
import sys
import tomllib
from importlib.metadata import packages_distributions
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("envs", "baselines", "agents", "eval", "train", "tests", "examples")


def _norm(name: str) -> str:
    return name.lower().replace("-", "_").replace(".", "_")


def _pins(lines) -> dict[str, str]:
    out = {}
    for line in lines:
        line = line.split("#")[0].strip()
        if "==" in line:
            name, version = line.split("==")
            out[_norm(name.split("[")[0])] = version.strip()
    return out


def _deps():
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    return meta["dependencies"] + [d for ds in meta.get("optional-dependencies", {}).values() for d in ds]


def test_pyproject_pins_are_requirements_pins():
    req = _pins((ROOT / "requirements.txt").read_text().splitlines())
    deps = _deps()
    assert all("==" in d for d in deps), f"unpinned: {[d for d in deps if '==' not in d]}"
    wrong = {n: (v, req.get(n)) for n, v in _pins(deps).items() if req.get(n) != v}
    assert not wrong, f"pyproject pin vs requirements.txt pin: {wrong}"


def test_every_third_party_import_is_a_declared_dependency():
    imported = set()
    for pkg in PACKAGES:
        for path in (ROOT / pkg).rglob("*.py"):
            for node in ast.walk(ast.parse(path.read_text(), str(path))):
                if isinstance(node, ast.Import):
                    imported |= {a.name.split(".")[0] for a in node.names}
                elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                    imported.add(node.module.split(".")[0])
    third = sorted(m for m in imported if m not in sys.stdlib_module_names and m not in PACKAGES
                   and m != "__future__")
    dists = packages_distributions()
    declared = set(_pins(_deps()))
    missing = {m: dists.get(m) for m in third if not {_norm(d) for d in dists.get(m, [])} & declared}
    assert not missing, f"imported but not in pyproject.toml's dependencies: {missing}"
