"""The selection (mechanism, point, beta, inspected eigenvalue) and its URL query string.

One name per quantity, as in the solver: query keys are `case` or
`actuation, sensing, sign`, then `gamma, u_e, beta, mu, j, phi, mode, c`, and the simulate card's
`c_ratio, limit` (as the CLI's --c-ratio and --limit).  Parsing never
raises: a malformed or out-of-range value is replaced by its default and
reported in the returned messages.

One rule for the point's coordinates: a value a stepped control gave (a slider, a cell of a
map: `from_controls(..., snap=...)`) is snapped to the slider's step; every other value (the
URL, the selection store, a design candidate, a point kept across a change of mechanism) is
taken as it is, only moved into the mechanism's domain.  A Selection is made once, here, and
travels as it is; its `point` is what the solver is asked about (app.data turns it into
solver calls).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, replace
from urllib.parse import parse_qsl, urlencode

import solver

__all__ = ["Selection", "Point", "DEFAULT", "parse_query", "to_query", "from_controls", "GAMMA_STEP",
           "U_E_STEP", "MODE_RE", "TABS", "pick_text", "parse_pick", "from_store", "END_RANGES", "END_NAMES",
           "end_of", "with_simulation", "C_RATIO_RANGE", "LIMIT_RANGE"]

GAMMA_STEP, U_E_STEP = 0.01, 0.1  #: slider steps (the shipped atlas' grid steps)
MAX_QUERY = 2000  #: longest query string read
MAX_FIELDS = 18  #: most fields read from a query (every key once, and a few more)
KEYS = ("case", "actuation", "sensing", "sign", "gamma", "u_e", "beta", "mu", "j", "phi", "mode", "c", "tab",
        "pick", "c_ratio", "limit")
#: the end body's parameters (solver.EndBody, docs/model.md section 8) and the page's range of each
#: (its sliders'): inside the solver's ranges (mu, j <= 1000, phi >= -1000), narrowed to fins a
#: page explores (phi = -5: a fin of span 2.4 times the beam's cross-section; j = 0.05: a chord
#: of 0.39 L at mu = 1 by design's rule j = mu (c_f / L)^2 / 3); the URL is clamped into them
END_NAMES = ("mu", "j", "phi")
END_RANGES = {"mu": (0.0, 2.0), "j": (0.0, 0.05), "phi": (-5.0, 1.0)}
TABS = ("c", "u_e")  #: the Argand diagram's tabs: loci in c at the point, loci in u_e at c = 0
PICK_BCS = ("pinned", "cantilever")  #: the beams of the loci in u_e
MODE_RE = re.compile(r"^(\d{1,2})(-\d{1,2})?\Z", re.ASCII)  #: ASCII digits, no trailing newline
C_MAX_ABS = 1e6
C_RATIO_RANGE = (0.5, 3.0)  #: the simulate card's c / c_cr
LIMIT_RANGE = (1e-6, 1e6)  #: the simulate card's saturation level S (non-dimensional; None: the linear law)


@dataclass(frozen=True)
class Point:
    """Where the solver is asked: a mechanism at the point (gamma, u_e) of mass fraction beta.

    The solver's names, one per quantity: gamma (sensor position, in the mechanism's domain),
    u_e (flow speed, in its domain), beta (mass fraction, in [BETA_MIN, 1)) and the end body's
    mu, j, phi (solver.EndBody; 0, 0, 0 the study's free end), passed on in app.data's solver
    calls (its section "solver calls") as `end`.
    """

    mechanism: solver.Mechanism
    gamma: float
    u_e: float
    beta: float = solver.BETA_REF
    mu: float = 0.0
    j: float = 0.0
    phi: float = 0.0

    @property
    def key(self) -> str:
        return self.mechanism.key

    @property
    def end(self) -> solver.EndBody | None:
        """The solver's end body: None for the study's free end (0, 0, 0; the solver computes
        None and EndBody() alike, bit for bit), else solver.EndBody(mu, j, phi)."""
        if self.mu == 0.0 and self.j == 0.0 and self.phi == 0.0:
            return None
        return solver.EndBody(self.mu, self.j, self.phi)

    @property
    def memo(self) -> tuple:
        """What names the point's results in the memo: (key, gamma, u_e, beta, mu, j, phi)."""
        return (self.mechanism.key, self.gamma, self.u_e, self.beta, self.mu, self.j, self.phi)


@dataclass(frozen=True)
class Selection:
    """What the page shows: a mechanism, a point (gamma, u_e), beta, the end body (mu, j, phi)
    and the inspected eigenvalue.

    mode and c pick the inspected eigenvalue on the Argand diagram (branch label and gain);
    mode None means the critical crossing, c None the sample nearest c_cr on that branch.  tab
    is the Argand diagram's tab ('c' or 'u_e'); pick 'bc,mode,u_e' an eigenvalue picked on the
    loci in u_e at c = 0 (shown by the inspector instead), None without one.  c_ratio and limit
    are the simulate card's (app.simulate): the gain c = c_ratio c_cr and the saturation level S
    of the command (None: the linear law); c_ratio None: no simulation (limit is then None).
    A change of point drops them (a simulation is of one point).
    """

    actuation: str = "moment"
    sensing: str = "slope"
    sign: str = "+"
    gamma: float = 0.85
    u_e: float = 5.0
    beta: float = solver.BETA_REF
    mode: str | None = None
    c: float | None = None
    tab: str = "c"
    pick: str | None = None
    mu: float = 0.0  #: the end body (last: the fields before it keep their positions)
    j: float = 0.0
    phi: float = 0.0
    c_ratio: float | None = None
    limit: float | None = None

    @property
    def mechanism(self) -> solver.Mechanism:
        return solver.Mechanism(self.actuation, self.sensing, self.sign)

    @property
    def key(self) -> str:
        return self.mechanism.key

    @property
    def point(self) -> Point:
        """The point the solver is asked about (mechanism, gamma, u_e, beta, mu, j, phi)."""
        return Point(self.mechanism, self.gamma, self.u_e, self.beta, self.mu, self.j, self.phi)

    @property
    def end(self) -> tuple[float, float, float]:
        """(mu, j, phi) of the end body."""
        return self.mu, self.j, self.phi

    @property
    def case(self) -> int | None:
        return self.mechanism.case

    def to_dict(self) -> dict:
        return {"actuation": self.actuation, "sensing": self.sensing, "sign": self.sign,
                "gamma": self.gamma, "u_e": self.u_e, "beta": self.beta, "mu": self.mu, "j": self.j,
                "phi": self.phi, "mode": self.mode, "c": self.c, "tab": self.tab, "pick": self.pick,
                "c_ratio": self.c_ratio, "limit": self.limit}


DEFAULT = Selection()


def end_of(sel: Selection) -> dict:
    """{mu, j, phi} of a selection's end body: the keywords of from_controls that keep it."""
    return dict(zip(END_NAMES, sel.end))


def _number(text):
    """A finite float from a string or number, else None."""
    if isinstance(text, bool):
        return None
    if isinstance(text, (int, float)):
        v = float(text)
    elif isinstance(text, str) and len(text) <= 40:
        try:
            v = float(text.strip())
        except ValueError:
            return None
    else:
        return None
    return v if math.isfinite(v) else None


def _sign(text):
    if text in ("+", " ", "plus"):  # a raw '+' in a query string decodes to a space
        return "+"
    if text in ("-", "minus"):
        return "-"
    return None


def _snap(value: float, step: float) -> float:
    return round(round(value / step) * step, 10)


def _fmt(v: float) -> str:
    return format(float(v), ".10g")


def _exact(v: float) -> str:
    """v as written in the URL: 10 significant digits, or every digit when it needs more (a
    continuous optimum), so that the link gives back exactly this value."""
    text = _fmt(v)
    return text if float(text) == float(v) else repr(float(v))


def _in_domain(name, value, lo, hi, step, default, what, msgs: list, snap: bool = False) -> float:
    """value inside [lo, hi], snapped to step if it came from a stepped control (snap); a number
    outside is moved to the nearest bound and anything else replaced by default, with a message
    naming the parameter."""
    v = _number(value)
    if v is None or not lo - 1e-9 <= v <= hi + 1e-9:
        use = default if v is None else (lo if v < lo else hi)
        how = f"the nearest bound {use:g}" if v is not None else f"{use:g}"
        msgs.append(f"{name} must be a number in [{lo:g}, {hi:g}] for {what}, "
                    f"got {str(value)[:40]!r}; using {how}")
        v = use
    elif snap:
        return min(max(_snap(v, step), lo), hi)
    return min(max(v, lo), hi)  # as given (off the steps too)


def _point(sel: Selection, gamma, u_e, msgs: list, snap=()) -> Selection:
    """Validate gamma and u_e against the mechanism's reference domain; the coordinates named in
    snap came from a stepped control and are snapped to the sliders' steps."""
    if gamma is not None:
        g0, g1 = solver.gamma_domain(sel.sensing)
        sel = replace(sel, gamma=_in_domain("gamma", gamma, g0, g1, GAMMA_STEP, DEFAULT.gamma,
                                            f"{sel.sensing} sensing", msgs, "gamma" in snap))
    if u_e is not None:
        u0, u1 = solver.u_e_domain(sel.actuation)
        sel = replace(sel, u_e=_in_domain("u_e", u_e, u0, u1, U_E_STEP, DEFAULT.u_e,
                                          f"{sel.actuation} actuation", msgs, "u_e" in snap))
    return sel


def _beta(value, msgs: list) -> float:
    b = _number(value)
    if b is None or not solver.BETA_MIN <= b < 1.0:
        msgs.append(f"beta must be a number in [{solver.BETA_MIN:g}, 1), got {str(value)[:40]!r}; "
                    f"using {solver.BETA_REF:g}")
        return solver.BETA_REF
    return float(_fmt(b))


def _end(name: str, value, msgs: list) -> float:
    """An end body's parameter (mu, j or phi) inside the page's range END_RANGES[name]: a number
    outside is moved to the nearest bound and anything else (not a number, not finite) replaced
    by 0 (the study's), with a message naming it; None (a payload without it) is 0, silently."""
    if value is None:
        return 0.0
    lo, hi = END_RANGES[name]
    return _in_domain(name, value, lo, hi, 0.0, 0.0, "the end body (the page's range)", msgs) + 0.0


def _ends(values, msgs: list) -> dict:
    """{mu, j, phi} of the values (each as _end)."""
    return {n: _end(n, v, msgs) for n, v in zip(END_NAMES, values)}


def _branches(sel: Selection) -> tuple[int, int]:
    """(first, last) branch k of the mechanism's c = 0 beam."""
    first = 0 if sel.mechanism.law.bc == "pinned" else 1
    return first, first + solver.default_branches(sel.mechanism.law) - 1


def _mode_c(mode, c, msgs: list, sel: Selection = DEFAULT):
    if mode in (None, "", "crossing"):
        if c not in (None, ""):
            msgs.append("c without mode ignored: give mode (the branch) and c (the gain)")
        return None, None
    if not isinstance(mode, str) or not MODE_RE.match(mode):
        msgs.append(f"mode must be a branch label such as 3 or 0-1, got {str(mode)[:20]!r}; "
                    "showing the critical crossing")
        return None, None
    lo, hi = _branches(sel)
    if not all(lo <= int(k) <= hi for k in mode.split("-")):
        msgs.append(f"mode {mode} is not a branch of the {sel.mechanism.law.bc} beam of {sel.key} "
                    f"(k = {lo}..{hi}, or k1-k2); showing the critical crossing")
        return None, None
    if c in (None, ""):
        return mode, None
    v = _number(c)
    if v is None or abs(v) > C_MAX_ABS:
        msgs.append(f"c must be a number in [-{C_MAX_ABS:g}, {C_MAX_ABS:g}], got {str(c)[:40]!r}; "
                    f"using the critical gain")
        return mode, None
    return mode, v


def parse_query(search) -> tuple[Selection, list[str]]:
    """Selection from a URL query string ('?case=3&gamma=0.85'), with messages for what was bad."""
    msgs: list[str] = []
    if search is None or search in ("", "?"):
        return DEFAULT, msgs
    if not isinstance(search, str) or len(search) > MAX_QUERY:
        return DEFAULT, [f"the URL query is longer than {MAX_QUERY} characters; showing the defaults"]
    try:
        pairs = parse_qsl(search.lstrip("?"), keep_blank_values=True, max_num_fields=MAX_FIELDS)
    except ValueError:
        return DEFAULT, ["the URL query has too many fields; showing the defaults"]
    q: dict[str, str] = {}
    for k, v in pairs:
        if k not in KEYS:
            msgs.append(f"unknown URL query key {k[:20]!r} ignored (known: {', '.join(KEYS)})")
        elif k in q:
            msgs.append(f"URL query key {k!r} given twice; using the first")
        else:
            q[k] = v
    sel = DEFAULT
    if "case" in q:
        case = q["case"].strip()
        if case.isascii() and case.isdigit() and int(case) in solver.CASES:
            m = solver.CASES[int(case)]
            sel = replace(sel, actuation=m.actuation, sensing=m.sensing, sign=m.sign)
        else:
            msgs.append(f"case must be an integer in 1..6, got {case[:20]!r}; using case 3")
        if any(k in q for k in ("actuation", "sensing", "sign")):
            msgs.append("give case or (actuation, sensing, sign), not both; using case")
    elif any(k in q for k in ("actuation", "sensing", "sign")):
        act, sen, sgn = q.get("actuation", ""), q.get("sensing", ""), _sign(q.get("sign", ""))
        if act in solver.ACTUATIONS and sen in solver.SENSINGS and sgn is not None:
            sel = replace(sel, actuation=act, sensing=sen, sign=sgn)
        else:
            msgs.append("a mechanism needs actuation (moment, angle), sensing (curvature, slope, "
                        "displacement) and sign (+, -); using case 3")
    sel = _point(sel, q.get("gamma", DEFAULT.gamma), q.get("u_e", DEFAULT.u_e), msgs)
    if "beta" in q:
        sel = replace(sel, beta=_beta(q["beta"], msgs))
    sel = replace(sel, **_ends([q.get(n) for n in END_NAMES], msgs))
    mode, c = _mode_c(q.get("mode"), q.get("c"), msgs, sel)
    c_ratio, limit = _simulation(q.get("c_ratio"), q.get("limit"), msgs)
    return replace(sel, mode=mode, c=c, tab=_tab(q.get("tab"), msgs), pick=_pick(q.get("pick"), msgs),
                   c_ratio=c_ratio, limit=limit), msgs


def _simulation(c_ratio, limit, msgs: list) -> tuple[float | None, float | None]:
    """(c_ratio, limit) of the simulate card: c_ratio clamped into C_RATIO_RANGE, limit into
    LIMIT_RANGE (none, empty or absent: the linear law; zero, negative or not a number: the
    linear law, with a message); a limit without c_ratio is ignored."""
    if c_ratio in (None, ""):
        if limit not in (None, ""):
            msgs.append("limit without c_ratio ignored: give c_ratio (c / c_cr) to simulate")
        return None, None
    lo, hi = C_RATIO_RANGE
    r = _number(c_ratio)
    if r is None:
        msgs.append(f"c_ratio must be a number in [{lo:g}, {hi:g}] (c / c_cr), got {str(c_ratio)[:40]!r}; "
                    "no simulation")
        return None, None
    r = float(_fmt(_in_domain("c_ratio", c_ratio, lo, hi, 0.0, r, "c / c_cr", msgs)))
    if limit in (None, "") or (isinstance(limit, str) and limit.strip().lower() == "none"):
        return r, None
    lo, hi = LIMIT_RANGE
    s = _number(limit)
    if s is None or s <= 0:
        msgs.append(f"limit must be a number in [{lo:g}, {hi:g}] (the saturation level S > 0 of the command) "
                    f"or none (the linear law), got {str(limit)[:40]!r}; using none (the linear law)")
        return r, None
    return r, float(_fmt(_in_domain("limit", limit, lo, hi, 0.0, s, "the saturation level S > 0 of the command "
                                    "(or none: the linear law)", msgs)))


def with_simulation(sel: Selection, c_ratio, limit) -> tuple[Selection, list[str]]:
    """sel with the simulate card's c_ratio and limit (control values: never trusted), with
    messages for what was bad (as in the URL)."""
    msgs: list[str] = []
    c_ratio, limit = _simulation(c_ratio, limit, msgs)
    return replace(sel, c_ratio=c_ratio, limit=limit), msgs


def _tab(value, msgs: list) -> str:
    if value in (None, ""):
        return "c"
    if value in TABS:
        return value
    msgs.append(f"tab must be one of {', '.join(TABS)}, got {str(value)[:20]!r}; showing c")
    return "c"


def pick_text(bc: str, mode: str, u_e: float) -> str:
    """The canonical pick 'bc,mode,u_e' of an eigenvalue on the loci in u_e."""
    return f"{bc},{mode},{_fmt(u_e)}"


def parse_pick(value) -> tuple[str, str, float] | None:
    """(bc, mode, u_e) of a pick 'bc,mode,u_e', or None if it is not one."""
    if not isinstance(value, str) or len(value) > 60:
        return None
    parts = value.split(",")
    if len(parts) != 3 or parts[0] not in PICK_BCS or not MODE_RE.match(parts[1]):
        return None
    u = _number(parts[2])
    if u is None or not 0.0 <= u <= 1e3:
        return None
    return parts[0], parts[1], u


def _pick(value, msgs: list) -> str | None:
    if value in (None, ""):
        return None
    got = parse_pick(value)
    if got is None:
        msgs.append(f"pick must be bc,mode,u_e (bc: {' or '.join(PICK_BCS)}), got {str(value)[:40]!r}; "
                    "ignored")
        return None
    return pick_text(*got)


def from_store(d) -> Selection | None:
    """The Selection of a selection store's payload (Selection.to_dict; a callback payload:
    validated again, nothing snapped), or None if it is not one."""
    if not isinstance(d, dict):
        return None
    sel, msgs = from_controls(None, d.get("actuation"), d.get("sensing"), d.get("sign"), d.get("gamma"),
                              d.get("u_e"), d.get("beta"), d.get("mode"), d.get("c"), d.get("tab"),
                              d.get("pick"), *(d.get(n) for n in END_NAMES), snap=(), c_ratio=d.get("c_ratio"),
                              limit=d.get("limit"))
    return None if msgs else sel


def to_query(sel: Selection) -> str:
    """The canonical query string of a selection (case number when it is a reference case)."""
    items: list[tuple[str, str]] = []
    if sel.case is not None:
        items.append(("case", str(sel.case)))
    else:
        items += [("actuation", sel.actuation), ("sensing", sel.sensing), ("sign", sel.sign)]
    items += [("gamma", _exact(sel.gamma)), ("u_e", _exact(sel.u_e))]
    if sel.beta != solver.BETA_REF:
        items.append(("beta", _fmt(sel.beta)))
    items += [(n, _exact(v)) for n, v in zip(END_NAMES, sel.end) if v != 0.0]
    if sel.mode is not None:
        items.append(("mode", sel.mode))
        if sel.c is not None:
            items.append(("c", repr(float(sel.c))))
    if sel.tab != "c":
        items.append(("tab", sel.tab))
    if sel.pick is not None:
        items.append(("pick", sel.pick))
    if sel.c_ratio is not None:
        items.append(("c_ratio", _fmt(sel.c_ratio)))
        if sel.limit is not None:
            items.append(("limit", _fmt(sel.limit)))
    return "?" + urlencode(items)


def from_controls(case, actuation, sensing, sign, gamma, u_e, beta, mode=None, c=None, tab=None, pick=None,
                  mu=None, j=None, phi=None, snap=("gamma", "u_e"), c_ratio=None,
                  limit=None) -> tuple[Selection, list[str]]:
    """Selection from control values (a callback payload: never trusted), with messages.

    case wins over (actuation, sensing, sign) when it is a reference case number.  snap names
    the coordinates that a stepped control gave (a slider, a map's cell: snapped to the
    sliders' steps); the others are taken as they are (the selection store's, a point kept
    across a change of mechanism), moved into the mechanism's domain where it changed.  mu, j,
    phi: the end body (None: 0, the study's free end).
    """
    msgs: list[str] = []
    sel = DEFAULT
    if case not in (None, "", "custom"):
        n = case if isinstance(case, int) and not isinstance(case, bool) else _number(case)
        if n is not None and float(n).is_integer() and int(n) in solver.CASES:
            m = solver.CASES[int(n)]
            sel = replace(sel, actuation=m.actuation, sensing=m.sensing, sign=m.sign)
        else:
            msgs.append(f"case must be 1..6, got {str(case)[:20]!r}; using case 3")
    elif actuation in solver.ACTUATIONS and sensing in solver.SENSINGS and _sign(sign):
        sel = replace(sel, actuation=actuation, sensing=sensing, sign=_sign(sign))
    else:
        msgs.append("mechanism must have actuation (moment, angle), sensing (curvature, slope, "
                    "displacement) and sign (+, -); using case 3")
    g0, g1 = solver.gamma_domain(sel.sensing)
    u0, u1 = solver.u_e_domain(sel.actuation)
    # a mechanism change keeps the point where the new domain allows it (clamped, no message)
    gv, uv = _number(gamma), _number(u_e)
    if gv is not None and -1e9 < gv < 1e9:
        gamma = min(max(gv, g0), g1) if g0 - 0.2 <= gv <= g1 + 0.2 else gamma
    if uv is not None and -1e9 < uv < 1e9:
        u_e = min(max(uv, u0), u1) if u0 - 10.5 <= uv <= u1 + 10.5 else u_e
    sel = _point(sel, gamma, u_e, msgs, snap)
    sel = replace(sel, beta=_beta(beta, msgs), **_ends((mu, j, phi), msgs))
    m, cv = _mode_c(mode, c, msgs, sel)
    c_ratio, limit = _simulation(c_ratio, limit, msgs)
    return replace(sel, mode=m, c=cv, tab=_tab(tab, msgs), pick=_pick(pick, msgs), c_ratio=c_ratio,
                   limit=limit), msgs
