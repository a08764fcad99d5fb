"""Layers: solver/ is pure numerics: importing it loads no UI module (STYLE.md), it never imports
report/, and its own modules import one another without a cycle."""
import subprocess
import sys


def test_solver_imports_no_ui():
    code = ("import sys, solver, solver.__main__; "
            "bad = [m for m in ('dash', 'plotly', 'viser', 'flask') if m in sys.modules]; "
            "print(','.join(bad))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_solver_does_not_import_report():
    """Layers: solver/ never imports report/ (the reproduction, above it); `python -m solver
    reproduce` reaches it through the beam_flutter.commands entry point.  Checked on the source
    (every import statement of every solver module) and on a run (importing solver and its CLI
    loads no report module)."""
    import ast
    import pathlib
    bad = []
    for path in sorted((pathlib.Path(__file__).resolve().parents[1] / "solver").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) and not node.level else [])
            bad += [f"{path.name}: {n}" for n in names if n == "report" or n.startswith("report.")]
    assert bad == []
    code = ("import sys, solver, solver.__main__; "
            "print(','.join(m for m in sys.modules if m == 'report' or m.startswith('report.')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_reproduce_command_is_registered():
    """The entry point `python -m solver reproduce` dispatches to is report.reproduce.main."""
    from solver.__main__ import _command
    from report.reproduce import main
    assert _command("reproduce") is main
    assert _command("no-such-command") is None


def solver_import_graph() -> dict:
    """{module: modules of solver it imports}, from the AST of every solver module (imports
    inside functions included); `from . import X` names the submodule X if there is one, else
    the package (its __init__)."""
    import ast
    import pathlib
    folder = pathlib.Path(__file__).resolve().parents[1] / "solver"
    stems = {p.stem for p in folder.glob("*.py")}
    name = lambda stem: "solver" if stem == "__init__" else f"solver.{stem}"
    graph = {}
    for path in sorted(folder.glob("*.py")):
        edges = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level == 1:
                if node.module:
                    edges.add(f"solver.{node.module}")
                else:
                    edges |= {f"solver.{a.name}" if a.name in stems else "solver" for a in node.names}
            elif isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "solver":
                edges.add(node.module)
            elif isinstance(node, ast.Import):
                edges |= {a.name for a in node.names if a.name.split(".")[0] == "solver"}
        graph[name(path.stem)] = edges - {name(path.stem)}
    return graph


def import_cycles(graph: dict) -> list[list[str]]:
    """The cycles a depth-first search of graph meets, each as [a, b, ..., a]."""
    found, state, path = [], {}, []

    def visit(u):
        state[u] = "open"
        path.append(u)
        for v in sorted(graph.get(u, ())):
            if state.get(v) == "open":
                found.append(path[path.index(v):] + [v])
            elif v not in state:
                visit(v)
        path.pop()
        state[u] = "done"

    for u in sorted(graph):
        if u not in state:
            visit(u)
    return found


def test_solver_has_no_import_cycle():
    """No cycle inside solver (issue 27, item 5): each record module declares its own codec
    schema, and the codec imports no other module of solver; checked on the graph of every
    import statement (function-level ones included)."""
    graph = solver_import_graph()
    assert len(graph) > 20 and "solver._critical" in graph["solver._truncation"]  # the graph is read
    assert import_cycles(graph) == []
    assert graph["solver.codec"] == set()  # the one format layer: imports nothing above it
    assert import_cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == [["a", "b", "c", "a"]]  # it finds one


def test_every_record_declares_its_schema():
    """Every public record of solver is known to the codec through its own module's declaration
    (codec.record), and a declaration that misses a field is refused at once."""
    import dataclasses

    import pytest

    import solver
    from solver import codec
    records = {n for n in solver.__all__ if dataclasses.is_dataclass(getattr(solver, n))}
    assert records <= set(codec.RECORDS), records - set(codec.RECORDS)
    with pytest.raises(TypeError, match="must name its fields"):
        @codec.record({"a": "f"})
        @dataclasses.dataclass(frozen=True)
        class Incomplete:
            a: float
            b: float
