"""The layout of eval/ (docs/layout.md): imports run one way, tools -> report -> stats -> run -> envs/baselines/agents.

Every import in every module of eval/ (function-level ones too) is read with :mod:`ast` and resolved to a module
name, then checked: every eval module it names exists, no import from a higher layer, no circle between modules,
no private (``_name``) taken from another module, nothing imports ``eval/__main__.py``, and the project packages
eval/ may use are envs, baselines and agents (never train).  The checker is tried on a small tree with one of
each fault, so that the checks on the real tree cannot pass on nothing.
"""
from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
#: the layers of eval/, lowest first; a module may import its own layer and the layers below it
LAYERS = ("run", "stats", "report", "tools")
PROJECT = ("envs", "baselines", "agents", "train", "eval")
ALLOWED_OUTSIDE = {"envs", "baselines", "agents"}
#: the commands' old names, kept as ``python -m eval.<old>`` (docs/layout.md): each runs one tool, imports none
OLD_COMMANDS = {"paper_figures": "paper_figures", "pendulum_figures": "pendulum_figures",
                "learning_curves": "learning_curves", "cross_engine": "cross_engine", "bench_envs": "bench_envs",
                "bench_executors": "bench_executors", "rollout": "estimate"}


def is_private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


class Tree:
    """The modules of the ``eval`` package under ``root`` and their imports."""

    def __init__(self, root: Path):
        self.root = root
        self.modules = {self.module_name(p): p for p in sorted((root / "eval").rglob("*.py"))}
        self.imports = {name: self.read_imports(name, path) for name, path in self.modules.items()}

    def module_name(self, path: Path) -> str:
        parts = list(path.relative_to(self.root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        return ".".join(parts)

    def read_imports(self, name: str, path: Path) -> list[tuple[str, str | None, int, str]]:
        """``(module, name taken from it or None, line, local name)`` for every name an import binds."""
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
                    sub = f"{mod}.{a.name}"  # `from . import x`: the module x itself when it is one
                    out.append((sub, None, node.lineno, a.asname or a.name) if sub in self.modules
                               else (mod, a.name, node.lineno, a.asname or a.name))
        return out

    @staticmethod
    def layer(mod: str) -> int | None:
        """The index of ``mod``'s layer in :data:`LAYERS`; None for eval/__init__, __main__ and the old names."""
        parts = mod.split(".")
        return LAYERS.index(parts[1]) if len(parts) > 1 and parts[1] in LAYERS else None

    def where(self, name: str, line: int) -> str:
        return f"{self.modules[name].relative_to(self.root)}:{line}"

    def direction_faults(self) -> list[str]:
        bad = []
        for name, imps in self.imports.items():
            for mod, _, line, _ in imps:
                top = mod.split(".")[0]
                if top not in PROJECT:
                    continue
                where = f"{self.where(name, line)} imports {mod}"
                if top != "eval":
                    if top not in ALLOWED_OUTSIDE:
                        bad.append(where + " (eval/ may import only envs, baselines, agents)")
                    continue
                if mod not in self.modules:
                    bad.append(where + " (no such module in eval/)")
                elif mod == "eval.__main__":
                    bad.append(where + " (nothing imports the CLI)")
                elif name == "eval.__main__":
                    continue  # the CLI may use every layer
                elif self.layer(name) is None:
                    bad.append(where + " (the package and the old command names import nothing of eval/)")
                elif self.layer(mod) is None or self.layer(mod) > self.layer(name):
                    bad.append(where + f" (upward: {LAYERS[self.layer(name)]} -> {mod})")
        return bad

    def graph(self) -> dict[str, set[str]]:
        return {name: {m for m, *_ in imps if m in self.modules and m != name} for name, imps in self.imports.items()}

    def circles(self) -> list[list[str]]:
        g, state, stack, found = self.graph(), {}, [], []

        def visit(n):
            state[n] = 1
            stack.append(n)
            for m in sorted(g[n]):
                if state.get(m) == 1:
                    found.append(stack[stack.index(m):] + [m])
                elif m not in state:
                    visit(m)
            stack.pop()
            state[n] = 2

        for n in sorted(g):
            if n not in state:
                visit(n)
        return found

    def private_faults(self) -> list[str]:
        bad = []
        for name, imps in self.imports.items():
            aliases = {}
            for mod, taken, line, local in imps:
                if mod.split(".")[0] not in PROJECT:
                    continue
                if taken is not None and is_private(taken):
                    bad.append(f"{self.where(name, line)}: from {mod} import {taken}")
                if taken is None and mod in self.modules:
                    aliases[local] = mod
            tree = ast.parse(self.modules[name].read_text(encoding="utf-8"))
            bad += [f"{self.where(name, n.lineno)}: {aliases[n.value.id]}.{n.attr}" for n in ast.walk(tree)
                    if isinstance(n, ast.Attribute) and isinstance(n.value, ast.Name) and n.value.id in aliases
                    and is_private(n.attr)]
        return bad


REAL = Tree(ROOT)


def test_the_layers_exist_and_hold_the_modules():
    """Every module of eval/ sits in a layer, except the package, the CLI and the commands' old names."""
    loose = sorted(m for m in REAL.modules if REAL.layer(m) is None)
    assert loose == sorted(["eval", "eval.__main__", *(f"eval.{o}" for o in OLD_COMMANDS)])
    for layer_name in LAYERS:
        assert f"eval.{layer_name}" in REAL.modules, f"eval/{layer_name}/__init__.py is missing"


def test_imports_run_one_way():
    bad = REAL.direction_faults()
    assert not bad, "\n".join(bad)


def test_no_import_circle():
    found = REAL.circles()
    assert not found, "import circles: " + "; ".join(" -> ".join(c) for c in found)


def test_no_private_name_across_modules():
    bad = REAL.private_faults()
    assert not bad, "\n".join(bad)


def test_the_real_graph_is_read():
    """Relative and function-level imports are seen (eval.report.report_md imports eval.report.animate inside a
    function; eval.stats.records reaches eval.run.suites by ``from ..run import suites``)."""
    g = REAL.graph()
    assert "eval.run.rollout" in g["eval.run.executors"]
    assert "eval.report.animate" in g["eval.report.report_md"]
    assert "eval.run.suites" in g["eval.stats.records"]
    assert "eval.run.prepare" in g["eval.tools.estimate"]


def test_the_checker_finds_each_fault(tmp_path):
    """A small eval/ tree with one fault of each kind: every check reports exactly its own."""
    files = {
        "eval/__init__.py": "",
        "eval/__main__.py": "from .run import a\n",
        "eval/run/__init__.py": "",
        "eval/run/a.py": "def f():\n    from ..stats import b  # upward, inside a function\n",
        "eval/run/c.py": "from . import d\n_hidden = 1\n",
        "eval/run/d.py": "from . import c\nimport train\n",                       # circle c <-> d; train
        "eval/stats/__init__.py": "",
        "eval/stats/b.py": "from ..run import c\nx = c._hidden\nfrom ..run.c import _hidden\n",
        "eval/report/__init__.py": "", "eval/tools/__init__.py": "",
        "eval/tools/t.py": "from .. import __main__\nfrom ..report.nowhere import x\n",
    }
    for rel, text in files.items():
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text(text)
    tree = Tree(tmp_path)
    direction = tree.direction_faults()
    assert sorted(direction) == sorted([
        "eval/run/a.py:2 imports eval.stats.b (upward: run -> eval.stats.b)",
        "eval/run/d.py:2 imports train (eval/ may import only envs, baselines, agents)",
        "eval/tools/t.py:1 imports eval.__main__ (nothing imports the CLI)",
        "eval/tools/t.py:2 imports eval.report.nowhere (no such module in eval/)",
    ]), direction
    assert tree.circles() == [["eval.run.c", "eval.run.d", "eval.run.c"]]
    assert sorted(tree.private_faults()) == ["eval/stats/b.py:2: eval.run.c._hidden",
                                             "eval/stats/b.py:3: from eval.run.c import _hidden"]


@pytest.mark.parametrize("old, new", sorted(OLD_COMMANDS.items()))
def test_old_command_names_run_the_moved_tool(old, new):
    """``python -m eval.<old> --help`` prints the moved tool's help (its own prog name), exit 0."""
    r = subprocess.run([sys.executable, "-m", f"eval.{old}", "--help"], cwd=ROOT, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    assert f"python -m eval.tools.{new}" in r.stdout
