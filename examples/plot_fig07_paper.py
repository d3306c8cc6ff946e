"""
Reproduce Fig. 7: the end-effector path
=======================================

The ``paper`` scenario is the paper's Section 4: a three-link arm starting stretched (a
singular pose) tracks an eight-shaped path while link 1 avoids an obstacle bouncing onto it.
Here it runs for 6 s instead of 20 s, so the path has only started to settle on the eight;
``avsc run paper`` gives the full run and its figures.
"""

import matplotlib.pyplot as plt

import avsc
from avsc.views.plots import plot_path

scenario = avsc.load_scenario("paper", ["simulation.duration=6"])
result = avsc.simulate(scenario)
metrics = avsc.compute_metrics(result)
print(f"status: {result.status}")
print(f"RMS error over t >= 3 s: {metrics['rms_error_second_half_m'] * 1e3:.2f} mm")
print(f"minimum clearance of link 1: {metrics['min_clearance_per_link_m'][0] * 1e3:.1f} mm")

fig, ax = plt.subplots(figsize=(5, 5))
plot_path(result, ax=ax)
ax.set_title("Fig. 7: end-effector path (6 s)")
fig.tight_layout()
