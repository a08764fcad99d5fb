/* The end body card (app/endbody.py): its sliders' changes, unless the page put them there, as
   end-change; the selection's view back into the sliders; the fin in SI units shown while the
   units card is open; the study's beam's critical curve over the frequency map (its trace group
   'study', hidden in the figure) shown or hidden by the toggle, in the browser (Plotly.restyle,
   again after every redraw of the map: no figure is sent for it). */
(function () {
  var NAMES = ['mu', 'j', 'phi'];
  var study = false;  // whether the study's curve is shown
  function C() { return window.dash_clientside; }
  function put(value, shown) { return value === shown ? C().no_update : value; }

  function apply() {
    var host = document.getElementById('freq-map');
    var gd = host && host.querySelector('.js-plotly-plot');
    if (!gd || !gd.data || !window.Plotly) { return; }
    if (!gd.__endbodyHooked && gd.on) {
      gd.__endbodyHooked = true;
      gd.on('plotly_afterplot', apply);
    }
    var idx = [];
    gd.data.forEach(function (t, i) {
      if (t.meta && t.meta.group === 'study' && (t.visible !== false) !== study) { idx.push(i); }
    });
    if (idx.length) { window.Plotly.restyle(gd, {visible: study}, idx); }
  }

  window.dash_clientside = Object.assign({}, window.dash_clientside);
  window.dash_clientside.endbody = {
    change: function (mu, j, phi, view) {
      var values = [mu, j, phi], shown = view && view.end, out = {}, any = false;
      NAMES.forEach(function (n, i) {
        if (typeof values[i] !== 'number' || (shown && shown[n] === values[i])) { return; }
        out[n] = values[i];
        any = true;
      });
      if (!any) { return C().no_update; }
      out.t = Date.now();
      return out;
    },
    sliders: function (view, mu, j, phi, text) {
      var nu = C().no_update, e = view && view.end;
      if (!e) { return [nu, nu, nu, nu]; }
      return [put(e.mu, mu), put(e.j, j), put(e.phi, phi), put(e.text, text)];
    },
    units: function (n) {
      return {display: (n || 0) % 2 === 1 ? 'block' : 'none'};
    },
    overlay: function (value) {
      study = (value || []).indexOf('on') >= 0;
      setTimeout(apply, 0);
      return C().no_update;
    }
  };
})();
