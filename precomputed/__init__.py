"""The shipped data of beam-flutter (no code): `atlas/`, the critical surfaces of all 12
mechanisms, written by `python -m solver atlas` and read, checksum-verified, by
`solver.load_shipped_atlas`.

A package of its own (a top-level folder of the repository beside `solver/` and `app/`) so
that an editable install, a plain clone and a wheel all find it with importlib.resources."""
