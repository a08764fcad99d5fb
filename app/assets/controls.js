/* The controls and the selection (app/controls.py): each control's change, unless the page put
   it there, travels to the server as control-change; the selection's view (what the controls
   show, computed by the server) comes back into the controls, each value only where the
   control shows another (a control set to what it shows already sends nothing). */
(function () {
  function C() { return window.dash_clientside; }
  function triggered() {
    return (C().callback_context.triggered || []).map(function (t) { return t.prop_id; });
  }
  function same(a, b) { return JSON.stringify(a) === JSON.stringify(b); }
  function put(value, shown) { return same(value, shown) ? C().no_update : value; }
  //: the view's value each control shows (its name in control-change: its id, argand-tabs' is tab)
  var SHOWN = {'case': function (v) { return v['case']; }, actuation: function (v) { return v.actuation; },
               sensing: function (v) { return v.sensing; }, sign: function (v) { return v.sign; },
               gamma: function (v) { return v.gamma.value; }, u_e: function (v) { return v.u_e.value; },
               beta: function (v) { return v.beta; }, mode: function (v) { return v.mode; },
               tab: function (v) { return v.tab; }};
  var NAMES = ['case', 'actuation', 'sensing', 'sign', 'gamma', 'u_e', 'beta', 'mode', 'tab'];

  window.dash_clientside = Object.assign({}, window.dash_clientside);
  window.dash_clientside.controls = {
    /* {name: value} of the controls that changed (the address: url; url-check: the address the
       layout was not built for), none that shows its view's value already */
    change: function (search, check) {
      var values = Array.prototype.slice.call(arguments, 2, 2 + NAMES.length);
      var view = arguments[2 + NAMES.length];
      var trig = triggered(), out = {}, any = false;
      if (trig.indexOf('url-check.data') >= 0 && check && typeof check === 'object') {
        return {url: check.search, t: Date.now()};
      }
      if (trig.indexOf('url.search') >= 0) {
        if (view && (search || '') === view.query) { return C().no_update; }  // the page's own
        return {url: search, t: Date.now()};
      }
      trig.forEach(function (p) {
        var id = p.split('.')[0], name = id === 'argand-tabs' ? 'tab' : id, i = NAMES.indexOf(name);
        if (i < 0) { return; }
        if (view && same(values[i], SHOWN[name](view))) { return; }
        out[name] = values[i];
        any = true;
      });
      if (!any) { return C().no_update; }
      out.t = Date.now();  // a new change each time (the same value again after a put-back)
      return out;
    },
    mechanism: function (view, kase, actuation, sensing, sign) {
      if (!view) { return [C().no_update, C().no_update, C().no_update, C().no_update]; }
      return [put(view['case'], kase), put(view.actuation, actuation), put(view.sensing, sensing),
              put(view.sign, sign)];
    },
    slider: function (view, id, value, min, max) {
      var nu = C().no_update, s = view && view[id];
      if (!s) { return [nu, nu, nu, nu]; }
      var moved = s.min !== min || s.max !== max;
      return [put(s.value, value), moved ? s.min : nu, moved ? s.max : nu, moved ? s.marks : nu];
    },
    point: function (view, search, beta, text) {
      var nu = C().no_update;
      if (!view) { return [nu, nu, nu]; }
      return [put(view.query, search), put(view.beta, beta), put(view.point_text, text)];
    },
    /* the inspector's branch picker and the Argand card's tab (app/point.py) */
    inspector: function (view, mode, options, tab) {
      var nu = C().no_update;
      if (!view) { return [nu, nu, nu]; }
      return [put(view.mode, mode), put(view.mode_options, options), put(view.tab, tab)];
    },
    /* once, at the page's load: the layout's selection into the features' stores; where the
       address is not the layout's canonical query (or the layout did not know it), url-check */
    boot: function (boot) {
      var nu = C().no_update;
      var search = window.location.search === '?' ? '' : window.location.search;
      var check = boot && boot.query === search ? nu : {search: search};
      if (!boot) { return [nu, nu, nu, nu, check]; }
      return [boot.selection, boot.view, boot['surface-key'], boot['point-key'], check];
    },
    /* a slider's drag_value also follows every value the page sets (a map click, a case switch:
       the selection has it already): only a thumb away from the selection (dragged, or moved
       by a key before the selection's answer) asks the server for the metrics under it */
    drag: function (g, u, sel) {
      if (!sel) { return C().no_update; }
      var moved = (typeof g === 'number' && g !== sel.gamma) || (typeof u === 'number' && u !== sel.u_e);
      return moved ? {gamma: g, u_e: u} : C().no_update;
    }
  };
})();
