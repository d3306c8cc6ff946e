"""
Tune the gains for a heavier arm
================================

The paper's gains were chosen for its 1 kg links. With 5 kg links (inertias ``m L^2 / 12``)
they no longer hold the arm on the path. :func:`avsc.tune` searches the law's gains
(``controller.*``, ``criterion.*``) with Optuna's CMA-ES; the arm and the scene stay as given.
Every candidate is a full simulation, scored by its RMS error over the second half plus small
penalties for chattering and peak torque (a collision or a divergence scores over 1 m).

To keep this example short the runs last 3 s, the arm starts on the desired path with the
reference model on it (``reference.start = "desired"``), and the study has 30 trials on one
process; ``avsc tune my_arm.toml --trials 200`` is the full study, with its folder of figures
and a ``tuned.toml``.
"""

import matplotlib.pyplot as plt

import avsc
from avsc.views.plots_compare import plot_tracking_error
from avsc.views.tune_plot import plot_history, plot_param_scores

I = 5.0 * 0.5**2 / 12
scene = [
    "robot.link_masses=[5, 5, 5]",
    f"robot.link_inertias=[{I}, {I}, {I}]",
    "robot.q0=[-0.6, 0.383, 1.589]",  # the end effector at x_d(0) = (1, 0.1) m, link 1 below the obstacle
    'reference.start="desired"',
    "simulation.duration=3",
]
study = avsc.tune("paper", fixed=scene, trials=30, workers=1, seed=0)
print(f"{len(study.rows)} trials in {study.wall_time:.1f} s; best: trial {study.best_trial},"
      f" score {study.best_value * 1e3:.2f} mm")

# %%
# The study
# ---------
# Trial 0 is the scenario's own gains (the paper's); every later one is asked from CMA-ES.
# Failed trials (here three that diverged; a collision fails a trial too) are crosses, scored
# above 1 m.

fig, ax = plt.subplots(figsize=(6, 3.5))
plot_history(study, ax=ax)
fig.tight_layout()

# %%
# Each gain against the score, the best trial ringed. With 30 trials in nine dimensions this
# shows where the good trials are, not the shape of the objective.

plot_param_scores(study)
plt.gcf().tight_layout()

# %%
# The best gains, and a run with them
# -----------------------------------
# ``study.best_params`` holds the best trial's gains by key, ``study.best`` is the scenario
# with them. Simulating it reproduces the best trial; ``study.tuned_toml()``
# (:func:`~avsc.studies.tune_output.tuned_toml`) writes it as a scenario file that ``extends``
# the input and sets the study's fixed keys too, for ``avsc run tuned.toml``.

for key, value in study.best_params.items():
    section, name = key.split(".")
    print(f"{key:26s} {value:10.4g}   (paper: {getattr(getattr(study.base, section), name):g})")

default = avsc.simulate(study.base)
tuned = avsc.simulate(study.best)
for label, res in (("paper's gains", default), ("tuned gains", tuned)):
    m = avsc.compute_metrics(res)
    print(f"{label:14s} RMS error over t >= 1.5 s: {m['rms_error_second_half_m'] * 1e3:7.2f} mm,"
          f" min clearance {m['min_clearance_m'] * 1e3:5.1f} mm, collision: {m['collision']}")
best_row = study.trials[study.best_trial]
print(f"the best trial's own RMS error: {best_row['rms_error_second_half_m'] * 1e3:.2f} mm")

print(study.tuned_toml())

fig, ax = plt.subplots(figsize=(7, 3.5))
plot_tracking_error([("paper's gains", default), ("tuned gains", tuned)], ax=ax)
fig.tight_layout()
