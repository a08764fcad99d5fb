"""Where the dashboard's numbers come from: the shipped atlas, or the solver, memoised on disk.

Every number is a solver result: the atlas (`solver.load_atlas`), a sweep at the
atlas' resolution (`solver.sweep`, for a non-default beta or a missing atlas), a
critical point with its waveform and loci (`solver.waveform`,
`solver.gain_loci`), the loci in u_e (shipped for the atlas' beta,
`solver.load_shipped_flow`, else `solver.atlas_flow_loci`) and the waveform of
an eigenpair (`solver.waveform_at`).  Results are memoised on disk by their
inputs as JSON (never pickle) in a diskcache under the app's cache folder.
"""
from __future__ import annotations

import json
import logging
import math
import os
import threading
import time
from collections import OrderedDict
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

import solver
from solver import codec
from solver.codec import number as _num
from solver.store import open_cache

from .query import Point

__all__ = ["Data", "Surface", "ATLAS_ENV", "CACHE_ENV", "LIMIT_ENV", "MEMO_LIMIT_MB", "default_cache_dir",
           "encode_sweep", "decode_sweep", "band_edges", "surface_grid", "STREAM_S", "BLOCK_COLUMNS",
           "critical", "gain_loci", "waveform_at", "sweep_columns", "end_body", "FIN_FIELDS", "simulate_at",
           "limit_cycle_at", "SIM_POINTS", "SIM_PERIODS"]

log = logging.getLogger("app")

ATLAS_ENV = "FLUTTER_ATLAS_DIR"  #: environment variable naming the atlas folder
CACHE_ENV = "FLUTTER_APP_CACHE_DIR"  #: environment variable naming the app's cache folder
LIMIT_ENV = "FLUTTER_APP_CACHE_LIMIT_MB"  #: environment variable: the memo's size limit in MiB
MEMO_LIMIT_MB = 1024  #: default size limit of the memo; beyond it the oldest entries are evicted
MEMO_VERSION = 3  #: bump when the meaning of a memoised value changes (3: surfaces at full resolution)
ATLAS_RETRY_S = 10.0  #: a missing atlas is looked for again after this many seconds
DECODED = 16  #: memo values kept decoded in the process (a point's loci take ms to decode, asked by 3 callbacks)
DECODED_MAX_CHARS = 2_000_000  #: ... if their stored text is shorter than this (a point's: ~0.1-0.3 MB)
SIM_POINTS = 21  #: points along the beam stored by the page's simulations (its 3D transient)
#: the page's simulations with a limit run this many periods 2 pi / Omega_cr (a few seconds; the
#: CLI's default t_end adds the growth time ln(1 / disturbance) / sigma, long near c_cr); the
#: linear law runs the solver's default (20 periods of the initial mode)
SIM_PERIODS = 40
STREAM_S = 1.0  #: a surface computed on demand is handed on, part done, at most this often
BLOCK_COLUMNS = 4  #: u_e columns swept at a time by a surface computed on demand


@dataclass(frozen=True, eq=False)
class Surface:
    """What the surface figures draw: the critical surfaces of one mechanism at one beta on a
    (gamma, u_e) grid, the atlas' or a sweep's solver.SweepResult itself.

    The result's fields are read through (`s.c_cr` is `s.result.c_cr`: arrays [i, j] for
    gamma[i], u_e[j], NaN where undefined; see solver.SweepResult), with the array types the
    figures take (`of`); key names the mechanism ('actuation/sensing/sign') and bc its c = 0
    beam ('pinned' for moment laws, 'cantilever' for angle laws).
    """

    result: solver.SweepResult

    #: the result's arrays and the types they are read as (the optional ones may be None)
    TYPES = {"gamma": float, "u_e": float, "c_cr": float, "omega_cr": float, "kind": str, "band": int,
             "mode": str, "eta": float, "psf": float, "positive_thrust": bool, "thrust_te": float,
             "eta_te": float, "truncation_sensitive": bool}

    @classmethod
    def of(cls, r: solver.SweepResult) -> "Surface":
        typed = {k: None if getattr(r, k) is None else np.asarray(getattr(r, k)).astype(t, copy=False)
                 for k, t in cls.TYPES.items()}
        return cls(replace(r, beta=float(r.beta), **typed))

    @property
    def key(self) -> str:
        return self.result.mechanism.key

    @property
    def bc(self) -> str:
        return self.result.mechanism.law.bc

    def __getattr__(self, name):  # the result's fields (called only for names not found above)
        if name == "result" or name.startswith("__"):
            raise AttributeError(name)
        return getattr(self.result, name)


