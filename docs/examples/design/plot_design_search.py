"""
Which mechanism should I build for u_e = 5?
===========================================

:func:`solver.design` takes the critical point of each mechanism along its sensor positions at
one flow speed, keeps the flutter points with positive thrust and refines the best to a
continuous optimum. Here three mechanisms, ranked by the trailing-edge efficiency eta_te, and
the trade-off between efficiency and frequency (a low frequency is easier to actuate).
"""
# %%
import matplotlib.pyplot as plt

import solver

result = solver.design(u_e=5.0, objective="eta_te", mechanisms=[solver.CASES[3], solver.CASES[5],
                                                               solver.CASES[6]])
for c in result.candidates:
    print(f"{c.actuation}/{c.sensing}/{c.sign}: gamma = {c.gamma:.4f}, c_cr = {c.c_cr:.4g}, "
          f"Omega_cr = {c.omega_cr:.4g}, eta_te = {c.eta_te:.4f} ({c.grid})")

# %%
fig, ax = plt.subplots(figsize=(5.5, 3.8), layout="constrained")
for c in result.candidates:
    ax.plot(c.omega_cr, c.objective_value, "o", ms=8, label=f"{c.actuation}/{c.sensing}/{c.sign}")
front = sorted(result.pareto, key=lambda c: c.omega_cr)
ax.plot([c.omega_cr for c in front], [c.objective_value for c in front], "k--", lw=1, label="Pareto set")
ax.set(xlabel="Omega_cr (critical frequency)", ylabel="eta_te (trailing-edge efficiency)",
       title="design search at u_e = 5, beta = 0.9822")
ax.legend()
plt.show()
