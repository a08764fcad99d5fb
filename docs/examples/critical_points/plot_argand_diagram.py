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
# Each locus is one smooth piece of a branch (a colour per branch); the rings are the
# eigenvalues at c = 0. Left: every branch; right: zoomed on the critical crossing, as the
# study draws it.
fig, (ax_all, ax_zoom) = plt.subplots(1, 2, figsize=(9, 4), layout="constrained")
colours = {}
for ax in (ax_all, ax_zoom):
    for lo in loci:
        colour = colours.setdefault(lo.mode, f"C{len(colours) % 10}")
        ax.plot(lo.omega.real, lo.omega.imag, color=colour, lw=1.2)
        ax.plot(lo.omega.real[0], lo.omega.imag[0], "o", mfc="none", color=colour)
    ax.plot([x.omega.real for x in crossings], [0.0] * len(crossings), "kx", label="crossings")
    ax.plot(cp.omega_cr, 0.0, "r*", ms=14, label=f"critical: c_cr = {cp.c_cr:.3f}")
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set(xlabel="Re omega", ylabel="Im omega (below 0: growing)")
ax_zoom.set(xlim=(cp.omega_cr - 10, cp.omega_cr + 10), ylim=(-3, 6), title=f"near Omega_cr = {cp.omega_cr:.3f}")
ax_zoom.axhspan(-3, 0.0, color="red", alpha=0.05)
ax_all.set_title("every considered branch")
ax_zoom.legend(loc="upper left")
fig.suptitle("Argand diagram in c: angle/curvature/- at gamma = 0.2, u_e = 8.87")
plt.show()
