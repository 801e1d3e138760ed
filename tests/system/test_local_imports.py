"""Every import inside a function says why it is not at the top of its module (issue 27).

Imports belong at module level; a function-local one is kept only for an optional dependency
or for start-up time, and says which in a comment on its own line(s) or on the line right
above it: a comment containing "optional", "start-up" or "here:" (e.g. `# optional
dependency (the sumo extra)`, `# start-up: loads scipy`, `# here: start-up of every
command`). One comment above a run of imports (each on the line right after the one before,
as isort groups them) speaks for the run. This test walks sim/ with ast (imports nested in
if/try blocks inside a function count too) and lists every import that has none.

Run as a script to print the list: `python tests/system/test_local_imports.py`.
"""
from __future__ import annotations

import ast
import io
import os
import subprocess
import sys
import tokenize
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
REASONS = ("optional", "start-up", "here:")
FUNCTIONS = (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)


def _comments(source: str) -> dict[int, str]:
    """Line number -> the comment on that line (tokenize: a '#' inside a string is no comment)."""
    out: dict[int, str] = {}
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.COMMENT:
            out[tok.start[0]] = tok.string
    return out


Import = ast.Import | ast.ImportFrom


def _local_imports(tree: ast.AST) -> list[tuple[Import, Import | None]]:
    """Every import statement with a function among its ancestors, each with the import
    statement right before it in the same block when that one ends on the line above."""
    found: list[tuple[Import, Import | None]] = []

    def walk(node: ast.AST, in_function: bool) -> None:
        for field in ("body", "orelse", "finalbody"):
            block = getattr(node, field, None)
            prev = None
            for stmt in block if isinstance(block, list) else ():
                if in_function and isinstance(stmt, Import):
                    run = prev if isinstance(prev, Import) and \
                        prev.end_lineno == stmt.lineno - 1 else None
                    found.append((stmt, run))
                prev = stmt
        for child in ast.iter_child_nodes(node):
            walk(child, in_function or isinstance(child, FUNCTIONS))

    walk(tree, False)
    return sorted(found, key=lambda pair: pair[0].lineno)   # a run's head before the rest


def unexplained(root: Path = REPO / "sim") -> list[str]:
    """`path:line: import ...` for every function-local import under `root` with no reason."""
    out = []
    for path in sorted(root.rglob("*.py")):
        source = path.read_text(encoding="utf-8")
        comments = _comments(source)
        lines = source.splitlines()
        explained: set[ast.AST] = set()
        for node, run in _local_imports(ast.parse(source, str(path))):
            end = node.end_lineno or node.lineno
            near = (comments.get(n, "") for n in range(node.lineno - 1, end + 1))
            if run in explained or any(reason in text for text in near for reason in REASONS):
                explained.add(node)
            else:
                out.append(f"{path.relative_to(root.parent)}:{node.lineno}: "
                           f"{lines[node.lineno - 1].strip()}")
    return out


def test_the_checker_finds_an_unexplained_local_import(tmp_path):
    (tmp_path / "m.py").write_text(
        "import os\n"
        "def f():\n"
        "    import json\n"                                   # no reason: listed
        "    # optional dependency (the sumo extra)\n"
        "    import libsumo\n"
        "    import yaml  # start-up: loads yaml\n"
        "    try:\n"
        "        from a import (b,  # here: start-up of every command\n"
        "                       c)\n"
        "    except ImportError:\n"
        "        pass\n"
        "    if True:\n"
        "        import scipy\n"                              # nested, no reason: listed
        "    s = '# optional'; import numba\n"                # a string is no comment: listed
        "    # optional dependency (ray)\n"
        "\n"
        "    import ray\n"                                    # two lines below: listed
        "    import ray.tune\n"                               # in an unexplained run: listed
        "    # start-up: loads numpy, scipy\n"
        "    import numpy\n"
        "    from scipy import optimize\n"                    # in an explained run: not listed
        "\n"
        "    import csv\n"                                    # after a blank line: listed
        "class C:\n"
        "    import csv\n"                                    # a class body is no function
        "    def g(self):\n"
        "        import gzip\n",                              # a method's: listed
        encoding="utf-8")
    assert [line.split(":")[1] for line in unexplained(tmp_path)] == \
        ["3", "13", "14", "17", "18", "23", "27"]


def test_every_function_local_import_in_sim_says_why():
    missing = unexplained()
    assert not missing, (f"{len(missing)} function-local imports in sim/ without a reason "
                         f"comment ({' / '.join(REASONS)}):\n" + "\n".join(missing))


def test_the_parser_of_every_command_loads_no_fitting_and_no_scipy_optimize():
    # `robmot --help` and the parse of every command build all the parsers: the start-up the
    # function-local imports are there for (sim.fit loads scipy.optimize, about 2 s)
    code = ("import sys; from sim.cli import build_parser; build_parser(); "
            "print(' '.join(sorted(m for m in sys.modules if m.startswith(('scipy', 'sim.fit', "
            "'sim.experiments', 'sim.tune', 'sim.regress', 'optuna', 'numba')))))")
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True,
                         text=True, timeout=120, env={**os.environ, "PYTHONPATH": str(REPO)})
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == []
    # the old names of `robmot calibrate`'s module still import (looked up when asked for)
    from sim.cli.calibrate import calibrate_folders, estimate
    from sim.fit import calibrate

    assert calibrate_folders is calibrate.calibrate_folders and estimate is calibrate.estimate


if __name__ == "__main__":
    listed = unexplained()
    print("\n".join(listed))
    print(len(listed), "unexplained", file=sys.stderr)
