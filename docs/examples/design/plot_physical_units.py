"""
What is case 3 in SI units?
===========================

A silicone strip 0.2 m long, 20 mm wide, 1 mm thick (E = 2 MPa, 1100 kg/m^3) in water:
:func:`solver.dimensional` gives its non-dimensional groups, and its methods turn a critical
point into a gain in the law's unit, a frequency in Hz and a wave speed in m/s. Here the
critical frequency of case 3 at gamma = 0.85 as the water speed grows.
"""
# %%
import matplotlib.pyplot as plt
import numpy as np

import solver

def beam_at(flow_speed):
    return solver.dimensional(length=0.2, width=0.02, thickness=1e-3, youngs_modulus=2e6,
                              beam_density=1100, fluid_density=1000, flow_speed=flow_speed)

beam = beam_at(0.1)
print(f"EI = {beam.EI:.4g} N m^2, beta = {beam.beta:.4f}, u_e = {beam.u_e:.4f}, T = {beam.time_scale:.4g} s")

# %%
# The critical point at each water speed, at this beam's own beta.
speeds = np.linspace(0.05, 0.2, 6)
rows = []
for speed in speeds:
    b = beam_at(speed)
    cp = solver.critical(solver.CASES[3], gamma=0.85, u_e=b.u_e, beta=b.beta)
    gain, unit = b.gain(solver.CASES[3].law, cp.c_cr)
    rows.append((b.frequency_hz(cp.omega_cr), gain))
    print(f"U_e = {speed:.3f} m/s: u_e = {b.u_e:.3f}, {cp.kind}, f = {rows[-1][0]:.3f} Hz, "
          f"C = {gain:.4g} {unit}")

# %%
hz, gain = np.array(rows).T
fig, ax = plt.subplots(figsize=(5.5, 3.8), layout="constrained")
ax.plot(speeds, hz, "o-")
ax.set(xlabel="U_e (flow speed, m/s)", ylabel="critical frequency (Hz)",
       title="case 3 at gamma = 0.85, 0.2 m silicone strip in water")
plt.show()
