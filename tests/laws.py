"""The six feedback laws once each, with their pytest ids, for the modules that test every law
(imported as `laws`, as `support` is)."""
import solver

BETA = solver.BETA_REF
LAWS = [solver.Law(a, s) for a in solver.ACTUATIONS for s in solver.SENSINGS]
LAW_IDS = [f"{law.actuation}-{law.sensing}" for law in LAWS]
