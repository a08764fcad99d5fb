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
    """Return the (gamma, u_e) grid of the atlas for a law.

    The reference domains of the sensing and the actuation (`gamma_domain`, `u_e_domain`) at
    steps 0.01 in gamma and 0.1 in u_e.

    Parameters
    ----------
    actuation : {'moment', 'angle'}
        What the joint sets.
    sensing : {'curvature', 'slope', 'displacement'}
        What is fed back.

    Returns
    -------
    gamma : numpy.ndarray
        Sensor positions, float.
    u_e : numpy.ndarray
        Flow speeds, float.

    Raises
    ------
    ValueError
        If a name is unknown.

    Examples
    --------
    >>> import solver
    >>> gamma, u_e = solver.atlas_grid("moment", "slope")
    >>> gamma.size, u_e.size, float(gamma[0]), float(u_e[-1])
    (91, 90, 0.1, 9.0)
    """
    g0, g1 = gamma_domain(sensing)
    u0, u1 = u_e_domain(actuation)
    gamma = np.round(np.linspace(g0, g1, int(round((g1 - g0) / GAMMA_STEP)) + 1), 10)
    u_e = np.round(np.linspace(u0, u1, int(round((u1 - u0) / U_E_STEP)) + 1), 10)
    return gamma, u_e


def build_atlas(out=None, beta: float = BETA_REF, workers=None, scheduler=None, progress=True):
    """Compute all 12 mechanisms on their reference domains and write the atlas.

    With the truncation check, in one pool with one progress bar; tens of minutes on two cores.
    ``python -m solver atlas`` runs it.

    Parameters
    ----------
    out : str or path-like, optional
        The folder; default the shipped atlas (``precomputed/atlas``).
    beta : float, optional
        Mass fraction m_e/(m_e + m_b), in [1e-6, 1); default 0.9822.
    workers : int, optional
        Local processes that compute (see `run_sweep`); default all cores.
    scheduler : str, optional
        Address of a Dask distributed scheduler to run the chunks on.
    progress : bool, optional
        Show a progress bar; default True.

    Returns
    -------
    pathlib.Path
        The folder written.

    Raises
    ------
    ValueError
        If a parameter is outside its range.
    Interrupted
        On Ctrl-C; the finished chunks stay cached and a rerun resumes.

    Examples
    --------
    >>> import solver
    >>> solver.build_atlas("my-atlas", workers=2)  # doctest: +SKIP
    PosixPath('my-atlas')
    """
    grids = [([m for m in all_mechanisms() if (m.actuation, m.sensing) == (act, sen)], *atlas_grid(act, sen))
             for act in ("moment", "angle") for sen in ("curvature", "slope", "displacement")]
    results = run_sweeps(grids, beta, None, workers, scheduler, progress, truncation=True,
                         desc="atlas")  # one pool, one progress bar for all 12
    return save_atlas(results, out or ATLAS_DIR, __version__)


def load_shipped_atlas(keys=None):
    """Load the atlas installed with the package, verified against its checksums.

    All 12 mechanisms on their reference domains at steps 0.01 in gamma and 0.1 in u_e,
    beta = 0.9822, with the truncation check (``precomputed/atlas``; see docs/surfaces.md).

    Parameters
    ----------
    keys : list of str, optional
        Mechanisms to load (``'actuation/sensing/sign'``); default all 12.

    Returns
    -------
    dict of str to SweepResult
        One result per mechanism.

    Raises
    ------
    AtlasError
        If the shipped atlas is missing or damaged.

    Examples
    --------
    >>> import solver
    >>> case1 = solver.load_shipped_atlas(["moment/curvature/-"])["moment/curvature/-"]
    >>> print(f"{case1.truncation_sensitive.mean():.1%} of case 1 is truncation-sensitive")
    44.5% of case 1 is truncation-sensitive
    """
    return load_atlas(ATLAS_DIR, keys)


def atlas_flow_loci(beta: float = BETA_REF, progress=None, end=None) -> dict:
    """The loci in u_e at c = 0 of both beams, over the atlas' u_e range of their laws.

    Parameters
    ----------
    beta : float
        Mass ratio beta, in [BETA_MIN, 1) (dimensionless).
    progress : callable, optional
        progress(done, total) before each beam and at the end (total 2).
    end : EndBody, optional
        The end body at u = 1 (docs/model.md section 8); None: the study's free end.

    Returns
    -------
    dict
        {bc: (loci, crossings)} for bc 'pinned' (moment laws) and 'cantilever' (angle laws):
        `solver.flow_loci(bc, u_e_max, beta, end=end)` with u_e_max the top of the actuation's u_e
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
        out[bc] = flow_loci(bc, u_e_domain(act)[1] + 1.0, beta, end=end)
    if progress:
        progress(len(FLOW_BEAMS), len(FLOW_BEAMS))
    return out


def build_flow(out=None, beta: float = BETA_REF) -> Path:
    """Compute atlas_flow_loci(beta) and write it as a flow-loci folder (default: the shipped one)."""
    return save_flow(atlas_flow_loci(beta), beta, out or FLOW_DIR, __version__)


def load_shipped_flow() -> tuple[float, dict]:
    """Load the loci in u_e at c = 0 shipped with the package (``precomputed/flow``), verified.

    Returns
    -------
    beta : float
        Their mass fraction m_e/(m_e + m_b) (the atlas', 0.9822).
    loci : dict
        ``{bc: (loci, crossings)}`` for ``'pinned'`` and ``'cantilever'``, as `flow_loci` returns.

    Raises
    ------
    AtlasError
        If the shipped file is missing or damaged (its checksum).

    Examples
    --------
    >>> import solver
    >>> beta, loci = solver.load_shipped_flow()
    >>> _, crossings = loci["pinned"]
    >>> first = min((x for x in crossings if x.destabilising), key=lambda x: x.value)
    >>> print(f"u_e = {first.value:.4f}, mode {first.mode}")
    u_e = 8.9867, mode 0-1
    """
    return load_flow(FLOW_DIR)
