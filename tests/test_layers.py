"""solver/ is pure numerics: importing it loads no UI module (STYLE.md)."""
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
