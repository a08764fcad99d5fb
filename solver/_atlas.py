"""The shipped atlas: all 12 mechanisms on their reference domains (docs/model.md section 2)."""
from __future__ import annotations

from importlib import resources
from pathlib import Path

import numpy as np

from ._io import load_atlas, save_atlas
from ._laws import BETA_REF, all_mechanisms, gamma_domain, u_e_domain
from ._runner import run_sweeps

__all__ = ["ATLAS_DIR", "atlas_grid", "build_atlas", "load_shipped_atlas"]

#: the shipped atlas: package data of the `precomputed` package (precomputed/atlas in the repository)
ATLAS_DIR = Path(str(resources.files("precomputed") / "atlas"))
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
    from . import __version__
    grids = [([m for m in all_mechanisms() if (m.actuation, m.sensing) == (act, sen)], *atlas_grid(act, sen))
             for act in ("moment", "angle") for sen in ("curvature", "slope", "displacement")]
    results = run_sweeps(grids, beta, None, workers, scheduler, progress, truncation=True,
                         desc="atlas")  # one pool, one progress bar for all 12
    return save_atlas(results, out or ATLAS_DIR, __version__)


def load_shipped_atlas(keys=None):
    """The shipped atlas (precomputed/atlas), verified against its checksums."""
    return load_atlas(ATLAS_DIR, keys)
