"""
How large does the flutter grow?
================================

Above the critical gain c_cr the linear beam's oscillation grows for ever; a real actuator
saturates, so the command is h = S sat(c s / S) and the motion settles on a limit cycle. The
harmonic balance predicts it: the sensed signal's odd harmonics and the frequency at which the
beam's exact linear response to the saturated command's harmonics gives the signal back
(``harmonics=1`` is the first-harmonic describing function, where the saturation's effective gain
``c N(|c| X / S)`` falls back to c_cr at Omega_cr). Here case 5 (moment actuation fed back from
the displacement, c > 0) at gamma = 1, u_e = 2, with the command v''(0) limited to S = 0.5 (a
motor of torque limit T_max = S EI / L), first by the harmonic balance over c / c_cr, then by a
simulation in the time domain at c = 1.5 c_cr.
"""
# %%
# The cycle for a few gains above c_cr: its sensed amplitude (the peak of s) grows with c / c_cr,
# its thrust with the square of the amplitude (``LimitCycle.thrust_te``, in m_e L^2 / T^2); the
# describing function's amplitude (``harmonics=1``) is smaller, by 0.3-5 % here.
import matplotlib.pyplot as plt
import numpy as np

import solver

mech, gamma, u_e, S = solver.CASES[5], 1.0, 2.0, 0.5
ratios = np.array([1.1, 1.25, 1.5, 2.0, 3.0])
cycles = [solver.limit_cycle(mech, gamma, u_e, limit=S, c_ratio=r) for r in ratios]
for r, lc in zip(ratios, cycles):
    df = solver.limit_cycle(mech, gamma, u_e, limit=S, c_ratio=r, harmonics=1)
    print(f"c / c_cr = {r:4.2f}: X = {lc.amplitude_sensed:.4f} (describing function {df.amplitude_sensed:.4f}), "
          f"|v(1)| = {lc.tip_amplitude:.4f} L, thrust_te = {lc.thrust_te:.4f}, Omega = {lc.omega:.4f}")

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
# saturates, then settles on the harmonic balance's amplitude.
lc = cycles[2]  # c = 1.5 c_cr
sim = solver.simulate(mech.law, gamma, u_e, lc.c, limit=S)
sigma = -sim.omega_discrete.imag
print(f"simulated: X = {sim.amplitude_sensed:.4f} (settled: {sim.settled}), Omega = {sim.frequency:.4f}; "
      f"harmonic balance: X = {lc.amplitude_sensed:.4f}, Omega = {lc.omega:.4f}")
print(f"mean powers over the last period: joint {sim.power_actuator:.5f}, trailing edge {sim.power_te:.5f}")

fig, ax = plt.subplots(figsize=(7, 3.4), layout="constrained")
ax.plot(sim.time, sim.sensed, lw=0.8, label="sensed displacement s(tau) = v(1, tau)")
grow = sim.time <= sim.time[np.argmax(np.abs(sim.sensed) > 0.9 * lc.amplitude_sensed)]
s0 = abs(sim.sensed[0])
ax.plot(sim.time[grow], s0 * np.exp(sigma * sim.time[grow]), "k--", lw=1, label="e^(sigma tau), linear theory")
ax.axhline(lc.amplitude_sensed, color="C3", lw=1, label="harmonic balance X")
ax.axhline(-lc.amplitude_sensed, color="C3", lw=1)
ax.set(xlabel="tau (time / T)", ylabel="s = v(1, tau) / L", title=f"case 5 at gamma = 1, u_e = 2, c = 1.5 c_cr, S = {S}")
ax.legend(fontsize=7, loc="lower left")
plt.show()
