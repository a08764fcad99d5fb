"""solver/ is pure numerics: importing it loads no UI module (STYLE.md)."""
import subprocess
import sys


def test_solver_imports_no_ui():
    code = ("import sys, solver, solver.__main__; "
            "bad = [m for m in ('dash', 'plotly', 'viser', 'flask') if m in sys.modules]; "
            "print(','.join(bad))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""
