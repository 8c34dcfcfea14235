"""The layout of eval/ (docs/layout.md): imports run one way, tools -> report -> stats -> run -> envs/baselines/agents.

Every import in every module of eval/ (function-level ones too) is read with :mod:`ast`, resolved to a module
name, and checked: no import from a higher layer, no circle between modules, no private (``_name``) taken
from another module, nothing imports ``eval/__main__.py``, and the project packages eval/ may use are
envs, baselines and agents (never train).
"""
from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
EVAL = ROOT / "eval"
#: the layers of eval/, lowest first; a module may import its own layer and the layers below it
LAYERS = ("run", "stats", "report", "tools")
PROJECT = ("envs", "baselines", "agents", "train", "eval")
ALLOWED_OUTSIDE = {"envs", "baselines", "agents"}
#: the commands' old names, kept as ``python -m eval.<old>`` (docs/layout.md): each runs one tool, imports none
OLD_COMMANDS = {"paper_figures": "paper_figures", "pendulum_figures": "pendulum_figures",
                "learning_curves": "learning_curves", "cross_engine": "cross_engine", "bench_envs": "bench_envs",
                "bench_executors": "bench_executors", "rollout": "estimate"}


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def modules() -> dict[str, Path]:
    return {module_name(p): p for p in sorted(EVAL.rglob("*.py"))}


def imports(name: str, path: Path) -> list[tuple[str, str | None, int, str]]:
    """``(module imported, name taken from it or None, line, local name)`` for every name an import binds."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, None, node.lineno, a.asname or a.name.split(".")[0]) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module
            if mod == "__future__":
                continue
            for a in node.names:
                sub = f"{mod}.{a.name}"
                # `from . import x` / `from .report import report_md`: the module x itself when it is one
                out.append((sub, None, node.lineno, a.asname or a.name) if sub in MODULES
                           else (mod, a.name, node.lineno, a.asname or a.name))
    return out


def attribute_uses(path: Path, aliases: dict[str, str]) -> list[tuple[str, str, int]]:
    """``(module, attribute, line)`` for every ``alias._private`` where alias names an imported eval module."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    return [(aliases[n.value.id], n.attr, n.lineno) for n in ast.walk(tree)
            if isinstance(n, ast.Attribute) and isinstance(n.value, ast.Name) and n.value.id in aliases
            and n.attr.startswith("_") and not n.attr.startswith("__")]


MODULES = modules()


def layer(mod: str) -> int | None:
    """The index of ``mod``'s layer in :data:`LAYERS`; None for eval/__init__, eval/__main__ and the old names."""
    parts = mod.split(".")
    return LAYERS.index(parts[1]) if len(parts) > 1 and parts[1] in LAYERS else None


def graph() -> dict[str, set[str]]:
    g = {}
    for name, path in MODULES.items():
        g[name] = {m for m, *_ in imports(name, path) if m in MODULES and m != name}
    return g


def test_the_layers_exist_and_hold_the_modules():
    """Every module of eval/ sits in a layer, except the package, the CLI and the commands' old names."""
    loose = sorted(m for m in MODULES if layer(m) is None)
    assert loose == sorted(["eval", "eval.__main__", *(f"eval.{o}" for o in OLD_COMMANDS)])
    for layer_name in LAYERS:
        assert f"eval.{layer_name}" in MODULES, f"eval/{layer_name}/__init__.py is missing"


def test_imports_run_one_way():
    bad = []
    for name, path in MODULES.items():
        for mod, _, line, _ in imports(name, path):
            top = mod.split(".")[0]
            if top not in PROJECT:
                continue
            where = f"{path.relative_to(ROOT)}:{line} imports {mod}"
            if top != "eval":
                if top not in ALLOWED_OUTSIDE:
                    bad.append(where + " (eval/ may import only envs, baselines, agents)")
                continue
            if mod == "eval.__main__":
                bad.append(where + " (nothing imports the CLI)")
                continue
            mine, theirs = layer(name), layer(mod)
            if name == "eval.__main__":
                continue  # the CLI may use every layer
            if mine is None:
                bad.append(where + " (the package and the old command names import nothing of eval/)")
            elif theirs is None or theirs > mine:
                bad.append(where + f" (upward: {LAYERS[mine]} -> {mod})")
    assert not bad, "\n".join(bad)


def test_no_import_circle():
    g = graph()
    state: dict[str, int] = {}
    stack: list[str] = []
    circles = []

    def visit(n):
        state[n] = 1
        stack.append(n)
        for m in sorted(g[n]):
            if state.get(m) == 1:
                circles.append(stack[stack.index(m):] + [m])
            elif m not in state:
                visit(m)
        stack.pop()
        state[n] = 2

    for n in sorted(g):
        if n not in state:
            visit(n)
    assert not circles, "import circles: " + "; ".join(" -> ".join(c) for c in circles)


def test_no_private_name_across_modules():
    bad = []
    for name, path in MODULES.items():
        aliases = {}
        for mod, taken, line, local in imports(name, path):
            if mod.split(".")[0] not in PROJECT:
                continue
            if taken is not None and taken.startswith("_") and not taken.startswith("__"):
                bad.append(f"{path.relative_to(ROOT)}:{line}: from {mod} import {taken}")
            if taken is None and mod in MODULES:
                aliases[local] = mod
        bad += [f"{path.relative_to(ROOT)}:{line}: {mod}.{attr}" for mod, attr, line in attribute_uses(path, aliases)]
    assert not bad, "\n".join(bad)


def test_the_checker_finds_what_it_looks_for(tmp_path):
    """The graph reader resolves relative imports and sees function-level ones (else the tests above pass
    on nothing): eval.run.rollout is imported by eval.run.executors, eval.report.report_md imports
    eval.report.animate inside a function, and eval.tools.estimate reaches eval.run.prepare."""
    g = graph()
    assert "eval.run.rollout" in g["eval.run.executors"]
    assert "eval.report.animate" in g["eval.report.report_md"]
    assert "eval.run.prepare" in g["eval.tools.estimate"]
    assert "eval.stats.metrics" in g["eval.stats.records"]


@pytest.mark.parametrize("old, new", sorted(OLD_COMMANDS.items()))
def test_old_command_names_run_the_moved_tool(old, new):
    """``python -m eval.<old> --help`` prints the moved tool's help (its own prog name), exit 0."""
    r = subprocess.run([sys.executable, "-m", f"eval.{old}", "--help"], cwd=ROOT, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    assert f"python -m eval.tools.{new}" in r.stdout