def default_cache_dir() -> Path:
    env = os.environ.get(CACHE_ENV)
    return Path(env) if env else Path.home() / ".cache" / "beam-flutter-app"


def band_edges(bc: str, end=None) -> list[float]:
    """Omega_j of the c = 0 beam at u_e = 0 (band j = (Omega_{j-1}, Omega_j]), with the end body
    `end` (solver.EndBody or None), from the solver."""
    if bc == "pinned":
        return [float(w) for w in solver.natural_frequencies("pinned", 11, end)]
    return [0.0] + [float(w) for w in solver.natural_frequencies("cantilever", 10, end)]


def end_body(end) -> solver.EndBody | None:
    """The end body of (mu, j, phi): None for (0, 0, 0), the study's free end."""
    mu, j, phi = (float(v) for v in end)
    return None if mu == j == phi == 0.0 else solver.EndBody(mu, j, phi)


def _with_end(name: tuple, end) -> tuple:
    """A memo name with the end body (mu, j, phi) after it; as it was for the study's free end."""
    return name + (() if end_body(end) is None else tuple(float(v) for v in end))


def surface_grid(mech: solver.Mechanism):
    """(gamma, u_e) of the shipped atlas for the mechanism (full resolution)."""
    return solver.atlas_grid(mech.actuation, mech.sensing)


#: the onset-waveform metrics of a point as numbers (the codec's sweep metrics and trailing-edge
#: fields), then positive_thrust (a flag, defined only for flutter)
_NUMBERS = tuple(k for k in codec.METRICS + codec.OPTIONAL if k not in ("positive_thrust", "truncation_sensitive"))
METRICS = _NUMBERS + ("positive_thrust",)


def encode_sweep(r: solver.SweepResult) -> dict:
    """A SweepResult as the codec's JSON-able payload (the memo's surfaces)."""
    return codec.encode(r)


def decode_sweep(d: dict) -> solver.SweepResult:
    """The SweepResult of encode_sweep; solver.CodecError if d is not one."""
    return codec.decode("SweepResult", d)


#: a waveform's fields a point with an end body shows beside the metrics (docs/model.md section 8:
#: the actuator's mean power at the joint and the relative residual of the energy balance)
FIN_FIELDS = ("actuator_power", "energy_residual")


def _point_from_critical(cp: solver.CriticalPoint, wf) -> dict:
    """The point's critical values: the codec's CriticalPoint payload with the waveform metrics
    (and the energy balance's fields, FIN_FIELDS, with the waveform's message as `wave_message`)."""
    metrics = codec.encode(wf) if wf is not None else {}
    return {**codec.encode(cp), **{k: metrics.get(k) for k in METRICS + FIN_FIELDS},
            "wave_message": metrics.get("message") or "", "source": "solver"}


