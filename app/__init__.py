"""Dash dashboard: critical surfaces, Argand loci, inspector, propulsion and the 3D beam (viser).

`python -m app` serves it.  Modules: `query` (selection <-> URL), `data` (atlas
and memoised solver calls, as plain records), the features, each with its layout piece,
callbacks and figures (`controls`, `surfaces`, `point`, `flow`, `beam`, `jobs`), what they
share (`common`, `figures`), `layout` (the page), `beam3d` (the viser scene), `server`
(the Dash app: `create_app` registers every feature's callbacks on that app).
No physics here: every number comes from `solver`.
"""
