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
"""
from __future__ import annotations

import hashlib
import io
import json
import math
import os
from pathlib import Path

import numpy as np

from ._laws import Mechanism
from ._sweep import SweepResult

__all__ = ["KINDS", "ATLAS_VERSION", "to_npz_bytes", "from_npz_bytes", "write_sweep",
           "save_atlas", "load_atlas", "AtlasError"]

KINDS = ("none", "flutter", "divergence", "unstable_without_feedback", "failed")
ATLAS_VERSION = 2
READS_VERSIONS = (1, 2)  #: atlas versions load_atlas accepts
ATLAS_FORMAT = "beam-flutter-atlas"
_FLOAT32 = ("eta", "k_bar", "psf", "wave_speed", "eta_star")
OPTIONAL = ("thrust_te", "power_te", "eta_te", "truncation_sensitive")  #: None when not computed


class AtlasError(RuntimeError):
    """The atlas is missing, of another version, or fails its checksum."""


def _arrays(r: SweepResult) -> dict:
    code = {k: i for i, k in enumerate(KINDS)}
    out = {"gamma": r.gamma, "u_e": r.u_e, "c_cr": r.c_cr, "omega_cr": r.omega_cr,
           "kind": np.vectorize(code.__getitem__, otypes=[np.int8])(r.kind),
           "band": r.band.astype(np.int8), "mode": r.mode.astype("<U16"),
           "positive_thrust": r.positive_thrust.astype(bool)}
    for k in _FLOAT32:
        out[k] = getattr(r, k).astype(np.float32)
    for k in OPTIONAL:
        v = getattr(r, k)
        if v is not None:
            out[k] = v.astype(bool if k == "truncation_sensitive" else np.float32)
    return out


def to_npz_bytes(r: SweepResult) -> bytes:
    buf = io.BytesIO()
    np.savez_compressed(buf, **_arrays(r), meta=np.array(json.dumps(
        {"mechanism": r.mechanism.key, "beta": r.beta, "branches": r.branches,
         "fallbacks": r.fallbacks})))
    return buf.getvalue()


def from_npz_bytes(data: bytes) -> SweepResult:
    with np.load(io.BytesIO(data), allow_pickle=False) as z:
        meta = json.loads(str(z["meta"]))
        a, s, g = meta["mechanism"].split("/")
        kind = np.array(KINDS, dtype="<U26")[z["kind"].astype(int)]
        opt = {k: (z[k].astype(bool if k == "truncation_sensitive" else float) if k in z.files else None)
               for k in OPTIONAL}
        return SweepResult(Mechanism(a, s, g), z["gamma"], z["u_e"], float(meta["beta"]),
                           int(meta["branches"]), z["c_cr"], z["omega_cr"], kind,
                           z["band"].astype(int), z["mode"], *(z[k].astype(float) for k in _FLOAT32),
                           z["positive_thrust"], int(meta["fallbacks"]), **opt)


def _nullable(a):
    return [[None if (isinstance(v, float) and not math.isfinite(v)) else v for v in row]
            for row in a.tolist()]


def write_sweep(results: dict, path, fmt: str = "npz") -> None:
    """Write {key: SweepResult} (one grid) as npz, csv or json (MODEL names, null where undefined)."""
    path = Path(path)
    rs = list(results.values())
    if fmt == "json":
        per = {k: {"c_cr": _nullable(r.c_cr), "omega_cr": _nullable(r.omega_cr),
                   "kind": r.kind.tolist(), "eta": _nullable(r.eta), "band": r.band.tolist(),
                   "mode": r.mode.tolist(), "k_bar": _nullable(r.k_bar), "psf": _nullable(r.psf),
                   "wave_speed": _nullable(r.wave_speed), "eta_star": _nullable(r.eta_star),
                   "positive_thrust": r.positive_thrust.tolist(),
                   **{o: None if getattr(r, o) is None else _nullable(getattr(r, o)) for o in OPTIONAL}}
               for k, r in results.items()}
        obj = {"gamma": rs[0].gamma.tolist(), "u_e": rs[0].u_e.tolist(), "beta": rs[0].beta}
        if len(per) == 1:
            obj.update(next(iter(per.values())))
            obj["mechanism"] = next(iter(per))
        else:
            obj.update(per)  # several mechanisms: one object per 'actuation/sensing/sign' 
        path.write_text(json.dumps(obj))
    elif fmt == "csv":
        cols = ("c_cr", "omega_cr", "kind", "band", "mode", "eta", "k_bar", "psf", "wave_speed",
                "eta_star", "positive_thrust") + OPTIONAL
        lines = ["actuation,sensing,sign,gamma,u_e," + ",".join(cols)]
        for r in rs:
            m = r.mechanism
            for i, g in enumerate(r.gamma):
                for j, u in enumerate(r.u_e):
                    vals = []
                    for c in cols:
                        if getattr(r, c) is None:  # not computed
                            vals.append("")
                            continue
                        v = getattr(r, c)[i, j]
                        if isinstance(v, (float, np.floating)):
                            vals.append("" if not np.isfinite(v) else repr(float(v)))
                        else:
                            vals.append(str(v.item() if hasattr(v, "item") else v))
                    lines.append(f"{m.actuation},{m.sensing},{m.sign},{g!r},{u!r}," + ",".join(vals))
        path.write_text("\n".join(lines) + "\n")
    elif fmt == "npz":
        buf = {}
        for k, r in results.items():
            for name, arr in _arrays(r).items():
                buf[f"{k.replace('/', '_').replace('+', 'plus').replace('-', 'minus')}__{name}"] = arr
        np.savez_compressed(path, **buf, kinds=np.array(KINDS))
    else:
        raise ValueError(f"format must be one of npz, csv, json, got {fmt!r}")


def _sha256(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


def _fname(key: str) -> str:
    return key.replace("/", "_").replace("+", "plus").replace("-", "minus") + ".npz"


def save_atlas(results: dict, folder, solver_version: str) -> Path:
    """Write the atlas folder: one npz per mechanism and manifest.json with checksums."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    files = {}
    for key, r in results.items():
        p = folder / _fname(key)
        p.write_bytes(to_npz_bytes(r))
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
    """Load and verify the atlas: {key: SweepResult}. Raises AtlasError on any mismatch."""
    if not isinstance(folder, (str, os.PathLike)):
        raise TypeError(f"folder must be a path, got {folder!r}")
    folder = Path(folder)
    try:
        manifest = json.loads((folder / "manifest.json").read_text())
    except (OSError, ValueError) as exc:
        why = exc.strerror if isinstance(exc, OSError) else f"not JSON ({exc})"
        raise AtlasError(f"cannot read the atlas manifest in {folder.name}: {why}") from None
    if not isinstance(manifest, dict) or manifest.get("format") != ATLAS_FORMAT \
            or manifest.get("version") not in READS_VERSIONS:
        got = manifest if not isinstance(manifest, dict) else \
            f"{manifest.get('format')!r} version {manifest.get('version')!r}"
        raise AtlasError(f"atlas format {got} is not {ATLAS_FORMAT!r} version "
                         f"{' or '.join(map(str, READS_VERSIONS))}")
    out = {}
    try:
        entries = [(str(key), Path(str(e["path"])).name, str(e["sha256"]))
                   for key, e in manifest["mechanisms"].items()]
    except (KeyError, TypeError, AttributeError):
        raise AtlasError("the atlas manifest is malformed (mechanisms, path or sha256 missing)") from None
    for key, name, sha in entries:
        if keys is not None and key not in keys:
            continue
        try:
            data = (folder / name).read_bytes()
        except OSError as exc:
            raise AtlasError(f"atlas file for {key} is missing: {exc.strerror}") from None
        if hashlib.sha256(data).hexdigest() != sha:
            raise AtlasError(f"atlas file for {key} fails its checksum (damaged or edited)")
        try:
            out[key] = from_npz_bytes(data)
        except Exception as exc:  # noqa: BLE001 - a manifest and file edited together
            raise AtlasError(f"atlas file for {key} cannot be read ({type(exc).__name__})") from None
    return out
