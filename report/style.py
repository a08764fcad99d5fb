"""The one figure style of the report: matplotlib settings, symbols and colours used by every figure.

The colours and symbols are the dashboard's (app/figures.py, app/surfaces.py), copied so that a
figure of the report and the page's reads the same: branch k has one colour everywhere, flutter is
coloured by frequency with the dashboard's colour map, |c_cr| with its gain colour map, and the kinds
without flutter in its kind colours.  Symbols are matplotlib mathtext ($u_\\mathrm{e}$), typeset as in
the study.  Figures are `matplotlib.figure.Figure` objects (no pyplot: no global state, no GUI
backend), laid out by the constrained layout engine.

Examples
--------
>>> from report import style
>>> fig = style.figure(6.4, 4.0)
>>> ax = fig.add_subplot()
>>> _ = ax.set_xlabel(style.label("u_e"))
"""
from __future__ import annotations

import contextlib

import matplotlib as mpl
from matplotlib.figure import Figure

__all__ = ["RC", "SYM", "ND", "label", "band_symbol", "BRANCH_COLOURS", "branch_rank", "branch_colour", "KIND_COLOURS",
           "KIND_LABELS", "FREQUENCY_CMAP", "GAIN_CMAP", "BAND_COLOURS", "band_colour", "THRUST_COLOURS",
           "CRITICAL", "AXIS_LINE", "context", "figure"]

#: matplotlib settings of every figure (applied by `context` while a figure is drawn and saved)
RC = {
    "font.family": "DejaVu Sans",
    "font.size": 10,
    "axes.titlesize": 11,
    "axes.labelsize": 10,
    "legend.fontsize": 9,
    "legend.title_fontsize": 9,
    "xtick.labelsize": 9,
    "ytick.labelsize": 9,
    "axes.grid": True,
    "grid.color": "#e5e5e5",
    "grid.linewidth": 0.8,
    "axes.axisbelow": True,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "lines.linewidth": 1.8,
    "figure.dpi": 100,
    "savefig.dpi": 150,
    "savefig.facecolor": "white",
    "svg.fonttype": "path",          # an SVG that looks the same without the fonts installed
    "svg.hashsalt": "beam-flutter",  # the same SVG for the same figure (stable ids)
    "mathtext.fontset": "dejavusans",
    "image.cmap": "viridis",
}

#: typeset symbols, keyed as the dashboard's SYM (app/figures.py)
SYM = {"u_e": r"$u_\mathrm{e}$", "gamma": r"$\gamma$", "beta": r"$\beta$", "c": r"$c$",
       "c_cr": r"$c_\mathrm{cr}$", "abs_c_cr": r"$|c_\mathrm{cr}|$", "Omega_cr": r"$\Omega_\mathrm{cr}$",
       "omega": r"$\omega$", "Omega": r"$\Omega$", "eta": r"$\eta$", "eta_star": r"$\eta^*$",
       "k_bar": r"$\bar{k}$", "Pi": r"$\Pi$", "phi": r"$\varphi$", "u": r"$u$", "u_e_cr": r"$u_\mathrm{e,cr}$",
       "Omega_tau": r"$\Omega\tau$", "PSF": "PSF", "Re_v": r"$\mathrm{Re}\,v$",
       "Re_Omega": r"$\mathrm{Re}(\Omega)$", "Im_Omega": r"$\mathrm{Im}(\Omega)$"}
ND = " (non-dimensional)"   #: the unit of a non-dimensional quantity, on an axis title


def label(name: str, unit: str = ND, words: str = "") -> str:
    """An axis title: the symbol of `name` (a key of SYM), optional words after it, then its unit."""
    return f"{SYM[name]}{words}{unit}"


def band_symbol(j) -> str:
    """The frequency band Pi_j typeset ($\\Pi_{3}$)."""
    return rf"$\Pi_{{{j}}}$"


#: one colour per branch k of the c = 0 beam (k = 0..11), the dashboard's BRANCH_COLOURS
BRANCH_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
                  "#7f7f7f", "#bcbd22", "#17becf", "#393b79", "#637939")


def branch_rank(mode) -> tuple:
    """Sort key of a branch label ('3', or '0-1' for a coupled pair): k, then its pairs k-k2 after it."""
    parts = str(mode).split("-")
    return tuple(int(p) if p.isdigit() else 99 for p in parts) + ((-1,) if len(parts) == 1 else ())


def branch_colour(mode) -> str:
    """The colour of branch k; a coupled pair k1-k2 takes the colour of k1 (drawn dashed), as on the page."""
    return BRANCH_COLOURS[branch_rank(mode)[0] % len(BRANCH_COLOURS)]


#: the kinds without flutter, the dashboard's KIND_COLOURS and KIND_LABELS
KIND_COLOURS = {"divergence": "#3a3a3a", "unstable_without_feedback": "#d62728",
                "none": "#e6e6e6", "failed": "#9467bd"}
KIND_LABELS = {"flutter": "flutter", "divergence": "divergence",
               "unstable_without_feedback": "unstable without feedback",
               "none": "no instability (|c| within bound)", "failed": "failed (see solver)"}
FREQUENCY_CMAP = "viridis"   #: Omega_cr, as the dashboard's frequency map
GAIN_CMAP = "cividis"        #: |c_cr|, as the dashboard's stability map and surface
#: frequency bands Pi_1..Pi_11 (Pi_11: above Omega_10), FREQUENCY_CMAP at equal steps: the same band has
#: the same colour in every figure, and neighbouring bands are told apart (white lines between them too)
BAND_COLOURS = ("#440154", "#482475", "#414487", "#355f8d", "#2a788e", "#21918c", "#22a884", "#44bf70",
                "#7ad151", "#bddf26", "#fde725")
BAND_LINE = "white"          #: the lines demarcating the bands, as on the page
THRUST_COLOURS = {"positive": "#2ca02c", "not positive": "#d9d9d9"}
CRITICAL = dict(marker="X", color="black", markersize=9, zorder=5)   #: the critical point on a locus
AXIS_LINE = dict(color="#808080", linewidth=1.0, zorder=1)           #: the real axis Im(Omega) = 0


def band_colour(j: int) -> str:
    """The colour of band Pi_j (j >= 1; bands above the table take the last colour)."""
    return BAND_COLOURS[min(max(int(j), 1), len(BAND_COLOURS)) - 1]


@contextlib.contextmanager
def context():
    """The report's rcParams, in force inside the block (figures are created and saved inside it)."""
    with mpl.rc_context(RC):
        yield


def figure(width: float = 6.4, height: float = 4.5, **kwargs) -> Figure:
    """A Figure of width x height inches in the constrained layout (title, labels and colour bars kept
    apart and inside it), without pyplot.  Create it inside `context()` so that RC applies."""
    return Figure(figsize=(width, height), layout="constrained", **kwargs)
