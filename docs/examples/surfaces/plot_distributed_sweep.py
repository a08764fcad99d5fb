"""
A sweep on a Dask cluster
=========================

:func:`solver.run_sweep` cuts a (gamma, u_e) grid into chunks and runs them on a Dask
``distributed`` scheduler when given its address; the result is identical to the local run.
Here the cluster is a local one, two worker processes bound to 127.0.0.1, and the grid is
small. On real machines see the [cluster] extra and the security notes of the user guide.
"""
# %%
import dask
import matplotlib.pyplot as plt
import numpy as np
from distributed import LocalCluster

import solver

gamma = np.linspace(0.5, 0.9, 5)
u_e = np.linspace(3.0, 6.0, 4)
mech = solver.CASES[3]
# the worker processes are forked: a script without a `__main__` guard cannot be re-imported
# by spawned ones (a cluster of `dask worker` processes has no such limit)
dask.config.set({"distributed.worker.multiprocessing-method": "fork"})
with LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1",
                  dashboard_address="127.0.0.1:0") as cluster:
    (result,) = solver.run_sweep([mech], gamma, u_e, scheduler=cluster.scheduler_address,
                                 use_cache=False).values()
print(f"{result.mechanism.key}: {result.c_cr.size} points, {result.fallbacks} decided by the full tracer")

# %%
# The same grid in this process, for comparison: the numbers agree exactly.
(local,) = solver.sweep([mech], gamma, u_e).values()
print("identical c_cr:", np.array_equal(result.c_cr, local.c_cr, equal_nan=True))

# %%
fig, ax = plt.subplots(figsize=(5.5, 3.8), layout="constrained")
for j, column in enumerate(result.c_cr.T):
    ax.plot(result.gamma, column, "o-", label=f"u_e = {result.u_e[j]:g}")
ax.set(xlabel="gamma (sensor position)", ylabel="c_cr", title="case 3, computed on the cluster")
ax.legend()
plt.show()
