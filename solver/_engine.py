"""The neutral method: the one engine behind `critical`, `sweep`, the atlas and the app.

For one law and one u_e, at any number of sensor positions gamma at once (one for
`critical`, a grid column for `sweep`):

1. scan: the sign changes of H = Im(D_a conj(D_b)) on the omega grid (real omega
   with a real gain c(omega) = D_a / D_b are the neutral points), the gain there
   interpolated (c_est); the roots on the grid are shared by every gamma;
2. the omega = 0 point: c_div = lim c(omega) and kappa = Im c'(0) (its direction);
3. polish: the NPOLISH candidates of smallest |c_est| of the mechanism's sign by
   Brent's method on H, then in order of the polished |c| (with the omega = 0
   point), the next NPOLISH where those are used up;
4. direction: Im(1 / c'(omega)) says whether the eigenvalue leaves (destabilising)
   or enters the stable half-plane as |c| grows;
5. follow-back: the eigenvalue is continued along c(omega) = c back to c = 0
   (compiled, adaptive steps) and labelled by the c = 0 eigenvalue it reaches; one
   from a branch outside the model moves on to the next candidate.  Where the path
   meets the imaginary axis (a pair of imaginary eigenvalues merging: a coupled
   mode) the full tracer (`Tracer.follow`) follows it instead.

The first candidate of a considered branch decides: destabilising, it is the
critical point; stabilising, the result is flagged (a considered eigenvalue
crossing back before any instability).
"""
from __future__ import annotations

import numpy as np

from . import _kernel
from ._continuation import Tracer
from ._det import dets, gain_of, static_dets
from ._laws import Law
from ._records import Label
from ._spectrum import c0_spectrum, first_branch, natural_frequencies

__all__ = ["NPOLISH", "gain_bound", "neutral", "neutral_near", "start_spectrum", "tracer", "in_scope"]

NPOLISH = 6  #: interval candidates polished per point at a time

#: order of magnitude of |c_cr| per law over the reference domains (docs/model.md section 4)
_ORDER = {("moment", "curvature"): 1.0, ("moment", "slope"): 10.0, ("moment", "displacement"): 100.0,
          ("angle", "curvature"): 0.1, ("angle", "slope"): 1.0, ("angle", "displacement"): 10.0}


def gain_bound(law: Law) -> float:
    """Largest |c| searched: 100 times the law's order of magnitude of |c_cr|."""
    return 100.0 * _ORDER[(law.actuation, law.sensing)]


def _scale(bc: str, end=None) -> float:
    """Typical |omega| of the considered branches (sets the tolerances)."""
    return max(10.0, natural_frequencies(bc, 11, end)[-1] / 20)


def _deflated(law: Law, end=None) -> bool:
    """Moment actuation with curvature sensing keeps the rigid rotation at omega = 0 for every c
    (unless an end force phi != 0 moves it: f = u then fails the end's shear condition)."""
    return law.actuation == "moment" and law.sensing == "curvature" and (end is None or end.phi == 0.0)


def gain_family(law: Law, gamma: float, u_e: float, beta: float, end=None) -> _kernel.Family:
    """The kernels' record of F(omega, c) = det Z / V at (gamma, u_e) with the end body `end`
    (deflated by the rigid rotation when it never moves)."""
    da0, db0 = (complex(v[0]) for v in static_dets(law, float(gamma), u_e, end))
    return _kernel.Family(_kernel.FAMILY_C, _kernel.rows_for(law.p, law.q, u_e, beta, end), float(gamma),
                          da0, db0, _deflated(law, end))


def tracer(law: Law, gamma: float, u_e: float, beta: float, cmax: float, end=None) -> Tracer:
    """The continuation of the loci in c (the reference procedure and the follow-back's fallback)."""
    fam = gain_family(law, gamma, u_e, beta, end)
    return Tracer(lambda w, c: _kernel.family_many(np.asarray(w, dtype=complex).reshape(-1), float(c), fam),
                  scale=_scale(law.bc, end), h0=1e-4 * cmax, h_max=cmax / 40,
                  gain=lambda w: _kernel.gain_many(np.asarray(w, dtype=complex).reshape(-1), fam.rows,
                                                   fam.gamma, fam.da0, fam.db0),
                  compiled=fam)


