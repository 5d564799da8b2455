"""Sweep the formation size ``a`` on ``paper-fig11`` and plot the formation error and elapsed time.

    python examples/python/sweep_a.py [OUT.png]     (needs matplotlib)
"""

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import vrcsim

sizes = np.linspace(0.6, 1.4, 9)
rms, elapsed = [], []
for a in sizes:
    w = vrcsim.World("paper-fig11", overrides={"formation.a": float(a)})
    w.run()
    s = w.summary()
    rms.append(s["formation_error_rms_m"] or np.nan)
    elapsed.append(s["elapsed_s"] or np.nan)

fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(6, 5))
ax1.plot(sizes, rms, "o-")
ax1.set_ylabel("formation error RMS (m)")
ax2.plot(sizes, elapsed, "o-")
ax2.set_ylabel("elapsed (s)")
ax2.set_xlabel("a (m)")
fig.suptitle("paper-fig11: the formation size a")
out = sys.argv[1] if len(sys.argv) > 1 else "sweep_a.png"
fig.savefig(out, dpi=100)
print(f"wrote {out}")
