"""
A Franka Panda passing a sphere
===============================

The built-in ``panda`` scenario runs the paper's law on a 7-DOF Franka Panda (a MuJoCo plant,
torque motors, the arm's own gravity compensation) at 1 kHz. The flange tracks a vertical
figure eight, 10 cm wide and 5 cm high, at a constant orientation, while a 5 cm sphere bounces
past the elbow; the barrier of the criterion keeps every link clear of it through the one
null-space coordinate h (k = n - 6 = 1). The law sees the arm's kinematics only, never its
masses.

Here the scene runs for 5 s instead of 20 s, with the same ``--set`` overrides the command
line takes; ``avsc run panda`` gives the full run and its figures. From t = 0.57 s to 2.7 s the
sphere is within d0 = 120 mm of links 2 to 4, and the barrier holds them near d0 (101 mm at
the closest). The reference model (eq. 8) starts at rest at the measured pose, so over 5 s
the flange is still catching up with the desired eight: the error against the reference model
``x_m``, which the law regulates, is already below a millimetre, the error against ``x_d`` is
not yet (0.32 mm over the second half of the 20 s run).
"""

import matplotlib.pyplot as plt

import avsc
from avsc.robot.load import load_arm
from avsc.views.spatial_plots import plot_arm, plot_clearance, plot_errors, plot_projections

scenario = avsc.load_scenario("panda", ["simulation.duration=5"])
result = avsc.simulate(scenario)
metrics = avsc.compute_metrics(result)

T_ms = scenario.simulation.control_period * 1e3
print(f"{scenario.robot.n} joints, control period {T_ms:g} ms, status: {result.status}")
print(f"RMS position error over t >= 2.5 s: vs x_d {metrics['rms_error_second_half_m'] * 1e3:.2f} mm,"
      f" vs x_m {metrics['rms_model_error_second_half_m'] * 1e3:.3f} mm")
print(f"RMS orientation error over t >= 2.5 s: {metrics['rms_orientation_error_second_half_rad'] * 1e3:.3f} mrad")
print(f"minimum clearance: {metrics['min_clearance_m'] * 1e3:.1f} mm (d0 = {scenario.criterion.d0 * 1e3:g} mm),"
      f" collision: {metrics['collision']}")
print(f"peak torque: {metrics['peak_torque']:.2f} N m")

# %%
# The path
# --------
# The flange against the desired eight, drawn in the plane of the eight (found from the
# desired path: here the y-z plane, seen upright), its distance from that plane, and in 3-D
# with the path of the sphere's centre.

fig = plt.figure(figsize=(9, 7), layout="constrained")
plot_projections(result, fig)

# %%
# The arm
# -------
# The arm from the side, the front and the top at the start, at its closest approach to the
# sphere and at the end, drawn from its kinematics at the logged joint angles.

fig = plt.figure(figsize=(12, 4.6), layout="constrained")
plot_arm(result, load_arm("panda").kin, fig)

# %%
# Clearance and errors
# --------------------
# The clearance of every link from the sphere (the dashed line is d0, where the barrier
# starts to push) and the position and orientation errors against the desired pose.

fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True, layout="constrained")
plot_clearance(result, ax=ax1)
plot_errors(result, ax=ax2)
ax2.set_ylim(1e-3, None)  # the orientation error starts at exactly 0