def in_scope(bc: str, branches: int):
    """Test of a Label: True if it names considered branches only."""
    k0 = first_branch(bc)
    allowed = frozenset(range(k0, k0 + branches))
    return lambda lab: lab.within(allowed)


def start_spectrum(law: Law, u_e: float, beta: float, branches: int, end=None):
    """The labelled c = 0 spectrum the loci start from (without the rigid rotation when it never moves)."""
    spec = c0_spectrum(law.bc, u_e, beta, branches, end)
    if _deflated(law, end):
        spec = tuple(s for s in spec if s.omega != 0)
    return spec


def scan_grid(law: Law, branches: int, end=None) -> np.ndarray:
    """The omega grid of the scan: 1999 points uniform in sqrt(omega) up to 1.25 Omega_top + 20
    (Omega_top a natural frequency of the beam with its end body `end`)."""
    nat = natural_frequencies(law.bc, first_branch(law.bc) + branches + 1, end)
    wmax = 1.25 * nat[-1] + 20.0
    s = np.linspace(0.0, np.sqrt(wmax), 2000)[1:]
    return s * s


def origin(tr: Tracer, w, c, spec, c_scale):
    """Label of the c = 0 eigenvalue(s) the locus through (w, c) comes from, by the full tracer.

    Returns (Label, ok, message).  A locus that stops within 1e-6 c_scale of c = 0
    (at a cluster of c = 0 eigenvalues, where meetings cannot be resolved further)
    takes the labels of the c = 0 eigenvalues within 1e-3 (scale + |omega|) of where
    it stopped.  An end on no c = 0 eigenvalue marks the label untracked.
    """
    segs, _ = tr.follow([(w, Label())], c, 0.0, max_segments=40)  # the probe has no label yet
    labels, msgs = [], []
    untracked = Label(untracked=True)
    for s in segs:
        end = s.omega[-1]
        if s.end == "target" and s.p[-1] == 0.0:
            best = min(spec, key=lambda t: abs(t.omega - end))
            labels.append(untracked if abs(best.omega - end) > 1e-5 * (tr.scale + abs(end)) else best.label)
        elif s.end in ("lost", "saddle", "fold") and abs(s.p[-1]) <= 1e-6 * c_scale:
            near = [t.label for t in spec if abs(t.omega - end) <= 1e-3 * (tr.scale + abs(end))]
            labels += near or [untracked]
        elif s.end == "lost":
            msgs.append(s.message)
    lab = Label.union(*labels)
    if msgs:
        return lab, False, "; ".join(msgs)
    if not labels:
        return lab, False, "the locus through the crossing did not reach c = 0"
    return lab, True, ""


def _omega0(law: Law, gamma: np.ndarray, u_e: float, beta: float, end=None):
    """The omega = 0 neutral point per gamma: (c_div, kappa = Im c'(0), D_a(0), D_b(0))."""
    ng = len(gamma)
    hs = np.array([1e-3, 2e-3])
    cs = gain_of(np.repeat(hs, ng) + 0j, law, np.tile(gamma, 2), u_e, beta, end).reshape(2, ng)
    kappa = (4 * cs[0].imag / hs[0] - cs[1].imag / hs[1]) / 3
    da0, db0 = static_dets(law, gamma, u_e, end)
    if _deflated(law, end):  # D_a(0) = D_b(0) = 0: the limit from omega = 1e-3, 2e-3
        c_div = (4 * cs[0].real - cs[1].real) / 3
    else:
        with np.errstate(divide="ignore", invalid="ignore"):
            c_div = np.where(np.abs(db0) > 1e-12 * (1 + np.abs(da0)), (da0 / db0).real, np.nan)
    c_div = np.where(np.abs(c_div) < 1e-12, 0.0, c_div)
    return c_div, kappa, da0, db0


