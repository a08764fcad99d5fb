"""The report being built: number formats, Markdown tables, CSV files, the comparison rows and the figures.

`Report` collects REPORT.md's text, the CSV files written and the figures to draw; `export` draws
every figure with matplotlib (in this process: no browser, no server) and writes PNG (and SVG).
"""
from __future__ import annotations

import csv
import dataclasses
import math
import sys
from pathlib import Path

import numpy as np

from . import style
from .comparison import Row

EXPORT_FAILED = "static export (PNG/SVG) failed"


# --- formatting ---------------------------------------------------------------

def fmt(x, sig: int = 4) -> str:
    """A number for REPORT.md: `sig` significant digits; '—' for a value that does not exist."""
    if x is None:
        return "—"
    if isinstance(x, (bool, np.bool_)):
        return "yes" if x else "no"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if isinstance(x, str):
        return x
    x = float(x)
    if not math.isfinite(x):
        return "—"
    if x == 0:
        return "0"
    return f"{x:.{sig}g}"


def _cell(x):
    """A CSV cell: full precision, empty for a value that does not exist."""
    if x is None:
        return ""
    if isinstance(x, (bool, np.bool_)):
        return "1" if x else "0"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if isinstance(x, (float, np.floating)):
        return repr(float(x)) if math.isfinite(x) else ""
    return str(x)


def md_table(header, rows) -> str:
    def cell(v):
        return fmt(v).replace("|", "\\|")
    lines = ["| " + " | ".join(cell(h) for h in header) + " |", "|" + "---|" * len(header)]
    for r in rows:
        lines.append("| " + " | ".join(cell(v) for v in r) + " |")
    return "\n".join(lines)


def mode_name(cp) -> str:
    """The instability named: single mode k, coupled mode k1-k2, divergence, ..."""
    if cp.kind == "flutter":
        return f"coupled mode {cp.mode}" if "-" in str(cp.mode) else f"single mode {cp.mode}"
    if cp.kind == "divergence":
        return f"divergence (mode {cp.mode})" if cp.mode else "divergence"
    return cp.kind.replace("_", " ")


def opt(x):
    return None if x is None or not math.isfinite(float(x)) else float(x)


# --- the report being built --------------------------------------------------

class Report:
    def __init__(self, out: Path, svg: bool = True):
        self.out = out
        self.svg = svg                   # also write SVG for the line plots (not in --quick)
        self.md: list[str] = []
        self.figures: list[tuple] = []   # (draw, stem, svg): drawn by export()
        self.files: list[str] = []       # every file name written or to be written
        self.rows: list[Row] = []        # the comparison with the study, in report order
        self.section = ""
        self.shown = 0                   # rows already shown in REPORT.md
        self.beta_note = ""              # set when the run is not at the study's beta
        self.videos = 0                  # videos written (section 9, and the transient of section 13)

    def heading(self, title: str):
        """Start a report section; its comparison rows are tagged with it."""
        self.section = title
        self.text(f"## {title}\n")

    def compare(self, item: str, quantity: str, printed: str, ours, note: str = "", always: bool = False):
        """A number the study prints beside ours; `note` is kept where they differ (or `always`)."""
        if isinstance(ours, (np.floating, np.integer)):
            ours = ours.item()
        row = Row(self.section, item, quantity, printed, ours)
        keep = always or row.differs
        if row.differs and row.within_print:
            note = (f"agrees to the printed digits ({printed} stands for anything that rounds to it); "
                    + note).strip()
        note = " ".join(n for n in (self.beta_note, note if keep else "") if n)
        self.rows.append(dataclasses.replace(row, note=note))

    def compare_table(self):
        """The comparison rows added since the last table, as a Markdown table."""
        rows = self.rows[self.shown:]
        self.shown = len(self.rows)
        if not rows:
            return
        body = []
        for r in rows:
            rd = r.rel_diff
            body.append((r.item, r.quantity, r.study, fmt(r.ours, 6) if r.numeric else str(r.ours),
                         "—" if rd is None else f"{100 * rd:+.2f} %", ("**differs.** " if r.differs else "") + (r.note or "—")))
        self.text("Compared with the study (rows of [comparison.csv](comparison.csv)):\n\n"
                  + md_table(["item", "quantity", "study", "ours", "rel. diff", "note"], body) + "\n")

    def text(self, s: str):
        self.md.append(s)

    def csv(self, name: str, header, rows) -> str:
        with open(self.out / name, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(header)
            for r in rows:
                w.writerow([_cell(v) for v in r])
        self.files.append(name)
        return name

    def table(self, name: str, header, rows, csv_header=None, csv_rows=None):
        """A table in REPORT.md and the same (full precision) in CSV."""
        rows = list(rows)
        self.csv(name, csv_header or header, rows if csv_rows is None else csv_rows)
        self.text(md_table(header, rows) + f"\n\nData: [{name}]({name})\n")

    def figure(self, draw, stem: str, caption: str, svg: bool = False, data: str | None = None):
        """A figure in REPORT.md; `draw()` returns its matplotlib Figure, drawn and saved by `export`
        (as stem.png, and stem.svg when `svg` and not --quick)."""
        svg = svg and self.svg
        self.figures.append((draw, stem, svg))
        links = f"[PNG]({stem}.png)" + (f", [SVG]({stem}.svg)" if svg else "")
        if data:
            links += f", data [{data}]({data})"
        self.text(f"![{caption}]({stem}.png)\n\n*{caption}* ({links})\n")

    def write(self, name="REPORT.md"):
        (self.out / name).write_text("\n".join(self.md) + "\n")


# --- static export -----------------------------------------------------------

def save(fig, path: Path) -> None:
    """One figure to path (.png or .svg, by its suffix), in the report's style."""
    with style.context():
        fig.savefig(path, metadata={"Date": None} if path.suffix == ".svg" else None)   # an SVG without a date


def export(figures, out: Path, progress: bool = False) -> tuple[int, list[str]]:
    """Draw and write every figure of `figures` ((draw, stem, svg) of Report.figures) into out.

    Returns (images written, reasons of the figures that could not be drawn or written); a figure that
    fails is reported, the others are still written."""
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(figures), unit="figure", desc="figures", dynamic_ncols=True, file=sys.stderr)
    written, failed = 0, []
    try:
        for draw, stem, svg in figures:
            try:
                with style.context():
                    fig = draw()
                for ext in ("png", "svg") if svg else ("png",):
                    save(fig, out / f"{stem}.{ext}")
                    written += 1
            except Exception as exc:  # a figure that cannot be drawn: said on REPORT.md, the rest written
                failed.append(f"{stem}: {type(exc).__name__}: {' '.join(str(exc).split())[:300]}")
            if bar:
                bar.update(1)
    finally:
        if bar:
            bar.close()
    return written, failed
