"""The shipped atlas: all 12 mechanisms on their reference domains (docs/model.md section 2), and
the loci in u_e at c = 0 of its beta (the pinned-free beam and the cantilever)."""
from __future__ import annotations

from importlib import resources
from pathlib import Path

import numpy as np

from ._api import flow_loci
from ._io import load_atlas, load_flow, save_atlas, save_flow
from ._laws import BETA_REF, all_mechanisms, check_beta, gamma_domain, u_e_domain
from ._runner import run_sweeps
from ._version import __version__

__all__ = ["ATLAS_DIR", "FLOW_DIR", "FLOW_BEAMS", "atlas_grid", "build_atlas", "load_shipped_atlas",
           "atlas_flow_loci", "build_flow", "load_shipped_flow"]

#: the shipped atlas: package data of the `precomputed` package (precomputed/atlas in the repository)
ATLAS_DIR = Path(str(resources.files("precomputed") / "atlas"))
#: the shipped loci in u_e at c = 0 of the atlas' beta (precomputed/flow in the repository)
FLOW_DIR = Path(str(resources.files("precomputed") / "flow"))
#: the c = 0 beams of the loci in u_e and the actuation whose u_e domain bounds them
FLOW_BEAMS = {"pinned": "moment", "cantilever": "angle"}
GAMMA_STEP, U_E_STEP = 0.01, 0.1


def atlas_grid(actuation: str, sensing: str):
    """(gamma, u_e) of the atlas: the reference domains at steps 0.01 and 0.1."""
    g0, g1 = gamma_domain(sensing)
    u0, u1 = u_e_domain(actuation)
    gamma = np.round(np.linspace(g0, g1, int(round((g1 - g0) / GAMMA_STEP)) + 1), 10)
    u_e = np.round(np.linspace(u0, u1, int(round((u1 - u0) / U_E_STEP)) + 1), 10)
    return gamma, u_e


def build_atlas(out=None, beta: float = BETA_REF, workers=None, scheduler=None, progress=True):
    """Compute all 12 mechanisms on their domains (with the truncation check) and write the atlas."""
    grids = [([m for m in all_mechanisms() if (m.actuation, m.sensing) == (act, sen)], *atlas_grid(act, sen))
             for act in ("moment", "angle") for sen in ("curvature", "slope", "displacement")]
    results = run_sweeps(grids, beta, None, workers, scheduler, progress, truncation=True,
                         desc="atlas")  # one pool, one progress bar for all 12
    return save_atlas(results, out or ATLAS_DIR, __version__)


def load_shipped_atlas(keys=None):
    """The shipped atlas (precomputed/atlas), verified against its checksums."""
    return load_atlas(ATLAS_DIR, keys)


def atlas_flow_loci(beta: float = BETA_REF, progress=None) -> dict:
    """The loci in u_e at c = 0 of both beams, over the atlas' u_e range of their laws.

    Parameters
    ----------
    beta : float
        Mass ratio beta, in [BETA_MIN, 1) (dimensionless).
    progress : callable, optional
        progress(done, total) before each beam and at the end (total 2).

    Returns
    -------
    dict
        {bc: (loci, crossings)} for bc 'pinned' (moment laws) and 'cantilever' (angle laws):
        `solver.flow_loci(bc, u_e_max, beta)` with u_e_max the top of the actuation's u_e
        domain plus 1 (the loci run a little past every atlas point).

    Raises
    ------
    ValueError
        For a beta outside its range.

    Examples
    --------
    >>> fl = atlas_flow_loci()  # doctest: +SKIP
    >>> sorted(fl)  # doctest: +SKIP
    ['cantilever', 'pinned']
    """
    beta = check_beta(beta)
    out = {}
    for n, (bc, act) in enumerate(FLOW_BEAMS.items()):
        if progress:
            progress(n, len(FLOW_BEAMS))
        out[bc] = flow_loci(bc, u_e_domain(act)[1] + 1.0, beta)
    if progress:
        progress(len(FLOW_BEAMS), len(FLOW_BEAMS))
    return out


def build_flow(out=None, beta: float = BETA_REF) -> Path:
    """Compute atlas_flow_loci(beta) and write it as a flow-loci folder (default: the shipped one)."""
    return save_flow(atlas_flow_loci(beta), beta, out or FLOW_DIR, __version__)


def load_shipped_flow() -> tuple[float, dict]:
    """The shipped loci in u_e (precomputed/flow): (beta, {bc: (loci, crossings)}), verified
    against the checksum of its manifest; AtlasError if it is missing or damaged."""
    return load_flow(FLOW_DIR)