def _scan(rows: _kernel.Rows, law: Law, gamma: np.ndarray, branches: int, bound: float, end=None):
    """Signed c_est (ng, n) of every sign change of H with |c_est| <= bound, NaN-padded, and
    the grid interval of each."""
    grid = scan_grid(law, branches, end)
    # D_a and the part of D_b that does not depend on gamma, once for all of them
    z, Da, Bq = _kernel.scan_parts(grid, rows)
    cap = 64
    while True:
        out_c = np.full((len(gamma), cap), np.nan)
        out_i = np.zeros((len(gamma), cap), dtype=np.int64)
        counts = _kernel.scan(z, Da, Bq, grid, gamma, bound, out_c, out_i)
        if counts.max(initial=0) <= cap:
            return grid, out_c, out_i
        cap = int(counts.max())


def neutral_near(law: Law, gamma: float, u_e: float, beta: float, start: float, reach: float = 0.1,
                 steps: int = 100, end=None):
    """The neutral point nearest the real frequency `start` at one gamma: (omega, c) with
    H(omega) = Im(D_a conj(D_b)) = 0 and c = D_a / D_b there (the engine's polish on the
    nearest sign change of H within reach (1 + start), found in `steps` steps each side),
    or None if H keeps its sign there."""
    rows = _kernel.rows_for(law.p, law.q, u_e, beta, end)
    h = reach * (1 + start) / steps
    H = lambda x: _kernel._h1(x, rows, gamma)
    f0 = H(start)
    if f0 == 0:
        lo = hi = start
    else:
        ends = {1: (start, f0), -1: (start, f0)}
        lo = hi = None
        for k in range(1, steps + 1):
            for side in (1, -1):
                x0, f_0 = ends[side]
                x1 = start + side * k * h
                if x1 <= 0:
                    continue
                f1 = H(x1)
                ends[side] = (x1, f1)
                if lo is None and (f1 == 0 or (f1 > 0) != (f_0 > 0)):
                    lo, hi = min(x0, x1), max(x0, x1)
            if lo is not None:
                break
        if lo is None:
            return None
    x, c = _kernel.polish(np.array([lo]), np.array([hi]), np.array([float(gamma)]), rows)
    return float(x[0]), float(c[0])


