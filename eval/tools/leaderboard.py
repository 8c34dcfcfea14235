"""``python -m eval.tools.leaderboard RESULTS``: the robustness leaderboard, written where readers meet it.

Usage::

    python -m eval.tools.leaderboard RESULTS [--docs docs/leaderboard.md] [--readme README.md]
                                     [--save-inputs FILE]
    python -m eval.tools.leaderboard RESULTS MORE_RESULTS ... --save-inputs FILE [--replace]
    python -m eval.tools.leaderboard --check [--readme README.md]

``RESULTS`` is a ``python -m eval --suite robustness`` (or ``robustness-fresh``) output folder (its
``results.json``) or a results file.  Writes the tables of :mod:`eval.report.leaderboard` to ``--docs``
(default ``docs/leaderboard.md``; another suite's ``docs/leaderboard-SUITE.md``) and between the README's
markers ``<!-- leaderboard:begin results=PATH -->`` / ``<!-- leaderboard:end -->`` of the results' suite
(the begin marker names the results file, relative to the repository root; the README holds one block per
suite, and a new suite's block starts as the two markers with nothing between them).  ``--save-inputs FILE``
first writes the part of the results the leaderboard reads (small enough to commit) and names that
file in the README instead.  ``--check`` rebuilds the README's tables from the results the block
names, every block in turn, and exits 1 at the first number that differs (``make leaderboard-check``).
``--replace``: in a merge, a controller that a later results file holds too is taken from it, the earlier
file's records of it dropped (a group re-scored with more training seeds).

Exit status: 0 written / matching; 1 a mismatch (``--check``); 2 bad input.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ..report.files import write_text
from ..report.leaderboard import (LeaderboardError, blocks, check_block, inputs, markdown, provenance,
                                  readme_block, replace_block, tables)
from ..report.merge import merge

__all__ = ["ROOT", "load", "main"]

ROOT = Path(__file__).resolve().parents[2]


def load(path) -> dict:
    """A results doc from a run folder or a results file (relative paths: from the cwd, else the repository root)."""
    p = Path(path)
    if not p.exists() and not p.is_absolute() and (ROOT / p).exists():
        p = ROOT / p
    if p.is_dir():
        p = p / "results.json"
    if not p.is_file():
        raise LeaderboardError(f"{path}: no results.json there (a python -m eval --out folder or its results.json)")
    try:
        return json.loads(p.read_text())
    except json.JSONDecodeError as e:
        raise LeaderboardError(f"{p}: not JSON ({e})") from None


def _rel(p: Path) -> str:
    p = p.resolve()
    try:
        return str(p.relative_to(ROOT))
    except ValueError:
        return str(p)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m eval.tools.leaderboard", description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("results", nargs="*", help="robustness run folder or results.json; several: merged "
                                               "(eval.report.merge; needs --save-inputs)")
    ap.add_argument("--docs", default=None, help="the full page (default docs/leaderboard.md for the robustness "
                                                 "suite, docs/leaderboard-SUITE.md for another)")
    ap.add_argument("--readme", default=str(ROOT / "README.md"), help="the README holding the markers")
    ap.add_argument("--save-inputs", default=None, metavar="FILE", help="write the leaderboard's inputs there first")
    ap.add_argument("--check", action="store_true", help="check the README's numbers against the results it names")
    ap.add_argument("--replace", action="store_true", help="in a merge, a controller of a later results file "
                    "replaces the same controller of an earlier one (a group re-scored with more training seeds)")
    a = ap.parse_args(argv)
    readme = Path(a.readme)
    try:
        if a.check:
            if not readme.is_file():
                raise LeaderboardError(f"{readme}: no such file")
            text = readme.read_text()
            found = blocks(text)
            if not found:
                raise LeaderboardError(f"{readme}: no leaderboard block")
            for b in found:      # every block, each against the results it names
                path, bad = check_block(text, load, start=b["start"])
                if bad:
                    print(f"leaderboard --check: {readme}: {bad}", file=sys.stderr)
                    return 1
                print(f"leaderboard --check: every number of {readme}'s leaderboard of suite `{b['suite']}` "
                      f"matches {path}")
            return 0
        if not a.results:
            ap.error("RESULTS is required (or --check)")
        if len(a.results) > 1:
            if not a.save_inputs:
                raise LeaderboardError("merging several results needs --save-inputs FILE: the README's block names "
                                       "the one file it was made from")
            doc = merge([(r, load(r)) for r in a.results], replace=a.replace)  # every input read first
        else:
            if a.replace:
                raise LeaderboardError("--replace takes effect in a merge: give the earlier results first, then "
                                       "the run whose controllers replace theirs")
            doc = load(a.results[0])
        src = Path(a.results[0])
        src = src / "results.json" if src.is_dir() else src
        if a.save_inputs:
            doc = inputs(doc)
            src = Path(a.save_inputs)
        suite = doc.get("suite")
        if readme.is_file():     # the README has a block for this suite (or a placeholder), before any work
            replace_block(readme.read_text(), "", suite)
        tabs = tables(doc)
        cmd = "make leaderboard RESULTS=" + _rel(src)
        docs = Path(a.docs) if a.docs else ROOT / "docs" / ("leaderboard.md" if suite == "robustness"
                                                            else f"leaderboard-{suite}.md")
        title = "# Robustness leaderboard" + ("" if suite == "robustness" else f": the `{suite}` suite")
        page = [title, "",
                f"Generated by `{cmd}` (`python -m eval.tools.leaderboard`) from `{_rel(src)}`: suite "
                f"`{doc.get('suite')}`, {provenance(doc)}. Never edited by "
                "hand; `make leaderboard-check` verifies the README's copy.", "", markdown(tabs, heading="##")]
        if readme.is_file():
            new_readme = replace_block(readme.read_text(), readme_block(doc, _rel(src), cmd), suite)
        if a.save_inputs:
            write_text(src, json.dumps(doc, separators=(",", ":"), sort_keys=True) + "\n")  # compact: committed
        write_text(docs, "\n".join(page))
        if readme.is_file():
            write_text(readme, new_readme)
        print(f"wrote {_rel(docs)}" + (f" and the leaderboard block of {readme}" if readme.is_file() else ""))
        return 0
    except LeaderboardError as e:
        print(f"python -m eval.tools.leaderboard: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
