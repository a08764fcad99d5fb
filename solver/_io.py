"""File formats: sweep results as npz / csv / json, and the shipped atlas (no pickle anywhere).

Atlas format (version ATLAS_VERSION): a folder with `manifest.json` and one
compressed `.npz` per mechanism.  The manifest holds the format name and
version, the solver version, beta, and per mechanism its grid, branches,
file name and SHA-256.  Each npz holds float64 `gamma, u_e, c_cr, omega_cr`,
int8 `kind` (codes in the manifest's `kinds`) and `band`, string `mode`,
float32 `eta, k_bar, psf, wave_speed, eta_star` (NaN where undefined) and
bool `positive_thrust`, all indexed [i, j] for gamma[i], u_e[j].  Version 2
adds float32 `thrust_te, power_te, eta_te` and bool `truncation_sensitive`;
version 1 is still read, these four fields then being None (not computed).

Flow-loci format (version FLOW_VERSION): the loci in u_e at c = 0 of the pinned-free beam and
the cantilever at one beta, a folder with `manifest.json` (format name and version, solver
version, beta, the file's name and SHA-256) and one JSON file {"beta", "pinned", "cantilever"},
each beam's entry the codec's loci schema (`codec.encode_loci`, parameter 'u_e').
"""
from __future__ import annotations

import csv
import hashlib
import json
import os
from pathlib import Path

import numpy as np

from . import codec
from .codec import KINDS, OPTIONAL, SWEEP_FIELDS, _cells, _sweep_arrays  # noqa: F401 - OPTIONAL: solver._io.OPTIONAL
from ._sweep import SweepResult

__all__ = ["KINDS", "SWEEP_FIELDS", "ATLAS_VERSION", "FLOW_VERSION", "to_npz_bytes", "from_npz_bytes",
           "write_sweep", "save_atlas", "load_atlas", "save_flow", "load_flow", "AtlasError"]

ATLAS_VERSION = 2
READS_VERSIONS = (1, 2)  #: atlas versions load_atlas accepts
ATLAS_FORMAT = "beam-flutter-atlas"
FLOW_VERSION = 1
FLOW_FORMAT = "beam-flutter-flow-loci"
FLOW_FILE = "loci_u_e.json"


class AtlasError(RuntimeError):
    """The atlas is missing, of another format version, malformed, or fails its checksum.

    See Also
    --------
    load_atlas, load_shipped_atlas : raise it.

    Examples
    --------
    >>> import solver, tempfile
    >>> try:
    ...     solver.load_atlas(tempfile.mkdtemp())
    ... except solver.AtlasError as exc:
    ...     print(str(exc).startswith("cannot read the atlas manifest"))
    True
    """


def to_npz_bytes(r: SweepResult) -> bytes:
    """The npz bytes of a sweep result (solver.codec, the atlas' layout)."""
    return codec.to_npz(r)


def from_npz_bytes(data: bytes) -> SweepResult:
    """The sweep result of to_npz_bytes (solver.codec); CodecError if it is not one."""
    return codec.from_npz(data, "SweepResult")


def _csv_text(v) -> str:
    return "" if v is None else ("true" if v else "false") if isinstance(v, bool) else str(v)


def write_sweep(results: dict, path, fmt: str = "npz") -> None:
    """Write sweep results to a file as npz, csv or json.

    Values that do not exist are null (json) or empty cells (csv), NaN in npz floats; a field not
    computed is one null in json, empty in every csv row and absent from npz (docs/surfaces.md,
    Output formats). npz is read without pickle (``allow_pickle=False``).

    Parameters
    ----------
    results : dict of str to SweepResult
        As `sweep` or `run_sweep` return them.
    path : str or path-like
        The file to write, in an existing folder.
    fmt : {'npz', 'csv', 'json'}, optional
        npz (default): per mechanism ``STEM__field`` arrays; csv: one row per point; json: the
        codec's SweepResult payloads, one object per mechanism unless there is one.

    Raises
    ------
    ValueError
        If `fmt` is not one of the three.

    Examples
    --------
    >>> import json, os, tempfile, solver
    >>> out = solver.sweep([solver.CASES[3]], [0.85], [5.0])
    >>> path = os.path.join(tempfile.mkdtemp(), "case3.json")
    >>> solver.write_sweep(out, path, fmt="json")
    >>> round(json.load(open(path))["c_cr"][0][0], 4)
    2.2825
    """
    path = Path(path)
    rs = list(results.values())
    if fmt == "json":
        per = {k: codec.encode(r) for k, r in results.items()}
        if len(per) == 1:
            (obj,) = per.values()
        else:  # one object per 'actuation/sensing/sign'; the grid also on top when they share it
            shared = all(d["gamma"] == rs[0].gamma.tolist() and d["u_e"] == rs[0].u_e.tolist()
                         for d in per.values())
            obj = {**({"gamma": rs[0].gamma.tolist(), "u_e": rs[0].u_e.tolist()} if shared else {}),
                   "beta": rs[0].beta, **per}
        path.write_text(json.dumps(obj))
    elif fmt == "csv":
        with path.open("w", newline="") as f:
            w = csv.writer(f, lineterminator="\n")
            w.writerow(("actuation", "sensing", "sign", "gamma", "u_e") + SWEEP_FIELDS)
            for r in rs:
                m, cols = r.mechanism, [_cells(r, c) for c in SWEEP_FIELDS]
                for i, g in enumerate(r.gamma.tolist()):
                    for j, u in enumerate(r.u_e.tolist()):
                        w.writerow([m.actuation, m.sensing, m.sign, g, u]
                                   + [_csv_text(col and col[i][j]) for col in cols])
    elif fmt == "npz":
        buf = {}
        for k, r in results.items():
            for name, arr in _sweep_arrays(r).items():
                buf[f"{_stem(k)}__{name}"] = arr
        np.savez_compressed(path, **buf, kinds=np.array(KINDS))
    else:
        raise ValueError(f"format must be one of npz, csv, json, got {fmt!r}")


