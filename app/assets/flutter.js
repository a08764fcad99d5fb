/* The selected point over the surface maps, drawn by the browser (no figure is sent or redrawn):
   an overlay cross on the frequency map, the |c_cr| map and both propulsion maps, and, only
   while the 3D surface is shown instead of the |c_cr| map, its pin moved by Plotly.restyle (a
   redraw of the whole WebGL scene).  It follows the selection store, and the sliders while they
   are dragged. */
(function () {
  var point = null;  // {gamma, u_e} shown

  function gdOf(id) {
    var host = document.getElementById(id);
    return host ? [host, host.querySelector('.js-plotly-plot')] : [null, null];
  }

  function place(id) {
    var got = gdOf(id), host = got[0], gd = got[1];
    if (!gd || !gd._fullLayout) { return; }
    if (!gd.__flutterHooked && gd.on) {
      gd.__flutterHooked = true;
      gd.on('plotly_afterplot', function () { place(id); });
      gd.on('plotly_relayout', function () { place(id); });
    }
    var meta = gd.layout && gd.layout.meta, fl = gd._fullLayout;
    var pairs = meta && meta.marker === 'map' ? [['xaxis', 'yaxis']]
      : meta && meta.marker === 'propulsion' ? [['xaxis', 'yaxis'], ['xaxis2', 'yaxis2']] : [];
    var hr = host.getBoundingClientRect(), gr = gd.getBoundingClientRect();
    for (var i = 0; i < 2; i++) {
      var el = host.querySelector('.sel-marker[data-i="' + i + '"]');
      if (!el) {
        el = document.createElement('div');
        el.className = 'sel-marker';
        el.setAttribute('data-i', String(i));
        el.title = 'selected point';
        host.appendChild(el);
      }
      var xa = pairs[i] && fl[pairs[i][0]], ya = pairs[i] && fl[pairs[i][1]];
      if (!point || !xa || !ya || !xa.l2p) { el.style.display = 'none'; continue; }
      var px = xa.l2p(point.u_e), py = ya.l2p(point.gamma);
      if (!(px >= 0 && px <= xa._length && py >= 0 && py <= ya._length)) { el.style.display = 'none'; continue; }
      el.style.left = (gr.left - hr.left + xa._offset + px) + 'px';
      el.style.top = (gr.top - hr.top + ya._offset + py) + 'px';
      el.style.display = 'block';
    }
    clearLabels(gd, host);
  }

  var CLEAR_PX = 3;  //: px between a label on the data (a band's Π_j) and the selection's cross
  function overlaps(a, b) {
    return Math.min(a.right, b.right) > Math.max(a.left, b.left) && Math.min(a.bottom, b.bottom) > Math.max(a.top, b.top);
  }
  /* a label on the data (an annotation at a data point) that the selection's cross would cover
     is moved up or down just clear of it (its yshift, the nearer way that stays in its plot and
     off the other labels); back to its place once the cross has moved away */
  function clearLabels(gd, host) {
    var anns = (gd.layout && gd.layout.annotations) || [], fl = gd._fullLayout, upd = {}, n = 0;
    var marks = Array.prototype.filter.call(host.querySelectorAll('.sel-marker'), function (m) {
      return m.style.display === 'block';
    }).map(function (m) { return m.getBoundingClientRect(); });
    var nodes = Array.prototype.slice.call(gd.querySelectorAll('.annotation'));
    var boxes = nodes.map(function (node) { return node.getBoundingClientRect(); });
    nodes.forEach(function (node, k) {
      var i = parseInt(node.getAttribute('data-index'), 10), a = anns[i], fa = fl.annotations && fl.annotations[i];
      if (!a || !fa || /paper|domain/.test(fa.xref + fa.yref)) { return; }
      var now = a.yshift || 0, r = boxes[k], ya = fl[fa.yref.replace('y', 'yaxis')];
      var base = {left: r.left, right: r.right, top: r.top + now, bottom: r.bottom + now};  // at yshift 0
      var want = 0, hit = marks.filter(function (m) { return overlaps(base, m); });
      if (hit.length) {
        var gtop = gd.getBoundingClientRect().top, lo = ya ? gtop + ya._offset : -Infinity;
        var hi = ya ? lo + ya._length : Infinity;
        var m = hit[0], up = base.bottom - (m.top - CLEAR_PX), down = base.top - (m.bottom + CLEAR_PX);
        var fits = function (s) {
          var b = {left: base.left, right: base.right, top: base.top - s, bottom: base.bottom - s};
          return b.top >= lo && b.bottom <= hi && !marks.some(function (o) { return overlaps(b, o); })
            && !boxes.some(function (o, j) { return j !== k && overlaps(b, o); });
        };
        var ways = Math.abs(up) <= Math.abs(down) ? [up, down] : [down, up];
        want = ways.filter(fits)[0];
        if (want === undefined) { want = ways[0]; }
      }
      if (Math.abs(want - now) > 0.5) { upd['annotations[' + i + '].yshift'] = want; n++; }
    });
    if (n) { window.Plotly.relayout(gd, upd); }
  }

  function pin() {
    var gd = gdOf('stability')[1];
    if (!gd || !gd.data || !gd.data[0] || gd.data[0].type !== 'scatter3d' || !point) { return; }
    var meta = gd.layout && gd.layout.meta, t = gd.data[0];
    if (!meta || meta.zmax === undefined) { return; }
    if (t.x && t.x[0] === point.u_e && t.y && t.y[0] === point.gamma) { return; }
    window.Plotly.restyle(gd, {x: [[point.u_e, point.u_e]], y: [[point.gamma, point.gamma]],
                               z: [[0, meta.zmax]]}, [0]);
  }

  var surfaces = {};  // name -> surface-data of every surface this page has shown

  /* the stability figure shown: the |c_cr| map, or (view 'surface') its 3D surface with the pin
     at the selection; never the 3D figure the map carries (surface3d) */
  function stability(fig, view, selection) {
    if (!fig || !fig.data) { return fig; }
    if (view === 'surface' && fig.surface3d) { return withPin(fig.surface3d, selection); }
    return fig.surface3d ? {data: fig.data, layout: fig.layout} : fig;
  }

  function withPin(st, selection) {
    if (!st || !st.data || !st.data[0] || st.data[0].type !== 'scatter3d' || !selection) { return st; }
    var zmax = st.layout && st.layout.meta && st.layout.meta.zmax;
    var data = st.data.slice();
    data[0] = Object.assign({}, data[0], {x: [selection.u_e, selection.u_e],
                                          y: [selection.gamma, selection.gamma], z: [0, zmax]});
    return Object.assign({}, st, {data: data});
  }

  /* a figure with its optional trace groups shown or hidden (meta.group: 'eta', 'eta_te',
     'truncation') and the propulsion panel's title of the efficiency shown */
  function viewed(fig, eta, shade) {
    if (!fig || !fig.data) { return fig; }
    var on = {eta: eta !== 'eta_te', eta_te: eta === 'eta_te', truncation: shade};
    var data = fig.data.map(function (t) {
      var g = t.meta && t.meta.group;
      return g in on && t.visible !== on[g] ? Object.assign({}, t, {visible: on[g]}) : t;
    });
    var titles = fig.layout && fig.layout.meta && fig.layout.meta.titles, layout = fig.layout;
    if (titles && layout.annotations && layout.annotations.length) {
      var ann = layout.annotations.slice();
      ann[0] = Object.assign({}, ann[0], {text: titles[on.eta_te ? 'eta_te' : 'eta']});
      layout = Object.assign({}, layout, {annotations: ann});
    }
    return Object.assign({}, fig, {data: data, layout: layout});
  }

  /* Plotly.Plots.resize relayouts a graph to its container's size.  Dash's dcc.Graph calls it
     after a graph's first plot (and on every resize of its container), which on this page means
     a second layout pass of every figure at the first load although nothing changed size: a
     resize to the size the graph already has is skipped here (any real change goes through). */
  function guardResize(P) {
    if (!P || !P.Plots || P.Plots.__flutterGuard) { return; }
    var resize0 = P.Plots.resize;
    P.Plots.resize = function (gd) {
      var el = typeof gd === 'string' ? document.getElementById(gd) : gd;
      var fl = el && el._fullLayout;
      if (fl && el.layout && el.layout.autosize !== false && el.offsetParent !== null) {
        var cs = window.getComputedStyle(el);
        var w = parseFloat(cs.width) || el.clientWidth, h = parseFloat(cs.height) || el.clientHeight;
        if (Math.abs(w - fl.width) < 1 && Math.abs(h - fl.height) < 1) { return Promise.resolve(el); }
      }
      return resize0.apply(this, arguments);
    };
    P.Plots.__flutterGuard = true;
  }
  if (window.Plotly) {
    guardResize(window.Plotly);
  } else {  // plotly.js loads after this script (Dash loads it asynchronously): patch it on arrival
    var plotly;
    Object.defineProperty(window, 'Plotly', {configurable: true, enumerable: true,
      get: function () { return plotly; },
      set: function (v) { plotly = v; try { guardResize(v); } catch (e) { /* keep Plotly as it is */ } }});
  }

  /* whether the figures of the page have been drawn with their content (not the "loading…"
     placeholder the layout starts with) */
  var FIGURES = ['freq-map', 'stability', 'propulsion', 'argand', 'inspector'];
  function figuresDrawn() {
    return FIGURES.every(function (id) {
      var gd = gdOf(id)[1];
      if (!gd || !gd._fullLayout || gd.classList.contains('dash-graph--pending')) { return false; }
      var ann = gd.layout && gd.layout.annotations;
      return !(ann && ann.length === 1 && ann[0].text === 'loading…');
    });
  }
  var FRAME_WAIT_MS = 10000;  //: the 3D view is loaded at the latest this long after the page

  window.dash_clientside = Object.assign({}, window.dash_clientside);
  window.dash_clientside.flutter = {
    /* the surface figures: from the server (surface-data) or, for a surface seen before, from
       this page's copy (surfaceAsk then asks the server for nothing) */
    surfaces: function (key, data, eta, shade, view, cached, selection) {
      var C = window.dash_clientside, nu = C.no_update;
      var trig = (C.callback_context.triggered || []).map(function (t) { return t.prop_id; });
      var name = key ? key.name || key.key + '|' + key.beta : null;  // surface_name
      var on = (shade || []).indexOf('on') >= 0;
      var show = function (figs) {  // a figure a part does not carry (null) is left as it is
        return [figs[0] ? viewed(figs[0], eta, on) : nu, figs[1] ? stability(figs[1], view, selection) : nu,
                figs[2] ? viewed(figs[2], eta, on) : nu];
      };
      var names = nu, hit = name && surfaces[name];  // the page's copy of the key's surface
      if (trig.indexOf('surface-data.data') >= 0 && data) {
        var late = !data.final && surfaces[data.name];  // a part after the whole
        if (data.final && !surfaces[data.name]) {
          surfaces[data.name] = data;
          names = (cached || []).concat([data.name]);
        }
        if (data.name === name && !late) { return show(data.figures).concat([names, nu]); }
        // another surface's answer (an older key's), or a part after the whole: nothing to
        // draw, unless another input came in the same call (Dash merges the inputs that
        // changed while a call was pending: the new key, whose copy is shown below).  An older
        // key's background run wrote its status line as it ended: the shown surface's again
        var status = data.final && data.name !== name ? (hit ? hit.status : '') : nu;
        if (trig.length === 1) { return [nu, nu, nu, names, status]; }
      }
      if (!hit) { return [nu, nu, nu, names, nu]; }
      var figs = show(hit.figures);
      if (trig.indexOf('propulsion-eta.value') >= 0 && trig.length === 1) { figs[0] = figs[1] = nu; }
      if (trig.indexOf('truncation-shade.value') >= 0 && trig.length === 1) { figs[1] = figs[2] = nu; }
      if (trig.indexOf('stability-view.value') >= 0 && trig.length === 1) { figs[0] = figs[2] = nu; }
      return figs.concat([names, hit.status]);
    },
    /* the server is asked for a surface's figures only if this page has no copy of them (a
       callback of its own: Dash runs a callback once in a chain of callbacks, and the answer
       comes back to `surfaces`) */
    surfaceAsk: function (key) {
      var name = key ? key.name || key.key + '|' + key.beta : null;
      return name && !surfaces[name] ? {key: key.key, beta: key.beta, mu: key.mu, j: key.j, phi: key.phi, name: key.name}
        : window.dash_clientside.no_update;
    },
    /* the loci in u_e: asked for only while their tab is shown and the page has another beta's */
    flowAsk: function (key, tab, shown) {  /* shown: app/flow.py _shown */
      var C = window.dash_clientside;
      if (tab !== 'u_e' || !key) { return C.no_update; }
      var fin = key.mu !== undefined || key.j !== undefined || key.phi !== undefined;
      var ask = fin ? {beta: key.beta, mu: key.mu || 0, j: key.j || 0, phi: key.phi || 0} : {beta: key.beta};
      var id = fin ? [ask.beta, ask.mu, ask.j, ask.phi] : ask.beta;
      return JSON.stringify(id) === JSON.stringify(shown) ? C.no_update : ask;
    },
    /* the 3D view's address, once the page's figures are drawn: its client (a WebGL scene in
       the page's own main thread) starts after them, not in the middle of the first load */
    frame: function (session, port) {
      if (!session || !port) { return ''; }
      var h = window.location.hostname, base = window.location.protocol + '//' + h + ':' + port;
      var src = base + '/?websocket=' + encodeURIComponent('ws://' + h + ':' + port + '/session/' + session);
      var t0 = Date.now();
      return new Promise(function (resolve) {
        (function poll() {
          if (figuresDrawn() || Date.now() - t0 > FRAME_WAIT_MS) {
            window.requestAnimationFrame(function () { setTimeout(function () { resolve(src); }, 0); });
          } else {
            setTimeout(poll, 100);
          }
        })();
      });
    },
    markers: function (selection, fm, pr, st, gdrag, udrag) {
      var trig = (window.dash_clientside.callback_context.triggered || []).map(function (t) {
        return t.prop_id;
      });
      var dragged = trig.indexOf('gamma.drag_value') >= 0 || trig.indexOf('u_e.drag_value') >= 0;
      if (selection) {
        point = {gamma: selection.gamma, u_e: selection.u_e};
        if (dragged) {
          if (typeof gdrag === 'number') { point.gamma = gdrag; }
          if (typeof udrag === 'number') { point.u_e = udrag; }
        }
      }
      place('freq-map');
      place('stability');
      place('propulsion');
      setTimeout(pin, 0);  // with the 3D surface shown: its redraw after the page has painted the rest
      return window.dash_clientside.no_update;
    }
  };
})();
