"""
Where does case 3 flutter over the whole domain?
================================================

The critical frequency Omega_cr(gamma, u_e) and the critical gain ``|c_cr|`` of case 3 from the
shipped atlas (all 12 mechanisms at steps 0.01 in gamma and 0.1 in u_e, beta = 0.9822), read
and verified against its checksums by :func:`solver.load_shipped_atlas`: no computation, so it is
instant.
"""
# %%
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import LogNorm

import solver

key = "moment/slope/+"
surface = solver.load_shipped_atlas([key])[key]
flutter = surface.kind == "flutter"  # the others: none, divergence, unstable_without_feedback, failed
print(f"{surface.gamma.size} x {surface.u_e.size} nodes, {flutter.mean():.1%} flutter")

# %%
# Colour maps over (u_e, gamma); where the point is not flutter the cell is blank.
fig, (ax_f, ax_c) = plt.subplots(1, 2, figsize=(9, 3.8), layout="constrained", sharey=True)
u_e, gamma = np.meshgrid(surface.u_e, surface.gamma)
freq = ax_f.pcolormesh(u_e, gamma, np.where(flutter, surface.omega_cr, np.nan), norm=LogNorm(),
                       cmap="viridis", shading="nearest")
fig.colorbar(freq, ax=ax_f, label="Omega_cr")
gain = ax_c.pcolormesh(u_e, gamma, np.where(flutter, np.abs(surface.c_cr), np.nan), norm=LogNorm(),
                       cmap="cividis", shading="nearest")
fig.colorbar(gain, ax=ax_c, label="|c_cr|")
ax_f.set(xlabel="u_e (flow speed)", ylabel="gamma (sensor position)", title="critical frequency")
ax_c.set(xlabel="u_e (flow speed)", title="critical gain")

# %%
# The same gain as a 3-D stability surface: below it the beam is stable.
fig3 = plt.figure(figsize=(6, 4.5), layout="constrained")
ax3 = fig3.add_subplot(projection="3d")
ax3.plot_surface(u_e, gamma, np.log10(np.where(flutter, np.abs(surface.c_cr), np.nan)),
                 cmap="cividis", rstride=2, cstride=2, linewidth=0)
ax3.set(xlabel="u_e", ylabel="gamma", zlabel="log10 |c_cr|", title="stability surface, case 3")
plt.show()
