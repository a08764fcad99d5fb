/* The simulate card (app/simulate.py): Play advances the time slider in the browser (each
   value shows its frame in the 3D view); it stops at the end, and Play at the end starts again. */
window.dash_clientside = Object.assign({}, window.dash_clientside);
window.dash_clientside.simulate = {
  play: function (n, ticks, stopped, value, max) {
    var C = window.dash_clientside, nu = C.no_update;
    var trig = (C.callback_context.triggered || []).map(function (t) { return t.prop_id; });
    var v = typeof value === 'number' ? value : 0, top = typeof max === 'number' ? max : 0;
    var step = Math.max(1, Math.round(top / 100));  // a run plays in about 100 ticks (20 s)
    if (trig.indexOf('simulate-play.n_clicks') >= 0) {
      if (!stopped) { return [true, 'Play', nu]; }
      return [false, 'Pause', v >= top ? 0 : nu];
    }
    if (stopped) { return [nu, nu, nu]; }
    if (v + step >= top) { return [true, 'Play', top]; }
    return [nu, nu, v + step];
  }
};
