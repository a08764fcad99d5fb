"""python -m app [--host H] [--port P] [--debug]: serve the dashboard (127.0.0.1:8050 by default)."""
from __future__ import annotations

import argparse


def build_app():
    from dash import Dash, html

    import solver

    app = Dash(__name__, title="Beam flutter")
    app.layout = html.Div([
        html.H1("Feedback-induced flutter of a beam in axial flow"),
        html.P("The interactive dashboard is not built yet. The solver is available from the "
               "command line: python -m solver --help."),
        html.P(f"Solver version {solver.__version__}."),
    ])
    return app


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m app", description=__doc__)
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--port", type=int, default=8050)
    p.add_argument("--debug", action="store_true", help="Dash debug mode (never on by default)")
    a = p.parse_args(argv)
    build_app().run(host=a.host, port=a.port, debug=a.debug)


if __name__ == "__main__":
    main()
