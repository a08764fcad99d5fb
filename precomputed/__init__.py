"""The shipped data of beam-flutter (no code): `atlas/`, the critical surfaces of all 12
mechanisms (`python -m solver atlas`, read by `solver.load_shipped_atlas`), and `flow/`, the
loci in u_e at c = 0 of the pinned-free beam and the cantilever at the atlas' beta
(`python -m solver atlas --flow`, read by `solver.load_shipped_flow`); both verified against
the SHA-256 in their manifests.

A package of its own (a top-level folder of the repository beside `solver/` and `app/`) so
that an editable install, a plain clone and a wheel all find it with importlib.resources."""