def _sha256(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


def _stem(key: str) -> str:
    """'moment/slope/+' -> 'moment_slope_plus' (npz keys and atlas file names)."""
    return key.replace("/", "_").replace("+", "plus").replace("-", "minus")


def _fname(key: str) -> str:
    return _stem(key) + ".npz"


def save_atlas(results: dict, folder, solver_version: str) -> Path:
    """Write an atlas folder: one compressed npz per mechanism and ``manifest.json`` with checksums.

    Parameters
    ----------
    results : dict of str to SweepResult
        As `run_sweep` returns them, keyed ``'actuation/sensing/sign'``.
    folder : str or path-like
        The folder (created if missing).
    solver_version : str
        The version recorded in the manifest (``solver.__version__``).

    Returns
    -------
    pathlib.Path
        The folder.

    See Also
    --------
    load_atlas : reads it back, verifying the checksums.
    build_atlas : computes and writes the full atlas.

    Examples
    --------
    >>> import tempfile, solver
    >>> out = solver.sweep([solver.CASES[3]], [0.5, 0.85], [5.0])
    >>> folder = solver.save_atlas(out, tempfile.mkdtemp(), solver.__version__)
    >>> list(solver.load_atlas(folder))
    ['moment/slope/+']
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    files = {}
    for key, r in results.items():
        p = folder / _fname(key)
        p.write_bytes(codec.to_npz(r))
        files[key] = {"path": p.name, "sha256": _sha256(p), "branches": r.branches,
                      "gamma": [float(r.gamma[0]), float(r.gamma[-1]), len(r.gamma)],
                      "u_e": [float(r.u_e[0]), float(r.u_e[-1]), len(r.u_e)],
                      "fallbacks": r.fallbacks}
    beta = next(iter(results.values())).beta
    manifest = {"format": ATLAS_FORMAT, "version": ATLAS_VERSION, "solver_version": solver_version,
                "beta": beta, "kinds": list(KINDS), "created_by": "python -m solver atlas",
                "mechanisms": files}
    (folder / "manifest.json").write_text(json.dumps(manifest, indent=1) + "\n")
    return folder


def load_atlas(folder, keys=None) -> dict:
    """Load and verify an atlas folder without pickle.

    Parameters
    ----------
    folder : str or path-like
        The atlas folder (``manifest.json`` and its npz files), of format version 1 or 2.
    keys : list of str, optional
        Mechanisms to load (``'actuation/sensing/sign'``); default all in the manifest.

    Returns
    -------
    dict of str to SweepResult
        One result per mechanism; from a version-1 atlas the trailing-edge fields and
        ``truncation_sensitive`` are None (not computed).

    Raises
    ------
    AtlasError
        If the manifest or a file is missing, of another format or version, malformed, or fails
        its SHA-256 checksum.
    TypeError
        If `folder` is not a path.

    See Also
    --------
    load_shipped_atlas : the atlas installed with the package.

    Examples
    --------
    >>> import tempfile, solver
    >>> out = solver.sweep([solver.CASES[3]], [0.85], [5.0])
    >>> atlas = solver.load_atlas(solver.save_atlas(out, tempfile.mkdtemp(), solver.__version__))
    >>> round(float(atlas["moment/slope/+"].c_cr[0, 0]), 4)
    2.2825
    """
    if not isinstance(folder, (str, os.PathLike)):
        raise TypeError(f"folder must be a path, got {folder!r}")
    folder = Path(folder)
    manifest = _manifest(folder, "atlas", ATLAS_FORMAT, READS_VERSIONS)
    out = {}
    try:
        entries = [(str(key), Path(str(e["path"])).name, str(e["sha256"]))
                   for key, e in manifest["mechanisms"].items()]
    except (KeyError, TypeError, AttributeError):
        raise AtlasError("the atlas manifest is malformed (mechanisms, path or sha256 missing)") from None
    for key, name, sha in entries:
        if keys is not None and key not in keys:
            continue
        data = _verified(folder / name, sha, f"atlas file for {key}")
        try:
            out[key] = codec.from_npz(data, "SweepResult")
        except Exception as exc:  # noqa: BLE001 - a manifest and file edited together
            raise AtlasError(f"atlas file for {key} cannot be read ({type(exc).__name__})") from None
    return out


def _manifest(folder: Path, what: str, fmt: str, versions) -> dict:
    """The manifest.json of an atlas or flow-loci folder, of format fmt and one of versions."""
    try:
        manifest = json.loads((folder / "manifest.json").read_text())
    except (OSError, ValueError) as exc:
        why = exc.strerror if isinstance(exc, OSError) else f"not JSON ({exc})"
        raise AtlasError(f"cannot read the {what} manifest in {folder.name}: {why}") from None
    if not isinstance(manifest, dict) or manifest.get("format") != fmt or manifest.get("version") not in versions:
        got = manifest if not isinstance(manifest, dict) else \
            f"{manifest.get('format')!r} version {manifest.get('version')!r}"
        raise AtlasError(f"{what} format {got} is not {fmt!r} version {' or '.join(map(str, versions))}")
    return manifest


def _verified(path: Path, sha: str, what: str) -> bytes:
    """The bytes of path, checked against its SHA-256 from the manifest."""
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise AtlasError(f"{what} is missing: {exc.strerror}") from None
    if hashlib.sha256(data).hexdigest() != sha:
        raise AtlasError(f"{what} fails its checksum (damaged or edited)")
    return data


def save_flow(flow: dict, beta: float, folder, solver_version: str) -> Path:
    """Write the flow-loci folder (see the module doc) of flow = {bc: (loci, crossings)} at beta."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    p = folder / FLOW_FILE
    p.write_text(json.dumps({"beta": float(beta), **{bc: codec.encode_loci(*lx, "u_e")
                                                     for bc, lx in flow.items()}}, allow_nan=False))
    manifest = {"format": FLOW_FORMAT, "version": FLOW_VERSION, "solver_version": solver_version,
                "beta": float(beta), "created_by": "python -m solver atlas --flow", "beams": list(flow),
                "path": p.name, "sha256": _sha256(p)}
    (folder / "manifest.json").write_text(json.dumps(manifest, indent=1) + "\n")
    return folder


def load_flow(folder) -> tuple[float, dict]:
    """Load and verify a folder of loci in u_e at c = 0 (as ``python -m solver atlas --flow`` writes).

    Parameters
    ----------
    folder : str or path-like
        The folder, with its ``manifest.json``.

    Returns
    -------
    beta : float
        The mass fraction m_e/(m_e + m_b) the loci were computed at.
    loci : dict
        ``{bc: (loci, crossings)}`` for ``'pinned'`` and ``'cantilever'``, as `flow_loci` returns.

    Raises
    ------
    AtlasError
        On any mismatch: another format or version, a checksum, a malformed file.
    TypeError
        If `folder` is not a path.

    Examples
    --------
    >>> import solver
    >>> beta, loci = solver.load_flow(solver._atlas.FLOW_DIR)
    >>> sorted(loci), beta
    (['cantilever', 'pinned'], 0.9822)
    """
    if not isinstance(folder, (str, os.PathLike)):
        raise TypeError(f"folder must be a path, got {folder!r}")
    folder = Path(folder)
    manifest = _manifest(folder, "flow loci", FLOW_FORMAT, (FLOW_VERSION,))
    try:
        name, sha, beta = Path(str(manifest["path"])).name, str(manifest["sha256"]), float(manifest["beta"])
    except (KeyError, TypeError, ValueError):
        raise AtlasError("the flow-loci manifest is malformed (path, sha256 or beta missing)") from None
    data = _verified(folder / name, sha, "the flow-loci file")
    try:
        d = json.loads(data)
        if float(d["beta"]) != beta:
            raise ValueError("its beta is not the manifest's")
        out = {}
        for bc in ("pinned", "cantilever"):
            parameter, loci, crossings = codec.decode_loci(d[bc])
            if parameter != "u_e":
                raise ValueError(f"the {bc} loci are over {parameter}, not u_e")
            out[bc] = (loci, crossings)
    except Exception as exc:  # noqa: BLE001 - a manifest and file edited together
        raise AtlasError(f"the flow-loci file cannot be read ({type(exc).__name__}: {exc})") from None
    return beta, out
