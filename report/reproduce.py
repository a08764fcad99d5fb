"""Reproduce the study: every table as CSV and Markdown, every figure as PNG (and SVG), one REPORT.md.

`main(argv)` is the entry point of `python -m solver reproduce --out DIR [--quick] [--recompute]
[--beta B] [--workers N]`; it returns an exit code (0 done, 2 bad input). Every number written
to REPORT.md is computed during the run. This module is the driver: each section of the report is
a module beside it (tables: Tables 2-5; loci: the Argand diagrams; surfaces: the critical maps;
waveforms: phase and snapshots; videos: the MP4s; findings: where we differ, and the opening
summary; fin: beyond the study, a fin at the free end). The figures are drawn with matplotlib in this process (no browser); the only external
process is ffmpeg for the videos, under a time limit.
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import solver

from . import study
from .comparison import write_csv
from .document import EXPORT_FAILED, Report, export, fmt, mode_name
from .fin import section_fin
from .findings import FIGURE_NOTES, agreement_summary, provenance, section_findings
from .growth import section_growth
from .loci import section_feedback_argands, section_flow
from .surfaces import section_beyond, section_surfaces, surfaces
from .tables import section_natural, section_orders, section_propulsion
from .videos import section_videos
from .waveforms import section_phase, section_waveforms, waveforms

__all__ = ["main", "parse", "build", "finish", "EXPORT_FAILED", "fmt", "mode_name"]


# --- entry point -------------------------------------------------------------

class _Parser(argparse.ArgumentParser):
    def error(self, message):
        sys.stderr.write(f"error: {message}\n")
        raise SystemExit(2)


def parse(argv):
    p = _Parser(prog="python -m solver reproduce",
                description="Reproduce every table and figure of the study into DIR with REPORT.md.")
    p.add_argument("--out", required=True, help="output folder (created)")
    p.add_argument("--quick", action="store_true", help="reduced version: coarser grids, PNG only, no videos")
    p.add_argument("--recompute", action="store_true", help="recompute the surfaces instead of the shipped atlas")
    p.add_argument("--beta", type=float, default=solver.BETA_REF,
                   help=f"mass fraction in [{solver.BETA_MIN:g}, 1)")
    p.add_argument("--workers", type=int, default=None, help="processes for --recompute (default: all cores)")
    return p.parse_args(argv)


def build(args, out: Path) -> tuple[Report, str]:
    """Every section of the report into out: the data files written, the videos encoded (not with
    --quick), the figures queued on the Report (drawn by `export`). Returns (report, source of the maps)."""
    rep = Report(out, svg=not args.quick)
    if not math.isclose(args.beta, solver.BETA_REF):
        rep.beta_note = f"Computed at beta = {fmt(args.beta)}; the study's values are for beta = {study.BETA}."
    rep.text(f"# Reproduction report\n\nbeam-flutter {solver.__version__}, beta = {fmt(args.beta)}"
             f"{', quick mode (coarser grids, PNG only, no videos)' if args.quick else ''}.\n")
    natural = section_natural(rep)
    section_flow(rep, args.beta, natural)
    surf, source = surfaces(args)
    section_surfaces(rep, surf, source, natural, args.beta)
    section_orders(rep, surf)
    section_feedback_argands(rep, args.beta)
    wfs = waveforms(args.beta)
    section_propulsion(rep, wfs)
    section_phase(rep, args.beta)
    section_waveforms(rep, wfs)
    if args.quick:
        rep.heading("9. Videos")
        rep.text("Skipped in quick mode.\n")
        rep.videos = 0
    else:
        rep.videos = section_videos(rep, wfs)
    corr = section_beyond(rep, surf)
    section_findings(rep, surf, source, args.beta, corr, wfs)
    section_fin(rep, surf, args.beta, args.quick)
    rep.videos += section_growth(rep, args.quick, args.beta)
    return rep, source


def finish(rep: Report, source: str, args, failed: list[str], t0: float) -> None:
    """The comparison file, the opening summary, the figure notes and REPORT.md; a figure that could not be
    drawn is said at the top of REPORT.md and on stderr."""
    if failed:
        note = (f"**{EXPORT_FAILED}** for {len(failed)} figure{'s' if len(failed) > 1 else ''}: "
                + "; ".join(failed[:5]) + ". The data (CSV) and the other figures were written.")
        rep.md.insert(1, note + "\n")
        print(f"reproduce: {EXPORT_FAILED}: " + "; ".join(failed), file=sys.stderr)
    write_csv(rep.out / "comparison.csv", rep.rows)
    rep.files.append("comparison.csv")
    rep.md.insert(1, agreement_summary(rep.rows, rep.beta_note) + "\n" + provenance(source, args))
    rep.heading("14. The figures beside the study's")
    rep.text(FIGURE_NOTES)
    rep.text(f"---\nGenerated in {time.perf_counter() - t0:.0f} s.\n")
    rep.write()


def main(argv=None) -> int:
    try:
        args = parse(sys.argv[1:] if argv is None else argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    if not solver.BETA_MIN <= args.beta < 1:
        sys.stderr.write(f"error: --beta must be in [{solver.BETA_MIN:g}, 1), got {args.beta}\n")
        return 2
    t0 = time.perf_counter()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rep, source = build(args, out)
    n_images, failed = export(rep.figures, out, progress=True)
    finish(rep, source, args, failed, t0)
    print(f"reproduce: wrote {out / 'REPORT.md'} ({len(rep.files)} CSV, {n_images} images"
          f"{f', {rep.videos} videos' if rep.videos else ''}) in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