def neutral(law: Law, gamma, u_e: float, beta: float, branches: int, signs, spec, end=None):
    """Critical points by the neutral method at every gamma for one u_e, per sign.

    spec: `start_spectrum(...)`, stable and converged; end: the end body (None: the free end).  Returns {sign: dict of arrays}:
    c_cr (signed), omega_cr, kind ('flutter', 'divergence', 'none'), mode, success,
    message, traced (the full tracer labelled the point).
    """
    gamma = np.asarray(gamma, dtype=float)
    ng = len(gamma)
    bound = gain_bound(law)
    scale = _scale(law.bc, end)
    scope = in_scope(law.bc, branches)
    rows = _kernel.rows_for(law.p, law.q, u_e, beta, end)
    spec_w = np.array([s.omega for s in spec], dtype=complex)
    grid, c_est, c_int = _scan(rows, law, gamma, branches, 1.5 * bound, end)
    c_div, kappa, da0, db0 = _omega0(law, gamma, u_e, beta, end)
    labels = {}  # follow-back mask -> Label
    res = {}
    for sg in signs:
        s = 1 if sg == "+" else -1
        d = {"c_cr": np.full(ng, np.nan), "omega_cr": np.full(ng, np.nan),
             "kind": np.full(ng, "none", dtype="<U26"), "mode": np.full(ng, "", dtype="<U16"),
             "success": np.ones(ng, dtype=bool), "message": np.full(ng, "", dtype=object),
             "traced": np.zeros(ng, dtype=bool)}
        # interval candidates of this sign in order of |c_est|
        ce = np.where(s * c_est > 0, np.abs(c_est), np.inf)
        order = np.argsort(ce, axis=1, kind="stable")
        n_cand = np.isfinite(ce).sum(axis=1)
        # the omega = 0 point
        div_ok = np.isfinite(c_div) & ((c_div == 0) | (np.sign(c_div) == s)) & (np.abs(c_div) <= bound)
        imm = div_ok & (c_div == 0) & (s * kappa > 0)  # the rigid rotation diverges at once
        d["c_cr"][imm], d["omega_cr"][imm] = 0.0, 0.0
        d["kind"][imm], d["mode"][imm] = "divergence", "0"
        div_ok &= c_div != 0  # ... or is stabilised: no divergence there
        queue = [[(abs(c_div[k]), 0.0, True)] if div_ok[k] else [] for k in range(ng)]
        polished = np.zeros(ng, dtype=int)  # interval candidates polished so far
        pending = np.zeros(ng, dtype=int)  # polished ones still in the queue
        open_ = ~imm
        while open_.any():
            # polish the next NPOLISH interval candidates where none is waiting
            need = np.nonzero(open_ & (pending == 0) & (polished < n_cand))[0]
            if len(need):
                pts = np.repeat(need, NPOLISH)
                cols = (polished[need][:, None] + np.arange(NPOLISH)).reshape(-1)
                keep = cols < n_cand[pts]
                pts, cols = pts[keep], cols[keep]
                iv = c_int[pts, order[pts, cols]]
                x, c = _kernel.polish(grid[iv], grid[iv + 1], gamma[pts], rows)
                for k, xk, ck in zip(pts.tolist(), x.tolist(), c.tolist()):
                    if s * ck > 0 and abs(ck) <= bound:
                        queue[k].append((abs(ck), xk, False))
                        pending[k] += 1
                polished[need] = np.minimum(polished[need] + NPOLISH, n_cand[need])
                for k in need.tolist():
                    queue[k].sort(key=lambda t: t[0])
            # the next candidate of every open point
            idx, cc, wc, dv = [], [], [], []
            for k in np.nonzero(open_)[0].tolist():
                if not queue[k]:
                    if polished[k] >= n_cand[k]:
                        open_[k] = False  # no candidate left: no instability
                    continue
                c, w, is_div = queue[k].pop(0)
                pending[k] -= not is_div
                idx.append(k), cc.append(c), wc.append(w), dv.append(is_div)
            if not idx:
                continue
            idx, cc, wc, dv = np.array(idx), np.array(cc), np.array(wc), np.array(dv)
            sense = np.where(dv, np.where(s * kappa[idx] > 0, -1, 1),
                             _kernel.sense(wc, s, gamma[idx], rows))
            mask, status = _kernel.origins(wc + 0j, s * cc, gamma[idx], rows, da0[idx], db0[idx], scale, spec_w)
            for n, k in enumerate(idx.tolist()):
                if status[n] == _kernel.OK:
                    m = int(mask[n])
                    lab = labels.get(m)
                    if lab is None:  # bit 62: an end on no c = 0 eigenvalue considered
                        lab = labels[m] = Label.union(*(spec[i].label for i in range(len(spec)) if m >> i & 1),
                                                      Label(untracked=bool(m >> 62 & 1)))
                else:  # the compiled follow-back could not decide: the full tracer does
                    d["traced"][k] = True
                    tr = tracer(law, float(gamma[k]), u_e, beta, bound, end)
                    lab, ok, msg = origin(tr, complex(wc[n]), float(s * cc[n]), spec, bound / 100)
                    if not ok:
                        open_[k] = False
                        d["success"][k], d["message"][k] = False, msg
                        continue
                if not scope(lab):
                    continue
                open_[k] = False
                if sense[n] > 0:
                    d["success"][k] = False
                    d["message"][k] = (f"an eigenvalue of branch {lab} crosses back to "
                                       f"stability at c = {s * cc[n]:.6g} before any instability")
                    continue
                d["c_cr"][k] = s * cc[n]
                d["omega_cr"][k] = 0.0 if dv[n] else wc[n]
                d["kind"][k] = "divergence" if dv[n] else "flutter"
                d["mode"][k] = str(lab)
        res[sg] = d
    return res
