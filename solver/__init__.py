"""Feedback-induced flutter of a pinned-free beam in axial flow (see docs/model.md).

Public API: laws and mechanisms, spectra, critical points, loci, waveforms.
"""
from ._critical import METHODS, CriticalPoint, Locus, critical, gain_bound, gain_loci
from ._dimensional import Dimensional, Fin, dimensional, fin_end_body
from ._laws import (ACTUATIONS, BETA_MIN, BETA_REF, CASES, SENSINGS, SIGNS, EndBody, Law, Mechanism, all_mechanisms,
                    default_branches, gamma_domain, mechanism, u_e_domain)
from ._spectrum import Eigenvalues, FlowLimit, eigenvalues, flow_limit, natural_frequencies
from ._waveform import Waveform, waveform_at
from ._api import flow_loci, waveform
from ._records import Crossing, Label, SpectrumEntry
from ._sweep import SweepResult, sweep
from ._truncation import TruncationCheck, truncation_check
from ._design import OBJECTIVES, Candidate, Design, design, fin_search
from ._runner import concat_columns, concat_rows, run_sweep, run_sweeps
from ._interrupt import Interrupted, interrupts
from ._kernel import warm as load_kernels
from ._io import AtlasError, load_atlas, save_atlas, write_sweep
from ._atlas import atlas_grid, build_atlas, load_shipped_atlas
from . import codec
from .codec import CodecError

__version__ = "0.1.0"

__all__ = [
    "ACTUATIONS", "SENSINGS", "SIGNS", "BETA_REF", "BETA_MIN", "CASES", "METHODS", "Law", "Mechanism", "EndBody",
    "mechanism", "all_mechanisms", "default_branches", "gamma_domain", "u_e_domain",
    "natural_frequencies", "flow_limit", "FlowLimit", "eigenvalues", "Eigenvalues",
    "critical", "CriticalPoint", "gain_bound", "gain_loci", "flow_loci", "Locus", "Crossing", "SpectrumEntry", "Label",
    "waveform", "waveform_at", "Waveform", "dimensional", "Dimensional", "Fin", "fin_end_body", "fin_search",
    "truncation_check", "TruncationCheck", "design", "Design", "Candidate", "OBJECTIVES",
    "sweep", "SweepResult", "run_sweep", "run_sweeps", "concat_rows", "concat_columns", "Interrupted", "interrupts", "write_sweep", "load_atlas", "save_atlas", "AtlasError",
    "atlas_grid", "build_atlas", "load_shipped_atlas", "codec", "CodecError",
    "load_kernels",
]