class Data:
    """Atlas access and memoised solver calls for one app (thread- and fork-safe)."""

    def __init__(self, atlas: str | Path | None = None, cache_dir: str | Path | None = None,
                 memo_limit_mb: float | None = None):
        env = os.environ.get(ATLAS_ENV)
        self.atlas_path = Path(atlas) if atlas else (Path(env) if env else None)
        self.cache_dir = Path(cache_dir) if cache_dir else default_cache_dir()
        self.cache_dir.mkdir(parents=True, exist_ok=True, mode=0o700)
        given, what = ((memo_limit_mb, "memo_limit_mb") if memo_limit_mb is not None
                       else (os.environ.get(LIMIT_ENV) or MEMO_LIMIT_MB, f"${LIMIT_ENV}"))
        try:
            limit = float(given)
        except (TypeError, ValueError):
            limit = float("nan")
        if not (math.isfinite(limit) and limit > 0):
            raise ValueError(f"{what} must be a positive number of MiB, got {given!r}")
        self.memo_limit = int(limit * 2 ** 20)
        self._memo = None
        self._discarded: set[str] = set()  # keys of damaged entries not yet reported
        self._atlas: dict | None = None
        self._records: dict = {}  # id(SweepResult) -> (SweepResult, Surface): one record per surface
        self._atlas_error = ""
        self._atlas_checked = -1e9
        self._flow: tuple | None = None  # (beta, payload) of the shipped loci in u_e, once loaded
        self._lock = threading.Lock()
        self._decoded: OrderedDict = OrderedDict()  # memo key -> (stored text, its value)
        self._decoded_lock = threading.Lock()

    # --- memo (JSON values in a diskcache) ---------------------------------
    def memo(self):
        if self._memo is None:
            self._memo = open_cache(self.cache_dir / "memo", self.memo_limit, cull_limit=0)
        return self._memo

    def _memo_key(self, *parts) -> str:
        return json.dumps(["app", MEMO_VERSION, solver.__version__, *parts])

    def memo_get(self, *parts):
        """The memoised value, or None if there is none; a damaged entry is discarded (and
        `discarded(*parts)` says so once).  The last DECODED values under DECODED_MAX_CHARS are
        kept decoded while their stored text is unchanged: the same object is returned again
        (read-only)."""
        key = self._memo_key(*parts)
        try:
            raw = self.memo().get(key)
            if raw is None:
                return None
            with self._decoded_lock:
                hit = self._decoded.get(key)
                if hit is not None and hit[0] == raw:
                    self._decoded.move_to_end(key)
                    return hit[1]
            value = json.loads(raw)
            if len(raw) > DECODED_MAX_CHARS:
                return value
            with self._decoded_lock:
                self._decoded[key] = (raw, value)
                while len(self._decoded) > DECODED:
                    self._decoded.popitem(last=False)
            return value
        except Exception as exc:  # noqa: BLE001 - a damaged entry is recomputed
            log.warning("damaged memo entry %s discarded (%s)", key, type(exc).__name__)
            self._discarded.add(key)
            try:
                self.memo().delete(key)
            except Exception:  # noqa: BLE001
                pass
            return None

    def discarded(self, *parts) -> bool:
        """Whether memo_get found the entry damaged and discarded it (reported once)."""
        key = self._memo_key(*parts)
        found = key in self._discarded
        self._discarded.discard(key)
        return found

    def memo_set(self, value, *parts):
        """Memoise value and return it; past the size limit the oldest entries are evicted (only as
        many as needed); a failed write (disk full, damaged cache) is logged and the value is
        still returned."""
        key = self._memo_key(*parts)
        try:
            memo = self.memo()
            memo.set(key, json.dumps(value))
            while memo.volume() > self.memo_limit:  # oldest first (insertion order), never key
                old = next((k for k in memo if k != key), None)
                if old is None:
                    break
                memo.delete(old)
        except Exception as exc:  # noqa: BLE001
            log.warning("could not memoise %s (%s)", parts[0], exc)
        return value

    # --- the atlas ----------------------------------------------------------
    def atlas(self) -> tuple[dict | None, str]:
        """({key: SweepResult} or None, message); a missing atlas is retried now and then."""
        with self._lock:
            if self._atlas is None and time.monotonic() - self._atlas_checked > ATLAS_RETRY_S:
                self._atlas_checked = time.monotonic()
                try:
                    self._atlas = (solver.load_atlas(self.atlas_path) if self.atlas_path
                                   else solver.load_shipped_atlas())
                    self._atlas_error = ""
                except solver.AtlasError as exc:
                    self._atlas_error = (f"The precomputed atlas is not available ({exc}); "
                                         "surfaces are computed instead (at its resolution).")
            return self._atlas, self._atlas_error

    def atlas_surface(self, key: str, beta: float, end=(0.0, 0.0, 0.0)):
        """The atlas' SweepResult of the mechanism at beta, or None (not in it, or an end body
        other than the study's free end: the atlas has none)."""
        atlas, _ = self.atlas()
        if end_body(end) is not None or atlas is None or key not in atlas or atlas[key].beta != beta:
            return None
        return atlas[key]

    def _record(self, r: solver.SweepResult) -> Surface:
        got = self._records.get(id(r))
        if got is None or got[0] is not r:
            got = self._records[id(r)] = (r, Surface.of(r))
        return got[1]

    @staticmethod
    def surface_memo(key: str, beta: float, end=(0.0, 0.0, 0.0)) -> tuple:
        """The memo's name of a surface: ('surface', key, beta), and (mu, j, phi) with an end body."""
        return _with_end(("surface", key, beta), end)

    def surface(self, key: str, beta: float, end=(0.0, 0.0, 0.0)) -> tuple[Surface | None, str]:
        """(Surface, source) from the atlas ('atlas') or the memo ('computed'), else (None, '');
        end: (mu, j, phi) of the end body (the atlas only at (0, 0, 0)).  The atlas' records are
        made once (the same object on every call)."""
        r = self.atlas_surface(key, beta, end)
        if r is not None:
            return self._record(r), "atlas"
        d = self.memo_get(*self.surface_memo(key, beta, end))
        if d is not None:
            try:
                return Surface.of(decode_sweep(d)), "computed"
            except (KeyError, ValueError, TypeError):  # CodecError is a ValueError
                pass
        return None, ""

    def surface_grid(self, mech: solver.Mechanism):
        """(gamma, u_e) of a surface computed on demand: the grid of the atlas served for the
        mechanism's law (its resolution: the shipped atlas' unless another one is served), else
        the shipped atlas' grid (surface_grid)."""
        atlas, _ = self.atlas()
        law = next((r for r in (atlas or {}).values() if r.mechanism.law == mech.law), None)
        return (law.gamma, law.u_e) if law is not None else surface_grid(mech)

    def compute_surface(self, key: str, beta: float, progress=None, partial=None,
                        end=(0.0, 0.0, 0.0)) -> Surface:
        """Sweep at the atlas' resolution (surface_grid), BLOCK_COLUMNS u_e columns at a time (the
        engine's unit: every gamma at once), with the end body end = (mu, j, phi); progress(done,
        total) after each block and partial(Surface of the columns done so far) after the first
        block, then at most every STREAM_S seconds; memoised (surface_memo)."""
        mech, body = solver.Mechanism.parse(key), end_body(end)
        gamma, u_e = self.surface_grid(mech)
        parts, shown = [], -math.inf  # the first block is handed on at once
        for j in range(0, len(u_e), BLOCK_COLUMNS):
            parts.append(sweep_columns(mech, gamma, u_e[j:j + BLOCK_COLUMNS], beta, body))
            done = min(j + BLOCK_COLUMNS, len(u_e))
            if progress:
                progress(done, len(u_e))
            if partial and done < len(u_e) and time.monotonic() - shown >= STREAM_S:
                partial(Surface.of(solver.concat_columns(parts)))
                shown = time.monotonic()
        r = solver.concat_columns(parts)
        self.memo_set(encode_sweep(r), *self.surface_memo(key, beta, end))
        return Surface.of(r)

    def atlas_point(self, p: Point) -> dict | None:
        """The atlas values at the point if it is a node of the atlas grid, else None."""
        r = self.atlas_surface(p.key, p.beta, (p.mu, p.j, p.phi))
        if r is None:
            return None
        i = np.nonzero(np.abs(r.gamma - p.gamma) < 1e-9)[0]
        j = np.nonzero(np.abs(r.u_e - p.u_e) < 1e-9)[0]
        if not len(i) or not len(j):
            return None
        i, j = int(i[0]), int(j[0])
        m, band, kind = r.mechanism, int(r.band[i, j]), str(r.kind[i, j])
        cp = solver.CriticalPoint(m.actuation, m.sensing, m.sign, float(r.gamma[i]), float(r.u_e[j]), r.beta,
                                  float(r.c_cr[i, j]), float(r.omega_cr[i, j]), kind, band if band > 0 else None,
                                  str(r.mode[i, j]) or None, r.branches, "neutral")  # the sweep's method
        d = {**codec.encode(cp), "source": "atlas",
             "positive_thrust": bool(r.positive_thrust[i, j]) if kind == "flutter" else None,
             "truncation_sensitive": (None if r.truncation_sensitive is None
                                      else bool(r.truncation_sensitive[i, j]))}
        for k in _NUMBERS:  # None where the atlas does not carry it (format version 1)
            v = getattr(r, k)
            d[k] = None if v is None else _num(v[i, j])
        return d

    # --- a point: critical point, waveform metrics, gain loci --------------
    def point(self, p: Point) -> dict | None:
        """The memoised critical point and gain loci of p (compute_point's), or None."""
        return self.memo_get("point", *p.memo)

    def compute_point(self, p: Point, progress=None) -> dict:
        """The critical point of p with its waveform metrics and the gain loci (memoised);
        progress(done, 2) after each of the two solver calls."""
        if progress:
            progress(0, 2)
        cp, wf = critical(p)
        if progress:
            progress(1, 2)
        loci, crossings = gain_loci(p)
        if progress:
            progress(2, 2)
        out = {"critical": _point_from_critical(cp, wf), **codec.encode_loci(loci, crossings, "c")}
        return self.memo_set(out, "point", *p.memo)

    # --- loci in u_e at c = 0 ------------------------------------------------
    def shipped_flow(self) -> tuple | None:
        """(beta, {bc: loci payload}) of the shipped loci in u_e (precomputed/flow), loaded and
        verified once; None (logged once) if they are missing or damaged: then computed."""
        with self._lock:
            if self._flow is None:
                try:
                    beta, flow = solver.load_shipped_flow()
                    self._flow = (beta, {bc: codec.encode_loci(*lx, "u_e") for bc, lx in flow.items()})
                except solver.AtlasError as exc:
                    log.warning("the shipped loci in u_e are not available (%s); they are computed", exc)
                    self._flow = (None, None)
            return self._flow if self._flow[0] is not None else None

    def flow(self, beta: float, end=(0.0, 0.0, 0.0)) -> dict | None:
        """The loci in u_e at c = 0 of both beams at beta with the end body end = (mu, j, phi):
        shipped (the study's beam at the shipped beta), memoised, or None."""
        shipped = self.shipped_flow() if end_body(end) is None else None
        if shipped is not None and shipped[0] == beta:
            return shipped[1]
        return self.memo_get(*_with_end(("flow", beta), end))

    def compute_flow(self, beta: float, progress=None, end=(0.0, 0.0, 0.0)) -> dict:
        """solver.atlas_flow_loci(beta, end=...) as loci payloads {bc: ...}, memoised."""
        loci = solver.atlas_flow_loci(beta, progress, end=end_body(end))
        out = {bc: codec.encode_loci(*lx, "u_e") for bc, lx in loci.items()}
        return self.memo_set(out, *_with_end(("flow", beta), end))

    def flow_waveform(self, bc: str, p: Point, omega: complex):
        """The waveform of an eigenpair of the loci in u_e (c = 0) at p's u_e: moment actuation
        for the pinned-free beam, angle actuation for the cantilever (p's sensing and gamma play
        no part at c = 0), with p's end body (the loci's)."""
        act = {"pinned": "moment", "cantilever": "angle"}[bc]
        return waveform_at(p, omega, 0.0, solver.Law(act, p.mechanism.sensing))

    # --- a simulation at a point (the simulate card, app.simulate) ---------------
    def simulation(self, p: Point, c_ratio: float, limit: float | None) -> dict | None:
        """The memoised simulation of p at c = c_ratio c_cr with the command saturated at limit
        (None: the linear law): compute_simulation's payload, or None."""
        return self.memo_get("simulate", *p.memo, c_ratio, limit)

    def compute_simulation(self, p: Point, c_ratio: float, limit: float | None, progress=None) -> dict:
        """solver.simulate at p (simulate_at) and, with a limit, solver.limit_cycle (limit_cycle_at)
        at c = c_ratio c_cr, memoised as {"c_cr", "simulation", "limit_cycle", "message"}: the
        records' codec payloads (None where there is none: `message` says why); progress(tau,
        t_end) as the simulation advances."""
        cp, _ = critical(p)
        out = {"c_cr": cp.c_cr, "simulation": None, "limit_cycle": None, "message": ""}
        if not cp.success or not cp.c_cr:
            out["message"] = (f"no critical gain at this point ({cp.kind}{': ' + cp.message if cp.message else ''}): "
                              "c / c_cr needs one")
            return self.memo_set(out, "simulate", *p.memo, c_ratio, limit)
        c = c_ratio * cp.c_cr
        t_end = None if limit is None or not cp.omega_cr else SIM_PERIODS * 2 * math.pi / cp.omega_cr
        try:
            out["simulation"] = codec.encode(simulate_at(p, c, limit, t_end, progress))
            if limit is not None:
                out["limit_cycle"] = codec.encode(limit_cycle_at(p, c, limit))
        except ValueError as exc:  # e.g. angle actuation with c ds/dh >= 1: no unique command
            out["message"] = f"cannot simulate here: {exc}"
        return self.memo_set(out, "simulate", *p.memo, c_ratio, limit)

    # --- an eigenpair on a locus -----------------------------------------------
    def waveform(self, p: Point, omega: complex, c: float):
        """The waveform of the eigenpair (omega, c) of p's law."""
        return waveform_at(p, omega, c)


