/* The units panel (app/design.py): computed only while it is open (a click on its summary, or
   Enter on it, opens and closes it); closed, a new point asks nothing, and a closed panel is
   emptied, so that it never opens on another point's values. */
window.dash_clientside = Object.assign({}, window.dash_clientside);
window.dash_clientside.design = {
  units: function (key, n, rows) {
    var C = window.dash_clientside;
    if ((n || 0) % 2 === 1) { return [{key: key, n: n}, C.no_update]; }
    return [C.no_update, rows && rows.length ? [] : C.no_update];
  }
};
