"""Figure docs/h_axis_divergence.png: the h-axis just before the paper's law diverges.

The scene is ``paper`` with the obstacle moved into link 1's sweep
(``obstacles.0.position = [0.3, -0.45]``) and the paper's law as printed
(cubic barrier, ``h_normalize = 0``, ``h_scale = 1``).  Run from the repository root::

    python docs/h_axis_divergence.py
"""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from avsc import load_scenario, simulate  # noqa: E402
from avsc.studies.hdiag import h_axis_trace, plot_h_axis  # noqa: E402

sc = load_scenario("paper", ["simulation.duration=0.6", "obstacles.0.position=[0.3,-0.45]"])
res = simulate(sc, keep=True)
tr = h_axis_trace(res, every=2)
fig, axes = plt.subplots(4, 1, figsize=(7, 9), sharex=True)
plot_h_axis(tr, axes=axes, label=f"obstacle at [0.3, -0.45], paper's law: diverged at t = {res.t_end:.3f} s")
fig.tight_layout()
fig.savefig("docs/h_axis_divergence.png", dpi=110)
