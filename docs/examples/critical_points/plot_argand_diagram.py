"""
How do the eigenvalues move as the gain grows?
==============================================

The Argand diagram of case 2 (angle actuation fed back from the curvature, c < 0) at
gamma = 0.2, u_e = 8.87: the eigenfrequencies omega of every considered branch as the gain goes
from 0 to 1.2 c_cr. An eigenvalue below the real axis (Im omega < 0) grows: the crossing
marked by a star is the critical point.
"""
# %%
import matplotlib.pyplot as plt
import numpy as np

import solver

mech = solver.CASES[2]
cp = solver.critical(mech, gamma=0.2, u_e=8.87)
loci, crossings = solver.gain_loci(mech, gamma=0.2, u_e=8.87)
print(f"{cp.kind} at c_cr = {cp.c_cr:.4f}, Omega_cr = {cp.omega_cr:.4f} (mode {cp.mode})")
for x in crossings:
    print(f"crossing at c = {x.value:.4f}, omega = {x.omega.real:.4f}, mode {x.mode}, "
          f"{'destabilising' if x.destabilising else 'stabilising'}")

# %%
# Each locus is one smooth piece of a branch; the rings are the eigenvalues at c = 0.
fig, ax = plt.subplots(figsize=(6, 4.5), layout="constrained")
colours = {}
for lo in loci:
    colour = colours.setdefault(lo.mode, f"C{len(colours) % 10}")
    ax.plot(lo.omega.real, lo.omega.imag, color=colour, lw=1.2)
    ax.plot(lo.omega.real[0], lo.omega.imag[0], "o", mfc="none", color=colour)
ax.plot([x.omega.real for x in crossings], [0.0] * len(crossings), "kx", label="crossings")
ax.plot(cp.omega_cr, 0.0, "r*", ms=14, label=f"critical: c_cr = {cp.c_cr:.3f}")
ax.axhline(0.0, color="0.6", lw=0.8)
ax.axhspan(ax.get_ylim()[0], 0.0, color="red", alpha=0.05)
ax.set(xlabel="Re omega", ylabel="Im omega (below 0: growing)",
       title="Argand diagram in c, angle/curvature/- at gamma = 0.2, u_e = 8.87",
       xlim=(-0.5, 1.3 * max(np.nanmax(lo.omega.real) for lo in loci if lo.omega.size)))
ax.legend(loc="upper left")
plt.show()
