"""Reading a page's Plotly text as drawn: every text box of every figure, in one JS call a figure.

`texts(d, gid)` returns the boxes (getBoundingClientRect of the SVG text nodes) of the figure in
the dcc.Graph `gid`: titles, axis titles, annotations (subplot titles, labels), legend entries,
colour-bar titles, text labels on the data, and the tick labels (obstacles: a title must not run
into them), with the figure's rectangle, the plot area of each subplot, and the title of every
axis (2D and 3D, as given in the layout).  `problems(fig)` names what is not legible.
"""
from __future__ import annotations

#: a text node's role by its class or its group's (Plotly's SVG classes), in this order
ROLES = [["tick", "[class*='tick'] text, .cbaxis text"], ["colour-bar title", ".cbtitle text"],
         ["title", "text.gtitle"], ["legend", ".legend text"], ["annotation", ".annotation text"],
         ["data label", ".textpoint text"], ["axis title", "text[class$='title']"]]

TEXTS_JS = """
var host = document.getElementById(arguments[0]);
var g = host && host.querySelector('.js-plotly-plot');
if (!g || !g._fullLayout || !g.data || host.offsetParent === null) { return null; }
var roles = arguments[1], fl = g._fullLayout, gr = g.getBoundingClientRect(), seen = new Set();
function box(r) { return {x0: r.left, y0: r.top, x1: r.right, y1: r.bottom}; }
var out = {fig: box(gr), width: fl.width, height: fl.height, texts: [], areas: {}, axes: []};
Object.keys(fl).forEach(function (k) {
  var ax = fl[k];
  if (/^[xy]axis\\d*$/.test(k) && ax && ax._length && ax.visible !== false && ax._id) {
    out.axes.push({name: k, title: (ax.title && ax.title.text) || ''});
  }
  if (/^scene\\d*$/.test(k) && ax && ax.xaxis) {
    ['xaxis', 'yaxis', 'zaxis'].forEach(function (a) {
      out.axes.push({name: k + '.' + a, title: (ax[a].title && ax[a].title.text) || ''});
    });
  }
});
(fl._subplots && fl._subplots.cartesian || []).forEach(function (id) {
  var m = /^x(\\d*)y(\\d*)$/.exec(id), xa = fl['xaxis' + m[1]], ya = fl['yaxis' + m[2]];
  if (xa && ya) {
    out.areas[id] = {x0: gr.left + xa._offset, x1: gr.left + xa._offset + xa._length,
                     y0: gr.top + ya._offset, y1: gr.top + ya._offset + ya._length};
  }
});
roles.forEach(function (pair) {
  var role = pair[0];
  g.querySelectorAll(pair[1]).forEach(function (e) {
    if (seen.has(e)) { return; }
    seen.add(e);
    var s = getComputedStyle(e), r = e.getBoundingClientRect();
    var t = (e.textContent || '').replace(/\\u200b/g, '').trim();
    if (!t || r.width < 0.5 || r.height < 0.5 || s.display === 'none' || s.visibility === 'hidden'
        || parseFloat(s.opacity || '1') === 0) { return; }
    var hidden = false;  // inside a group Plotly hid (display none / opacity 0)
    for (var p = e.parentElement; p && p !== g; p = p.parentElement) {
      var ps = getComputedStyle(p);
      if (ps.display === 'none' || parseFloat(ps.opacity || '1') === 0) { hidden = true; break; }
    }
    if (hidden) { return; }
    var sub = e.closest('.subplot'), area = null;
    if (sub && role === 'data label') {
      area = Array.prototype.filter.call(sub.classList, function (c) { return c !== 'subplot'; })[0] || null;
    }
    var ann = role === 'annotation' ? e.closest('.annotation') : null;
    if (ann) {  // an annotation at a data point belongs in its plot area
      var i = parseInt(ann.getAttribute('data-index'), 10), a = fl.annotations[i];
      if (a && !/paper|domain/.test(a.xref + a.yref)) { area = a.xref + a.yref; }
    }
    var b = box(r);
    b.role = role; b.text = t; b.area = area;
    out.texts.push(b);
  });
});
return out;
"""

TOL = 1.0  #: px: boxes that meet by less than this (anti-aliased edges) do not overlap


def texts(d, gid: str):
    """The text boxes of figure `gid` as drawn (see the module), or None when it is not shown."""
    return d.execute_script(TEXTS_JS, gid, ROLES)


def _overlap(a, b) -> bool:
    return min(a["x1"], b["x1"]) - max(a["x0"], b["x0"]) > TOL and \
        min(a["y1"], b["y1"]) - max(a["y0"], b["y0"]) > TOL


def _inside(a, r) -> bool:
    return a["x0"] >= r["x0"] - TOL and a["x1"] <= r["x1"] + TOL and \
        a["y0"] >= r["y0"] - TOL and a["y1"] <= r["y1"] + TOL


def problems(got, symbols) -> list[str]:
    """What is not legible in a figure read by texts(): overlapping text, text cut by the figure's
    edge or (a label on the data) by its plot area, an axis without a title with a symbol (a match
    of the regular expression `symbols`)."""
    if got is None:
        return []
    out = []
    ts = got["texts"]
    for t in ts:
        area = got["areas"].get(t["area"]) if t["area"] else None
        if area is not None and t["role"] == "data label" and not _overlap(t, area):
            continue  # wholly outside its plot area: clipped away (a point off the view), not cut
        if not _inside(t, got["fig"]):
            out.append(f"{t['role']} {t['text']!r} cut by the figure's edge")
        elif area is not None and not _inside(t, area):
            out.append(f"{t['role']} {t['text']!r} cut by the plot area's edge")
    ts = [t for t in ts if not (t["area"] in got["areas"] and t["role"] == "data label"
                                and not _overlap(t, got["areas"][t["area"]]))]
    for i, a in enumerate(ts):
        for b in ts[i + 1:]:
            if a["role"] == "tick" and b["role"] == "tick":
                continue  # Plotly spaces its own tick labels
            if _overlap(a, b):
                out.append(f"{a['role']} {a['text']!r} overlaps {b['role']} {b['text']!r}")
    for ax in got["axes"]:
        if not symbols.search(ax["title"] or ""):
            out.append(f"axis {ax['name']} has no title with a symbol (title {ax['title']!r})")
    return out
