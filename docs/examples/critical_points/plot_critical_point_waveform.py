"""
Where does case 3 flutter, and what wave does it make?
======================================================

The critical point of case 3 (moment actuation fed back from the slope, c > 0) at the check
point gamma = 0.85, u_e = 5 of the model, and the travelling wave at the onset of flutter:
snapshots of the lateral displacement v(u, tau) = Re(f(u) e^(i Omega tau)) over one cycle.
"""
# %%
# The critical point and the onset waveform come from one call.
import matplotlib.pyplot as plt
import numpy as np

import solver

cp, wf = solver.waveform(solver.CASES[3], gamma=0.85, u_e=5.0)
print(f"{cp.kind} at c_cr = {cp.c_cr:.4f}, Omega_cr = {cp.omega_cr:.4f}, band {cp.band}, mode {cp.mode}")
print(f"k_bar = {wf.k_bar:.4f}, PSF = {wf.psf:.3f}, eta = {wf.eta:.3f}, eta_te = {wf.eta_te:.3f}")

# %%
# Snapshots at eight phases of one period (``Waveform.snapshots``): a wave travelling from the
# joint (u = 0) to the free end (u = 1) inside its envelope ``|f(u)|`` (black).
fig, ax = plt.subplots(figsize=(6.5, 3.8), layout="constrained")
for k, v in enumerate(wf.snapshots(8)):
    ax.plot(wf.u, v, color=plt.cm.viridis(k / 8), label=f"Omega tau = {k}pi/4")
ax.plot(wf.u, np.abs(wf.f), "k", lw=1)
ax.plot(wf.u, -np.abs(wf.f), "k", lw=1)
ax.set(xlabel="u = x / L (position along the beam)", ylabel="v(u, tau) / max |f|",
       title=f"case 3 at gamma = 0.85, u_e = 5: Omega_cr = {cp.omega_cr:.3f}")
ax.legend(fontsize=7, ncols=2, loc="lower left")
plt.show()

# %%
# The phase phi(u) = arg f(u) falls by k_bar from the joint to the free end; the spread of its
# slope ``dphi/du`` sets the phase smoothness factor PSF = min ``|dphi/du|`` / max ``|dphi/du|``.
fig, (ax_phase, ax_slope) = plt.subplots(1, 2, figsize=(8, 3.2), layout="constrained")
ax_phase.plot(wf.u, wf.phase - wf.phase[0], label="phi(u) - phi(0)")
ax_phase.plot(wf.u, -wf.k_bar * wf.u, "--", label="slope -k_bar")
ax_phase.set(xlabel="u = x / L", ylabel="phase (rad)", title=f"k_bar = {wf.k_bar:.3f}")
ax_phase.legend()
ax_slope.plot(wf.u, wf.dphase)
ax_slope.set(xlabel="u = x / L", ylabel="dphi/du (rad per unit length)", title=f"PSF = {wf.psf:.3f}")
plt.show()
