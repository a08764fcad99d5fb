"""Continuation of eigenvalue loci omega(p) of F(omega, p) = 0 (Argand diagrams).

p is the gain c (affine family) or the flow speed u_e (at c = 0).  The system
is real, so the spectrum is symmetric under omega -> -conj(omega) and we
follow the closed right half-plane only.  F(i y, p) is real for real y, which
makes the imaginary axis special:

* a complex eigenvalue that reaches the axis meets its mirror there (a
  *saddle*) and splits into two imaginary eigenvalues;
* two imaginary eigenvalues that meet on the axis (a *fold* of the real
  function y -> F(iy, p)) leave it as a complex pair: a coupled mode.

A locus is followed by secant prediction and Newton correction with
adaptive steps; axis meetings are located by a 2D real Newton solve and
passed through with the local square-root model.  Every segment ends with a
reason; a track that cannot be continued ends as 'lost' with a message.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
# imported here, never inside a function: the dashboard forks its background runs from a threaded
# server, and a child forked while another thread imports a module waits for its import lock forever
from scipy.optimize import brentq

from . import _kernel
from ._records import Crossing, Label

__all__ = ["Segment", "Tracer"]


@dataclass(frozen=True)
class Segment:
    """One smooth piece of a locus: parameter values p and eigenvalues omega."""

    label: Label  #: branches it descends from (one: single mode; two: coupled)
    p: np.ndarray
    omega: np.ndarray
    on_axis: bool  #: True while the eigenvalue is purely imaginary
    end: str  #: 'target', 'crossing', 'saddle', 'fold', 'lost'
    message: str = ""


@dataclass
class _Event:
    kind: str
    p: float
    omega: complex
    message: str = ""


class Tracer:
    """Follow zeros of F(omega, p) in p.  `func(omega_array, p)` -> F values.

    `scale` is a typical |omega| (sets tolerances); `h0` and `h_max` the initial
    and largest parameter step; parameter: the name of p in the crossings ('c' or 'u_e').
    """

    def __init__(self, func, scale: float = 1.0, h0: float = 1e-3, h_max: float = 0.5,
                 max_steps: int = 4000, gain=None, parameter: str = "c", compiled=None):
        self.func = func
        #: the same F as the kernels' record (a `_kernel.Family`) of `_kernel.tracer_newton`:
        #: the Newton solves run there, as `_newton` does them
        self.compiled = compiled
        self.parameter = parameter
        #: for an affine family F = D_a - p D_b: gain(omega) = D_a / D_b, real on the axis
        self.gain = gain
        self.scale = scale
        self.h0 = h0
        self.h_max = h_max
        self.max_steps = max_steps

    # -- elementary solves ----------------------------------------------
    def F(self, w, p):
        return self.func(np.atleast_1d(np.asarray(w, dtype=complex)), p)

    def _newton(self, fn, x, maxit):
        """Newton with a central-difference derivative on fn (arrays in, arrays out)."""
        for it in range(1, maxit + 1):
            h = 1e-7 * (1.0 + abs(x))
            f0, fp, fm = fn(np.array([x, x + h, x - h]))
            d = (fp - fm) / (2 * h)
            if not np.isfinite(f0) or d == 0 or not np.isfinite(d):
                return x, False, it
            step = f0 / d
            x = x - step
            if abs(step) <= 1e-11 * (self.scale + abs(x)):
                return x, True, it
        return x, False, maxit

    def _fast(self, w) -> bool:
        fam = self.compiled
        return fam is not None and (fam.kind == _kernel.FAMILY_C or fam.deflate or w != 0)  # (omega = 0: static dets)

    def newton(self, w, p, maxit=12):
        """Complex Newton on F(., p) from w; returns (w, converged, iterations)."""
        if self._fast(w):
            return _kernel.tracer_newton(complex(w), float(p), maxit, float(self.scale), self.compiled)
        return self._newton(lambda ws: self.F(ws, p), complex(w), maxit)

    def axis_f(self, y, p):
        """The real function f(y, p) = F(i y, p)."""
        return self.F(1j * np.atleast_1d(np.asarray(y, dtype=float)), p).real

    def newton_axis(self, y, p, maxit=12):
        """Real Newton on f(., p) = F(i ., p) from y."""
        if self._fast(y):
            return _kernel.tracer_newton_axis(float(y), float(p), maxit, float(self.scale), self.compiled)
        return self._newton(lambda ys: self.axis_f(ys, p), float(y), maxit)

    def fold(self, y, p, maxit=30):
        """Solve f = 0, f_y = 0 for real (y, p) from a nearby guess (2D Newton)."""
        for _ in range(maxit):
            hy = 1e-5 * (1.0 + abs(y))
            hp = 1e-6 * (1.0 + abs(p))
            ys = np.array([y - hy, y, y + hy])
            f_m, f_0, f_p = self.axis_f(ys, p)
            g_m, g_0, g_p = self.axis_f(ys, p + hp)
            fy = (f_p - f_m) / (2 * hy)
            fyy = (f_p - 2 * f_0 + f_m) / hy ** 2
            fpp = (g_0 - f_0) / hp
            fyp = ((g_p - g_m) / (2 * hy) - fy) / hp
            J = np.array([[fy, fpp], [fyy, fyp]])
            try:
                dy, dp = np.linalg.solve(J, [-f_0, -fy])
            except np.linalg.LinAlgError:
                return y, p, False, 0.0, 0.0
            lim = 0.05 * (1 + abs(y))
            if abs(dy) > lim:  # damp
                dp *= lim / abs(dy)
                dy = np.sign(dy) * lim
            y, p = y + dy, p + dp
            if abs(dy) < 1e-9 * (self.scale + abs(y)) and abs(dp) < 1e-11 * (1 + abs(p)):
                break
        else:
            return y, p, False, 0.0, 0.0
        hy = 1e-4 * (1.0 + abs(y))
        hp = 1e-6 * (1.0 + abs(p))
        f_m, f_0, f_p = self.axis_f(np.array([y - hy, y, y + hy]), p)
        fyy = (f_p - 2 * f_0 + f_m) / hy ** 2
        fpp = (self.axis_f(np.array([y]), p + hp)[0] - self.axis_f(np.array([y]), p - hp)[0]) / (2 * hp)
        return y, p, True, fyy, fpp

    def real_crossing(self, x, p, maxit=30):
        """Solve F(x, p) = 0 for real x and p (a neutral point), 2D Newton."""
        for _ in range(maxit):
            hx = 1e-7 * (1.0 + abs(x))
            hp = 1e-7 * (1.0 + abs(p))
            f0, fx = self.F(np.array([x, x + hx]), p)
            fp = self.F(np.array([x]), p + hp)[0]
            J = np.array([[((fx - f0) / hx).real, ((fp - f0) / hp).real],
                          [((fx - f0) / hx).imag, ((fp - f0) / hp).imag]])
            try:
                dx, dp = np.linalg.solve(J, [-f0.real, -f0.imag])
            except np.linalg.LinAlgError:
                return x, p, False
            x, p = x + dx, p + dp
            if abs(dx) < 1e-11 * (1 + abs(x)) and abs(dp) < 1e-12 * (1 + abs(p)):
                return x, p, True
        return x, p, False

    # -- one smooth segment ------------------------------------------------
    def _run(self, w0, p0, p1, on_axis, h_init=None):
        """Follow one eigenvalue from (w0, p0) towards p1 until an event."""
        direction = 1.0 if p1 >= p0 else -1.0
        ps, ws = [p0], [complex(w0)]
        h = self.h0 if h_init is None else min(h_init, self.h0)
        tol_axis = 1e-9 * (self.scale + abs(w0))
        for _ in range(self.max_steps):
            p = ps[-1]
            if (p1 - p) * direction <= 0:
                return ps, ws, _Event("target", p, ws[-1])
            hstep = min(h, abs(p1 - p))
            pn = p + direction * hstep
            if len(ps) >= 2:
                pred = ws[-1] + (ws[-1] - ws[-2]) * (pn - p) / (p - ps[-2])
            else:
                pred = ws[-1]
            if on_axis:
                yn, ok, it = self.newton_axis(pred.imag, pn)
                wn = 1j * yn
            else:
                wn, ok, it = self.newton(pred, pn)
            jump = abs(wn - pred)
            move = abs(wn - ws[-1])
            sane = ok and jump <= 0.2 * max(move, 1e-6 * (self.scale + abs(wn)))
            if not on_axis and ok and wn.real <= tol_axis:
                sane = False
            if not sane:
                near_axis = on_axis or abs(ws[-1].real) < 0.25 * abs(ws[-1])
                if near_axis and hstep <= 1e-6 * (1 + abs(p)) and self._meeting_ahead(
                        ws[-1], p, pn, on_axis, direction):
                    return ps, ws, _Event("fold" if on_axis else "saddle", p, ws[-1])
                if hstep > 1e-10 * (1 + abs(p)):
                    h = hstep / 4
                    continue
                # cannot continue smoothly: near a meeting on the axis?
                if on_axis:
                    return ps, ws, _Event("fold", p, ws[-1])
                if near_axis:  # try a meeting there
                    return ps, ws, _Event("saddle", p, ws[-1])
                return ps, ws, _Event("lost", p, ws[-1], f"Newton failed at p = {p:.6g}")
            # crossing of the real axis (Im omega from > 0 to <= 0 or back)
            tiny = 1e-13 * (self.scale + abs(wn))
            s0 = 0 if abs(ws[-1].imag) <= tiny else np.sign(ws[-1].imag)
            s1 = 0 if abs(wn.imag) <= tiny else np.sign(wn.imag)
            if s1 != s0 and (s0 != 0 or len(ws) == 1) and s1 != 0:
                ps.append(pn)
                ws.append(wn)
                return ps, ws, _Event("crossing", pn, wn)
            ps.append(pn)
            ws.append(wn)
            if it <= 3:
                h = min(hstep * 1.6, self.h_max)
            elif it > 6:
                h = hstep / 2
            else:
                h = hstep
        return ps, ws, _Event("lost", ps[-1], ws[-1], "too many steps")

    def _walk_axis(self, y0, p0, p1):
        """Follow an imaginary eigenvalue of an affine family along the real function
        p = G(iy), from y0 (where G = p0) until G reaches p1, turns back (a fold) or
        y crosses 0.  Steps in y adapt so that G changes by at most a fifth of |p1 - p0|."""
        G = lambda y: float(self.gain(np.array([1j * y]))[0].real)
        span = abs(p1 - p0) + 1e-300
        tiny = 1e-9 * (1 + abs(y0))
        d = 1e-6 * (self.scale + abs(y0))
        slope = (G(y0 + d) - G(y0 - d)) / (2 * d)
        if not np.isfinite(slope) or slope == 0:
            return [p0], [1j * y0], _Event("fold", p0, 1j * y0)
        sy = np.sign((p1 - p0) * slope)
        dy = 1e-3 * (1 + abs(y0))
        ys, gs = [y0], [p0]
        for _ in range(self.max_steps):
            y, g = ys[-1], gs[-1]
            yn = y + sy * dy
            gn = G(yn)
            big = not np.isfinite(gn) or abs(gn - g) > 0.2 * span
            back = (gn - g) * (p1 - p0) < 0
            if big or back:
                if dy > tiny:
                    dy /= 4
                    continue
                if back and np.isfinite(gn):
                    return gs, [1j * v for v in ys], _Event("fold", g, 1j * y)
                return gs, [1j * v for v in ys], _Event("lost", g, 1j * y, "gain not finite on the axis")
            if (gn - p1) * (g - p1) <= 0:  # target reached
                fy = G(y) - p1  # g is nominal at the start: p1 may lie within round-off of it
                yt = (yn if gn == p1 else y if fy * (gn - p1) >= 0
                      else brentq(lambda v: G(v) - p1, y, yn, xtol=1e-14, rtol=1e-13))
                ys.append(yt)
                gs.append(p1)
                return gs, [1j * v for v in ys], _Event("target", p1, 1j * yt)
            if np.sign(yn) != np.sign(y) and (y != 0 or len(ys) == 1):  # through omega = 0
                ys.append(yn)
                gs.append(gn)
                return gs, [1j * v for v in ys], _Event("crossing", gn, 1j * yn)
            ys.append(yn)
            gs.append(gn)
            dy = min(dy * 1.6, 0.01 * (1 + abs(yn)))
        return gs, [1j * v for v in ys], _Event("lost", gs[-1], 1j * ys[-1], "too many steps")

    def _meeting_ahead(self, w, p, pn, on_axis, direction):
        """True if an axis meeting lies within a few steps of (w, p) and can be passed."""
        y, ps, ok, _, _ = self.fold(w.imag, p)
        if not (ok and abs(ps - p) <= 50 * abs(pn - p) + 1e-12 * (1 + abs(p))
                and abs(y - w.imag) <= 0.1 * (self.scale + abs(w))):
            return False
        passed = self._through_fold(w, p, direction) if on_axis else self._through_saddle(w, p, direction)
        return passed is not None

    # -- the tree of segments from a set of starts ---------------------------
    def follow(self, starts, p0, p1, in_scope=None, max_segments=200):
        """Follow every start (omega, Label) from p0 (or (omega, Label, p) from p) to p1, through
        axis meetings.

        Tracks are advanced in order of their start parameter, so when two
        imaginary eigenvalues meet (a fold), both arrivals are known and the
        complex eigenvalue leaving gets the union of their labels (a coupled
        mode).  A fold reached by one tracked eigenvalue only marks its label
        untracked (an untracked partner, '?').
        If `in_scope(label)` is given, following stops at the first
        destabilising crossing (Im omega from > 0 to < 0) of an in-scope label.

        Returns (segments, crossings): Segment and Crossing records (value = p,
        sense -1 for a destabilising crossing, +1 for a stabilising one).
        """
        import heapq
        direction = 1.0 if p1 >= p0 else -1.0
        heap, seq = [], 0
        for start in starts:  # (omega, label) from p0, or (omega, label, p) from p
            w, lab = complex(start[0]), start[1]
            ps = p0 if len(start) < 3 else float(start[2])
            ax = bool(abs(w.real) <= 1e-9 * (self.scale + abs(w)))
            heap.append(((ps - p0) * direction, seq, "run", (1j * w.imag if ax else w, ps, ax, lab, None)))
            seq += 1
        heapq.heapify(heap)
        folds: dict = {}
        segments, crossings = [], []
        limit = p1
        while heap and len(segments) < max_segments:
            key, _, kind, data = heapq.heappop(heap)
            if (limit - (p0 + direction * key)) * direction < 0:
                break
            if kind == "fold":
                (wf, pf, fkey) = data
                labs = folds.pop(fkey)
                lab = Label.union(*labs)
                if len(labs) < 2:
                    lab = lab | Label(untracked=True)
                new = self._through_fold(wf, pf, direction)
                if new is None:
                    segments.append(Segment(lab, np.array([pf]), np.array([wf]), True, "lost",
                                            f"could not pass the axis meeting near omega = {wf:.6g}"))
                    continue
                heapq.heappush(heap, ((new[1] - p0) * direction, seq, "run",
                                      (new[0], new[1], False, lab, 2 * abs(new[1] - pf))))
                seq += 1
                continue
            w, p, ax, lab, h_init = data
            if ax and self.gain is not None:
                ps, ws, ev = self._walk_axis(w.imag, p, limit)
            else:
                ps, ws, ev = self._run(w, p, limit, ax, h_init)
            end, msg = ev.kind, ev.message
            if end == "crossing":
                pc, wc, sense = self._locate_crossing(ps, ws, ax)
                crossings.append(Crossing(float(pc), complex(wc), lab, sense, self.parameter))
                if in_scope is not None and sense < 0 and in_scope(lab):
                    if (pc - limit) * direction < 0:
                        limit = pc
                heapq.heappush(heap, ((ps[-1] - p0) * direction, seq, "run",
                                      (ws[-1], ps[-1], ax, lab, abs(ps[-1] - ps[-2]))))
                seq += 1
            elif end == "saddle":
                new = self._through_saddle(ws[-1], ps[-1], direction)
                if new is None:
                    end, msg = "lost", f"could not pass the axis meeting near omega = {ws[-1]:.6g}"
                else:
                    for wn, pn in new:
                        heapq.heappush(heap, ((pn - p0) * direction, seq, "run",
                                              (wn, pn, True, lab, 2 * abs(pn - ps[-1]))))
                        seq += 1
            elif end == "fold":
                located = self.fold(ws[-1].imag, ps[-1])
                if not located[2]:
                    end, msg = "lost", f"could not locate the axis meeting near omega = {ws[-1]:.6g}"
                else:
                    fkey = (round(located[1], 7), round(located[0], 5))
                    match = next((k for k in folds if abs(k[0] - fkey[0]) < 1e-6 * (1 + abs(fkey[0]))
                                  and abs(k[1] - fkey[1]) < 1e-4 * (1 + abs(fkey[1]))), None)
                    if match is None:
                        folds[fkey] = [lab]
                        heapq.heappush(heap, ((located[1] - p0) * direction, seq, "fold",
                                              (ws[-1], ps[-1], fkey)))
                        seq += 1
                    else:
                        folds[match].append(lab)
            segments.append(Segment(lab, np.array(ps), np.array(ws), ax, end, msg))
        pending = [item for item in heap if (limit - (p0 + direction * item[0])) * direction >= 0]
        if pending and len(segments) >= max_segments:  # incomplete: say so on every pending track
            for _, _, kind, data in pending:
                w, p = (data[0], data[1])
                lab = data[3] if kind == "run" else Label(untracked=True)
                segments.append(Segment(lab, np.array([p]), np.array([complex(w)]), kind == "run"
                                        and data[2], "lost", f"stopped after {max_segments} segments"))
        return segments, crossings

    def _locate_crossing(self, ps, ws, on_axis):
        sense = -1 if ws[-1].imag < ws[-2].imag else 1
        if on_axis:  # divergence: imaginary eigenvalue through omega = 0
            f = lambda p: self.axis_f(np.array([0.0]), p)[0]
            try:
                pc = brentq(f, ps[-2], ps[-1], xtol=1e-14, rtol=1e-13)
            except ValueError:
                pc = 0.5 * (ps[-2] + ps[-1])
            return pc, 0j, sense
        x0 = 0.5 * (ws[-2].real + ws[-1].real)
        t = ws[-2].imag / (ws[-2].imag - ws[-1].imag)
        pg = ps[-2] + t * (ps[-1] - ps[-2])
        x, pc, ok = self.real_crossing(x0, pg)
        if not ok:
            x, pc = x0, pg
        return pc, complex(x, 0.0), sense

    def _through_saddle(self, w, p, direction):
        """Complex eigenvalue meeting its mirror at the axis: the two imaginary ones after."""
        y, ps, ok, fyy, fp = self.fold(w.imag, p)
        if not ok or fyy == 0:
            return None
        # on the axis f_p dp + f_yy dy^2 / 2 = 0: roots for dp of sign -fp/fyy
        dp = direction * 1e-6 * (1 + abs(ps))
        if -fp * dp / fyy <= 0:
            dp = direction * 1e-6 * (1 + abs(ps))
        out = []
        for k in range(8):
            d2 = -2 * fp * dp / fyy
            if d2 <= 0:
                return None
            dy = np.sqrt(d2)
            got = []
            for s in (1, -1):
                yn, okn, _ = self.newton_axis(y + s * dy, ps + dp)
                if okn and abs(yn - (y + s * dy)) < 0.5 * dy:
                    got.append(1j * yn)
            if len(got) == 2 and abs(got[0] - got[1]) > 0.5 * dy:
                return [(g, ps + dp) for g in got]
            dp *= 4
        return None

    def _through_fold(self, w, p, direction):
        """Two imaginary eigenvalues meeting: the complex one (Re > 0) after."""
        y, ps, ok, fyy, fp = self.fold(w.imag, p)
        if not ok or fyy == 0:
            return None
        dp = direction * 1e-6 * (1 + abs(ps))
        for _ in range(8):
            d2 = 2 * fp * dp / fyy
            if d2 <= 0:
                return None
            d = np.sqrt(d2)
            wn, okn, _ = self.newton(1j * y + d, ps + dp)
            if okn and wn.real > 0.5 * d:
                return wn, ps + dp
            dp *= 4
        return None
