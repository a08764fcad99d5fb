"""
How large does the flutter grow?
================================

Above the critical gain c_cr the linear beam's oscillation grows for ever; a real actuator
saturates, so the command is h = S sat(c s / S) and the motion settles on a limit cycle. The
describing function predicts its size: the sensed amplitude X where the saturation's effective
gain ``c N(|c| X / S)`` falls back to c_cr. Here case 5 (moment actuation fed back from the
displacement, c > 0) at gamma = 1, u_e = 2, with the command v''(0) limited to S = 0.5 (a motor
of torque limit T_max = S EI / L), first by the describing function over c / c_cr, then by a
simulation in the time domain at c = 1.5 c_cr.
"""
# %%
# The describing function's cycle for a few gains above c_cr: its sensed amplitude
# ``X = a S / |c|`` with N(a) = c_cr / c grows with c / c_cr towards 4 S / (pi c_cr) (N(a) ~ 4 / (pi a)
# for large a), its thrust with the square of the amplitude (``LimitCycle.thrust_te``, in
# m_e L^2 / T^2); the frequency stays Omega_cr.
import matplotlib.pyplot as plt
import numpy as np

import solver

mech, gamma, u_e, S = solver.CASES[5], 1.0, 2.0, 0.5
ratios = np.array([1.1, 1.25, 1.5, 2.0, 3.0])
cycles = [solver.limit_cycle(mech, gamma, u_e, limit=S, c_ratio=r) for r in ratios]
for r, lc in zip(ratios, cycles):
    print(f"c / c_cr = {r:4.2f}: X = {lc.amplitude_sensed:.4f}, |v(1)| = {lc.tip_amplitude:.4f} L, "
          f"thrust_te = {lc.thrust_te:.4f}, Omega = {lc.omega:.4f}")

fig, (ax_a, ax_t) = plt.subplots(1, 2, figsize=(8, 3.2), layout="constrained")
ax_a.plot(ratios, [lc.tip_amplitude for lc in cycles], "o-")
ax_a.set(xlabel="c / c_cr", ylabel="tip amplitude |v(1)| / L", title=f"limit cycles, S = {S}")
ax_t.plot(ratios, [lc.thrust_te for lc in cycles], "o-")
ax_t.set(xlabel="c / c_cr", ylabel="thrust_te (m_e L^2 / T^2)", title="trailing-edge thrust")
plt.show()

# %%
# The same beam in the time domain (``solver.simulate``: a Legendre Galerkin beam integrated by
# Radau, regime by regime of the saturation) from its least stable mode at 1e-3 of the limit:
# the sensed displacement grows as e^(sigma tau) (sigma = -Im omega of that mode) until the command
# saturates, then settles close to the describing function's amplitude.
lc = cycles[2]  # c = 1.5 c_cr
sim = solver.simulate(mech.law, gamma, u_e, lc.c, limit=S)
sigma = -sim.omega_discrete.imag
print(f"simulated: X = {sim.amplitude_sensed:.4f} (settled: {sim.settled}), Omega = {sim.frequency:.4f}; "
      f"describing function: X = {lc.amplitude_sensed:.4f}, Omega = {lc.omega:.4f}")
print(f"mean powers over the last period: joint {sim.power_actuator:.5f}, trailing edge {sim.power_te:.5f}")

fig, ax = plt.subplots(figsize=(7, 3.4), layout="constrained")
ax.plot(sim.time, sim.sensed, lw=0.8, label="sensed displacement s(tau) = v(1, tau)")
grow = sim.time <= sim.time[np.argmax(np.abs(sim.sensed) > 0.9 * lc.amplitude_sensed)]
s0 = abs(sim.sensed[0])
ax.plot(sim.time[grow], s0 * np.exp(sigma * sim.time[grow]), "k--", lw=1, label="e^(sigma tau), linear theory")
ax.axhline(lc.amplitude_sensed, color="C3", lw=1, label="describing function X")
ax.axhline(-lc.amplitude_sensed, color="C3", lw=1)
ax.set(xlabel="tau (time / T)", ylabel="s = v(1, tau) / L", title=f"case 5 at gamma = 1, u_e = 2, c = 1.5 c_cr, S = {S}")
ax.legend(fontsize=7, loc="lower left")
plt.show()
