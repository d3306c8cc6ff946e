"""
Compare control laws under an unmodelled payload
================================================

The ``paper-payload`` scenario adds a 1 kg point mass at the end effector and viscous friction
of 0.5 N m s/rad on every joint, in the plant only. The paper's adaptive law (``avs``) does not
use a model; computed torque gets the *nominal* model (no payload, no friction), so the
difference is what the model error costs. :func:`avsc.studies.compare.controller_variants` gives
every law the same scenario with only ``controller.name`` changed. ``avsc compare
paper-payload`` runs all seven laws for 20 s.
"""

import matplotlib.pyplot as plt

import avsc
from avsc.studies.compare import controller_variants
from avsc.views.plots_compare import plot_clearance_link, plot_tracking_error

base = avsc.load_scenario("paper-payload", ["simulation.duration=4"])
laws = ["avs", "pd-sliding", "computed-torque"]
runs = [(name, avsc.simulate(sc)) for name, sc in zip(laws, controller_variants(base, laws))]

for name, res in runs:
    m = avsc.compute_metrics(res)
    print(
        f"{name:16s} {res.status:9s} RMS error t >= 2 s: {m['rms_error_second_half_m'] * 1e3:7.2f} mm"
        f"   min clearance: {m['min_clearance_m'] * 1e3:6.1f} mm"
    )

fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
plot_tracking_error(runs, ax=ax1)
plot_clearance_link(runs, ax=ax2, link=1)
fig.tight_layout()
