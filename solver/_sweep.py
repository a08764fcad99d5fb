"""Vectorised sweeps of the critical point over a (gamma, u_e) grid (critical surfaces).

For each u_e the characteristic roots on the omega scan grid are computed once
and shared by every gamma, law and sign.  The neutral condition
Im(D_a conj(D_b)) = 0 is scanned for all gamma at once, the smallest-|c|
candidate of each sign polished by a vectorised bracketing solve, its
crossing direction checked, and its eigenvalue followed back to c = 0 in
lock-step for all points to check it comes from a considered branch (and to
label its mode).  Any point where one of these steps is not clean falls back
to the per-point `critical(method="neutral")`, so a sweep is exactly as right
as the per-point result; the number of fallbacks is reported.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._critical import (_band, _in_scope, _origin, _scan_grid, _start_spectrum, _tracer, critical,
                        gain_bound)
from ._det import _static_weights, weights
from ._lockstep import follow_back as _follow_back, gain as _gain, pointwise as _pointwise, rows as _rows
from ._laws import BETA_REF, Law, Mechanism, check_beta, check_branches, check_gamma, check_law, check_u_e
from ._spectrum import mode_label, natural_frequencies
from ._truncation import branches_k2, sensitive
from ._waveform import onset_metrics

__all__ = ["SweepResult", "sweep_column", "sweep", "check_sweep"]

NPOLISH = 6  #: interval candidates polished per point (more fall back to the per-point method)
FIELDS = ("c_cr", "omega_cr", "band", "eta", "k_bar", "psf", "wave_speed", "eta_star",
          "positive_thrust", "thrust_te", "power_te", "eta_te")


@dataclass(frozen=True)
class SweepResult:
    """Critical surfaces of one mechanism: arrays indexed [i, j] for gamma[i], u_e[j].

    c_cr (signed), omega_cr, kind ('flutter', 'divergence',
    'unstable_without_feedback', 'none', 'failed'), band (0 where undefined),
    mode, and the onset-waveform metrics eta, k_bar, psf, wave_speed, eta_star
    (NaN where undefined) and positive_thrust.  fallbacks counts the points
    computed by the per-point method.  thrust_te, power_te, eta_te: the
    trailing-edge metrics (see Waveform; NaN where undefined);
    truncation_sensitive: the critical point changes with two more branches
    (see solver.truncation_check).  Each of these four is None when it was not
    computed (an atlas of format version 1; a sweep without truncation=True).
    """

    mechanism: Mechanism
    gamma: np.ndarray
    u_e: np.ndarray
    beta: float
    branches: int
    c_cr: np.ndarray
    omega_cr: np.ndarray
    kind: np.ndarray
    band: np.ndarray
    mode: np.ndarray
    eta: np.ndarray
    k_bar: np.ndarray
    psf: np.ndarray
    wave_speed: np.ndarray
    eta_star: np.ndarray
    positive_thrust: np.ndarray
    fallbacks: int
    thrust_te: np.ndarray | None = None
    power_te: np.ndarray | None = None
    eta_te: np.ndarray | None = None
    truncation_sensitive: np.ndarray | None = None


# --- vectorised pieces -------------------------------------------------------

def _polish(lo, hi, gamma, law, u_e, beta, iters=60):
    """Root of H = Im(D_a conj(D_b)) in [lo, hi] for every point (Illinois method)."""
    H = lambda w: (lambda d: (d[0] * np.conj(d[1])).imag)(_pointwise(w, gamma, law, u_e, beta))
    a, b = lo.copy(), hi.copy()
    fa, fb = H(a), H(b)
    side = np.zeros(a.shape, dtype=int)
    for _ in range(iters):
        with np.errstate(divide="ignore", invalid="ignore"):
            x = (a * fb - b * fa) / (fb - fa)
        x = np.where(np.isfinite(x) & (x > np.minimum(a, b)) & (x < np.maximum(a, b)), x, 0.5 * (a + b))
        fx = H(x)
        left = np.sign(fx) == np.sign(fa)
        # replace the endpoint with the same sign; halve the other's value if it stays twice
        a = np.where(left, x, a)
        fa_new = np.where(left, fx, fa)
        fb = np.where(left & (side == 1), 0.5 * fb, fb)
        b = np.where(~left, x, b)
        fb = np.where(~left, fx, fb)
        fa = np.where(~left & (side == -1), 0.5 * fa_new, fa_new)
        side = np.where(left, 1, -1)
        if np.all(np.abs(b - a) <= 1e-13 * (1 + np.abs(x))):
            break
    return x


# --- one u_e column for one law, all gamma, both signs ---------------------------

def sweep_column(law: Law, gamma: np.ndarray, u_e: float, beta: float = BETA_REF,
                 branches: int | None = None, signs=("+", "-")):
    """Critical points of `law` at every gamma for one u_e: {sign: dict of arrays}."""
    branches = check_branches(branches, law)
    if not u_e > 0:
        raise ValueError(f"u_e must be > 0 in a sweep (no stable state without flow), got {u_e!r}")
    gamma = np.asarray(gamma, dtype=float)
    ng = len(gamma)
    nat = natural_frequencies(law.bc, 11)
    scale = max(10.0, nat[-1] / 20)
    bound = gain_bound(law)
    in_scope = _in_scope(law.bc, branches)
    spec = _start_spectrum(law, u_e, beta, branches)
    res = {}

    def empty():
        d = {k: np.full(ng, np.nan) for k in FIELDS}
        d["band"] = np.zeros(ng, dtype=int)
        d["positive_thrust"] = np.zeros(ng, dtype=bool)
        d["kind"] = np.full(ng, "none", dtype="<U26")
        d["mode"] = np.full(ng, "", dtype="<U16")
        d["fallback"] = np.zeros(ng, dtype=bool)
        return d

    unstable = [s for s in spec if s[0].imag < -1e-9 * (1 + abs(s[0]))]
    if unstable or not all(s[2] for s in spec):
        for sg in signs:
            d = empty()
            if unstable:
                w, lab, _ = min(unstable, key=lambda s: s[0].imag)
                d["c_cr"][:] = 0.0
                d["omega_cr"][:] = abs(w.real)
                d["kind"][:] = "unstable_without_feedback"
                d["mode"][:] = mode_label(lab)
            else:
                d["kind"][:] = "failed"
            res[sg] = d
        return res

    grid = _scan_grid(law, branches)
    z, W, _ = weights(grid, u_e, beta)
    a, b = _rows(z[None], law, gamma[:, None])
    Da = (a * W[None]).sum(-1)
    Db = (b * W[None]).sum(-1)
    H = (Da * np.conj(Db)).imag
    with np.errstate(divide="ignore", invalid="ignore"):
        cw = Da / Db
    change = np.sign(H[:, 1:]) != np.sign(H[:, :-1])
    with np.errstate(divide="ignore", invalid="ignore"):
        t = H[:, :-1] / (H[:, :-1] - H[:, 1:])
        c_est = (1 - t) * cw[:, :-1].real + t * cw[:, 1:].real
    c_est = np.where(change & np.isfinite(c_est), c_est, np.nan)

    # the omega = 0 neutral point per gamma: c_div and the direction kappa = Im c'(0)
    hs = np.array([1e-3, 2e-3])
    cs = _gain(np.repeat(hs, ng), np.tile(gamma, 2), law, u_e, beta).reshape(2, ng)
    kappa = (4 * cs[0].imag / hs[0] - cs[1].imag / hs[1]) / 3
    if law.actuation == "moment" and law.sensing == "curvature":
        c_div = (4 * cs[0].real - cs[1].real) / 3
    else:
        k = 1j * u_e
        Ws = _static_weights(u_e)
        q = law.q
        b_st = np.stack([np.full(ng, 1.0 if q == 0 else 0.0),
                         np.full(ng, {0: 1.0, 1: 1.0, 2: 0.0}[q]) * (gamma if q == 0 else 1.0),
                         k ** q * np.exp(k * gamma), (-k) ** q * np.exp(-k * gamma)], axis=-1)
        a_st = np.array([1.0 if law.p == 0 else 0.0, 1.0 if law.p == 1 else 0.0, k ** law.p,
                         (-k) ** law.p])
        da0, db0 = (a_st * Ws).sum(), (b_st * Ws).sum(-1)
        with np.errstate(divide="ignore", invalid="ignore"):
            c_div = (da0 / db0).real
        c_div = np.where(np.abs(c_div) < 1e-12, 0.0, c_div)

    for sg in signs:
        s = 1 if sg == "+" else -1
        d = empty()
        ce = np.where((s * c_est > 0) & (np.abs(c_est) <= 1.5 * bound), np.abs(c_est), np.inf)
        order_fl = np.argsort(ce, axis=1)[:, :NPOLISH]
        # polish the NPOLISH best interval candidates of every gamma
        rows = np.repeat(np.arange(ng), NPOLISH)
        cols = order_fl.reshape(-1)
        valid = np.isfinite(ce[rows, cols])
        x = np.full(rows.shape, np.nan)
        if valid.any():
            r, cidx = rows[valid], cols[valid]
            x[valid] = _polish(grid[cidx], grid[cidx + 1], gamma[r], law, u_e, beta)
        with np.errstate(invalid="ignore"):
            cp = np.where(valid, _gain(np.nan_to_num(x, nan=1.0), gamma[rows], law, u_e, beta).real, np.nan)
        cp = np.where(valid & (s * cp > 0) & (np.abs(cp) <= bound), np.abs(cp), np.inf).reshape(ng, -1)
        xs = x.reshape(ng, -1)
        # divergence candidate at omega = 0
        div_ok = np.isfinite(c_div) & ((c_div == 0) | (np.sign(c_div) == s)) & (np.abs(c_div) <= bound)
        c_dv = np.where(div_ok, np.abs(c_div), np.inf)
        # the rigid rotation at c_div = 0 either diverges at once or is stabilised
        imm = div_ok & (c_dv == 0) & (s * kappa > 0)
        c_dv = np.where(div_ok & (c_dv == 0) & ~imm, np.inf, c_dv)
        d["c_cr"][imm], d["omega_cr"][imm] = 0.0, 0.0
        d["kind"][imm], d["mode"][imm] = "divergence", "0"
        # candidates of each point in order of |c|: column 0 is the divergence point
        C = np.concatenate([c_dv[:, None], cp], axis=1)
        Wc = np.concatenate([np.zeros((ng, 1)), np.nan_to_num(xs)], axis=1)
        order = np.argsort(C, axis=1, kind="stable")
        C = np.take_along_axis(C, order, axis=1)
        Wc = np.take_along_axis(Wc, order, axis=1)
        is_div = order == 0
        fallback = np.zeros(ng, dtype=bool)
        labels_from_tracer = {}
        open_ = ~imm
        for r in range(C.shape[1]):
            cur = open_ & np.isfinite(C[:, r])
            idx = np.nonzero(cur)[0]
            if not len(idx):
                break
            wc, cc, dv = Wc[idx, r], C[idx, r], is_div[idx, r]
            hx = 1e-6 * (1 + wc)
            gg = _gain(np.concatenate([wc - hx, wc + hx]), np.concatenate([gamma[idx]] * 2),
                       law, u_e, beta)
            with np.errstate(all="ignore"):
                dg = (gg[len(idx):] - gg[:len(idx)]) / (2 * hx)
                sense = np.where(dv, np.where(s * kappa[idx] > 0, -1, 1),
                                 np.where(s * (1 / dg).imag < 0, -1, 1))
            w_start = np.where(dv, 0j, wc + 0j)
            w_end, ok = _follow_back(w_start, s * cc, gamma[idx], law, u_e, beta, scale, steps=8)
            if not ok.all():  # finer steps where the coarse pass was not clean
                redo = ~ok
                w_end[redo], ok[redo] = _follow_back(w_start[redo], s * cc[redo], gamma[idx][redo],
                                                     law, u_e, beta, scale, steps=32)
            for n in np.nonzero(~ok)[0]:  # an axis meeting on the way: the full tracer decides
                tr = _tracer(law, float(gamma[idx[n]]), u_e, beta, bound)
                lab, good, _ = _origin(tr, complex(w_start[n]), float(s * cc[n]), spec, bound / 100)
                if good:
                    labels_from_tracer[idx[n]] = lab
                    ok[n] = True
            for n, k_ in enumerate(idx):
                if not ok[n]:
                    fallback[k_], open_[k_] = True, False
                    continue
                if k_ in labels_from_tracer:
                    lab = labels_from_tracer.pop(k_)
                    if not in_scope(lab):
                        continue
                else:
                    dist = [abs(t_[0] - w_end[n]) for t_ in spec]
                    m = int(np.argmin(dist))
                    if dist[m] > 1e-6 * (scale + abs(w_end[n])) or not in_scope(spec[m][1]):
                        continue  # from a higher branch: outside the model, try the next candidate
                    lab = spec[m][1]
                open_[k_] = False
                if sense[n] > 0:  # a considered branch re-stabilising first: inconsistent
                    fallback[k_] = True
                    continue
                d["c_cr"][k_] = s * cc[n]
                d["omega_cr"][k_] = 0.0 if dv[n] else wc[n]
                d["kind"][k_] = "divergence" if dv[n] else "flutter"
                d["mode"][k_] = mode_label(lab)
        # more interval candidates than were polished: let the per-point method decide
        many = np.isfinite(ce[np.arange(ng), order_fl[:, -1]]) if ce.shape[1] else np.zeros(ng, bool)
        fallback |= open_ & many
        none = open_ & ~fallback
        d["kind"][none] = "none"
        for k_ in np.nonzero(fallback)[0]:
            r = critical(Mechanism(law.actuation, law.sensing, sg), float(gamma[k_]), u_e, beta,
                         branches)
            d["kind"][k_] = r.kind if r.success else "failed"
            d["c_cr"][k_] = np.nan if r.c_cr is None else r.c_cr
            d["omega_cr"][k_] = np.nan if r.omega_cr is None else r.omega_cr
            d["mode"][k_] = r.mode or ""
        d["fallback"] = fallback
        fl = d["kind"] == "flutter"
        d["band"][fl] = [_band(law.bc, w) for w in d["omega_cr"][fl]]
        met = onset_metrics(law, gamma[fl], u_e, beta, d["omega_cr"][fl], d["c_cr"][fl])
        for key, val in met.items():
            d[key][fl] = val
        res[sg] = d
    return res


def check_sweep(mechanisms, gamma, u_e, beta, branches):
    """Validated (mechanisms, gamma, u_e, beta) of a sweep; ValueError/TypeError naming the input."""
    values = lambda v: np.atleast_1d(np.asarray(v, dtype=object))  # ragged input too
    gamma = np.array([check_gamma(g) for g in values(gamma)], dtype=float)
    u_e = np.array([check_u_e(u) for u in values(u_e)], dtype=float)
    if np.any(u_e == 0):
        raise ValueError("u_e must be > 0 in a sweep (no stable state without flow)")
    if not len(gamma) or not len(u_e):
        raise ValueError(f"gamma and u_e must each have at least one value, got {len(gamma)} and {len(u_e)}")
    beta = check_beta(beta)
    try:
        mechanisms = [check_law(m, Mechanism, "each of mechanisms") for m in mechanisms]
    except TypeError as exc:
        raise TypeError(f"mechanisms must be a list of solver.Mechanism: {exc}") from None
    for m in mechanisms:
        check_branches(branches, m.law)
    return mechanisms, gamma, u_e, beta


def sweep(mechanisms, gamma, u_e, beta: float = BETA_REF, branches: int | None = None,
          progress=None, truncation: bool = False) -> dict:
    """Critical surfaces of each mechanism on the grid gamma x u_e: {key: SweepResult}.

    Mechanisms of one law share all work. `progress(done, total)` is called after
    each u_e column.  truncation: also sweep with two more branches (capped, see
    solver.truncation_check) and fill truncation_sensitive (about twice the
    time).  Runs in this process; see solver.atlas for parallel runs.
    """
    mechanisms, gamma, u_e, beta = check_sweep(mechanisms, gamma, u_e, beta, branches)
    if not isinstance(truncation, (bool, np.bool_)):
        raise TypeError(f"truncation must be True or False, got {truncation!r}")
    laws = {}
    for m in mechanisms:
        laws.setdefault(m.law, []).append(m.sign)
    k2 = {law: branches_k2(check_branches(branches, law)) if truncation else None for law in laws}
    total = sum(len(u_e) * (1 + (k2[law] is not None)) for law in laws)
    done = 0
    cols = {m.key: [] for m in mechanisms}
    for law, signs in laws.items():
        for u in u_e:
            col = sweep_column(law, gamma, float(u), beta, branches, tuple(signs))
            done += 1
            if k2[law] is not None:
                check = sweep_column(law, gamma, float(u), beta, k2[law], tuple(signs))
                for sg in signs:
                    a, b = col[sg], check[sg]
                    a["truncation_sensitive"] = sensitive(a["kind"], a["mode"], a["c_cr"],
                                                          b["kind"], b["mode"], b["c_cr"])
                done += 1
            for sg in signs:
                cols[Mechanism(law.actuation, law.sensing, sg).key].append(col[sg])
            if progress:
                progress(done, total)
    out = {}
    for m in mechanisms:
        c = cols[m.key]
        stack = lambda k: np.stack([x[k] for x in c], axis=1) if k in c[0] else None
        out[m.key] = SweepResult(m, gamma, u_e, beta, check_branches(branches, m.law),
                                 stack("c_cr"), stack("omega_cr"), stack("kind"), stack("band"),
                                 stack("mode"), stack("eta"), stack("k_bar"), stack("psf"),
                                 stack("wave_speed"), stack("eta_star"), stack("positive_thrust"),
                                 int(sum(x["fallback"].sum() for x in c)), stack("thrust_te"),
                                 stack("power_te"), stack("eta_te"), stack("truncation_sensitive"))
    return out