# --- solver calls: the one place where a point of the page becomes the solver's arguments ------

def critical(p: Point):
    """(CriticalPoint, Waveform or None) of p: solver.waveform."""
    return solver.waveform(p.mechanism, p.gamma, p.u_e, p.beta, end=p.end)


def gain_loci(p: Point):
    """(loci, crossings) of p as c grows: solver.gain_loci."""
    return solver.gain_loci(p.mechanism, p.gamma, p.u_e, beta=p.beta, end=p.end)


def waveform_at(p: Point, omega: complex, c: float, law: solver.Law | None = None):
    """The Waveform of the eigenpair (omega, c) at p of p's law (or of `law`): solver.waveform_at."""
    return solver.waveform_at(law or p.mechanism.law, p.gamma, p.u_e, omega, c, p.beta, end=p.end)


def sweep_columns(mech: solver.Mechanism, gamma, u_e, beta: float, end=None) -> solver.SweepResult:
    """The critical surfaces of mech on gamma x u_e at beta with the end body `end`
    (solver.EndBody or None): solver.sweep."""
    return solver.sweep([mech], gamma, u_e, beta, end=end)[mech.key]


def simulate_at(p: Point, c: float, limit: float | None, t_end: float | None = None, progress=None):
    """The Simulation of p at gain c with the command saturated at limit (None: the linear law),
    SIM_POINTS points along the beam: solver.simulate."""
    return solver.simulate(p.mechanism.law, p.gamma, p.u_e, c, math.inf if limit is None else limit, t_end,
                           p.beta, p.mu, p.j, p.phi, points=SIM_POINTS, progress=progress)


def limit_cycle_at(p: Point, c: float, limit: float):
    """The harmonic balance's LimitCycle of p at gain c and saturation level limit: solver.limit_cycle."""
    return solver.limit_cycle(p.mechanism, p.gamma, p.u_e, limit, c=c, beta=p.beta, end=p.end)
