"""
Compare control laws under an unmodelled payload
================================================

The ``paper-payload`` scenario adds a 1 kg point mass at the end effector and viscous friction
of 0.5 N m s/rad on every joint, in the plant only. The paper's adaptive law (``avs``) does not
use a model; computed torque gets the *nominal* model (no payload, no friction), so the
difference is what the model error costs. :func:`avsc.studies.compare.controller_variants` gives
every law the same scenario with only ``controller.name`` changed. ``avsc compare
paper-payload`` runs all seven laws for 20 s.

The run is 4 s long. From the paper's stretched start the reference model itself needs about
10 s to reach the eight, so the error against the desired path ``x_d`` is still large for every
law; the error against the reference model ``x_m``, which is what the laws regulate, already
separates them.
"""

import matplotlib.pyplot as plt

import avsc
from avsc.studies.compare import controller_variants
from avsc.views.plots_compare import plot_clearance_link, plot_model_error

base = avsc.load_scenario("paper-payload", ["simulation.duration=4"])
laws = ["avs", "pd-sliding", "computed-torque"]
runs = [(name, avsc.simulate(sc)) for name, sc in zip(laws, controller_variants(base, laws))]

for name, res in runs:
    m = avsc.compute_metrics(res)
    print(
        f"{name:16s} {res.status:9s} RMS over t >= 2 s: vs x_m {m['rms_model_error_second_half_m'] * 1e3:7.2f} mm,"
        f" vs x_d {m['rms_error_second_half_m'] * 1e3:7.2f} mm   min clearance: {m['min_clearance_m'] * 1e3:6.1f} mm"
    )

fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
plot_model_error(runs, ax=ax1)
plot_clearance_link(runs, ax=ax2, link=1)
fig.tight_layout()
