"""
Your own planar arm: four links
===============================

Any planar arm is a scenario: give one entry per link for the lengths, masses, centres of mass
and inertias (here uniform rods, ``I = m L^2 / 12`` about the centre of mass); the friction
lists default to zeros of the right length. The law sees only the link lengths. The arm starts
on the desired path, x_d(0) = (1, 0.1) m, with link 1 below the obstacle, and the reference model
starts on the desired trajectory (``reference.start = "desired"``): from the stretched start of
the paper the reference model itself takes about 10 s to reach the eight.
With n = 4 there are two null-space coordinates ``h1, h2``; the criterion keeps links 1 and 2
clear of the obstacle. The same keys work in a TOML file, e.g. ``extends = "paper"`` followed by
a ``[robot]`` table, run with ``avsc run my-arm.toml``.
"""

import matplotlib.pyplot as plt

import avsc
from avsc.views.plots import plot_h, plot_path

L = [0.45, 0.4, 0.35, 0.3]
m = [1.2, 1.0, 0.8, 0.6]
overrides = [
    "name=four-links",
    f"robot.link_lengths={L}",
    f"robot.link_masses={m}",
    f"robot.link_com={[x / 2 for x in L]}",
    f"robot.link_inertias={[mi * li**2 / 12 for mi, li in zip(m, L)]}",
    "robot.q0=[-0.943, 0.81, 0.835, 0.626]",
    'reference.start="desired"',
    "obstacles.0.links=[1, 2]",
    "simulation.duration=4",
]
scenario = avsc.load_scenario("paper", overrides)
result = avsc.simulate(scenario)
metrics = avsc.compute_metrics(result)
print(f"n = {scenario.robot.n} joints, status: {result.status}")
print(f"RMS error over t >= 2 s: {metrics['rms_error_second_half_m'] * 1e3:.2f} mm")
print(f"minimum clearance per link [mm]: {[round(c * 1e3, 1) for c in metrics['min_clearance_per_link_m']]}")

fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4.5))
plot_path(result, ax=ax1)
plot_h(result, ax=ax2)
fig.tight_layout()
