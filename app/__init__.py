"""Dash dashboard: critical surfaces, Argand loci, inspector, propulsion and the 3D beam (viser).

`python -m app` serves it.  Modules: `query` (selection <-> URL), `data` (atlas
and memoised solver calls), `figures` (pure figure builders), `layout`,
`callbacks` (thin), `beam3d` (the viser scene), `server` (the Dash app).
No physics here: every number comes from `solver`.
"""
