"""
A fin at the free end
=====================

The study's beam has a free end; its named future work is an end that is a fin, with mass,
rotary inertia and fluid forces. ``solver.EndBody(mu, j, phi)`` is such a body (docs/model.md
section 8): mass mu and rotary inertia j in the beam's units, and the end-force coefficient
phi = 1 - m_TE / m_e (0: the study's end; > 0 a narrower trailing edge; < 0 a fin wider than
the beam). Here case 3 at the check point gamma = 0.85, u_e = 5, with and without a light fin.
"""
# %%
# The natural frequencies at u_e = 0 (the branches and band edges of every result with that end
# body): the fin's mass and inertia lower them a little.
import matplotlib.pyplot as plt
import numpy as np

import solver

fin = solver.EndBody(mu=0.02, j=1e-5, phi=0.3)
free = solver.natural_frequencies("pinned", 6)
with_fin = solver.natural_frequencies("pinned", 6, fin)
for n, (a, b) in enumerate(zip(free, with_fin)):
    print(f"omega_{n}: free end {a:9.4f}, with the fin {b:9.4f}")

# %%
# The critical point: the same mode 0 flutters, at a much smaller gain.
mech = solver.CASES[3]
cp_free = solver.critical(mech, 0.85, 5.0)
cp_fin = solver.critical(mech, 0.85, 5.0, end=fin)
for name, cp in (("free end", cp_free), ("with the fin", cp_fin)):
    print(f"{name}: {cp.kind} at c_cr = {cp.c_cr:.4f}, Omega_cr = {cp.omega_cr:.4f}, mode {cp.mode}")

# %%
# c_cr over the end-force coefficient phi (mu, j fixed): feedback is needed only in a window of
# phi; outside it the flow alone destabilises the beam with this end (c_cr = 0, drawn at 0).
phis = np.linspace(-0.1, 0.45, 12)
points = [solver.critical(mech, 0.85, 5.0, end=solver.EndBody(0.02, 1e-5, p)) for p in phis]
c_cr = np.array([cp.c_cr for cp in points])
alone = np.array([cp.kind == "unstable_without_feedback" for cp in points])

fig, (ax_w, ax_c) = plt.subplots(1, 2, figsize=(8, 3.2), layout="constrained")
ax_w.plot(range(6), free, "o", label="free end")
ax_w.plot(range(6), with_fin, "x", label="with the fin")
ax_w.set(xlabel="branch j", ylabel="natural frequency omega_j", title="u_e = 0, pinned joint")
ax_w.legend()
ax_c.plot(phis[~alone], c_cr[~alone], "o-", label="flutter")
ax_c.plot(phis[alone], c_cr[alone], "s", color="C3", label="unstable without feedback")
ax_c.axhline(cp_free.c_cr, color="k", lw=1, ls="--", label="the study's free end")
ax_c.set(xlabel="phi (mu = 0.02, j = 1e-5)", ylabel="c_cr", title="case 3 at gamma = 0.85, u_e = 5")
ax_c.legend(fontsize=7)
plt.show()
