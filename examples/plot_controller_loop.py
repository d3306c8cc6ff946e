"""
Drive the controller from your own loop
=======================================

:class:`avsc.Controller` is the law as one call per control period, for a loop that is not
avsc's: your simulator, or a robot's torque callback. It is built from the scenario's
controller side only (link lengths, criterion, obstacle radii, path, reference model, gains),
never from the plant. Each :meth:`~avsc.Controller.step` takes the time, the measured joint
state and the obstacles' positions and velocities, and returns the torque to hold until the
next call (zero-order hold).

Here the loop is plain Python around the ``paper`` scene for 3 s: the obstacle "measurement"
is the scenario's obstacle motion (:class:`avsc.ObstacleMotion`), and the plant is the scene's
own RK4 plant (:func:`avsc.scene.plant`), which stands for your simulator (the controller never
sees it). With the torque held over each period this loop is the one :func:`avsc.simulate`
runs, so the two trajectories agree to rounding; in fact bit for bit. As in
:ref:`Fig. 7 <sphx_glr_auto_examples_plot_fig07_paper.py>`, 3 s from the stretched start is too
short to reach the eight; the torques show the law's switching at the 10 kHz control rate.
"""

import matplotlib.pyplot as plt
import numpy as np

import avsc

scenario = avsc.load_scenario("paper", ["simulation.duration=3"])
ctl = avsc.Controller.from_scenario(scenario)
plant = avsc.scene.plant(scenario)  # "your simulator", only to run a plant here; a robot has its own
obstacles = avsc.ObstacleMotion(scenario)  # "your obstacle measurement"
T, n_steps = ctl.T, plant.n_steps
print(f"n = {ctl.n} joints, {ctl.m} obstacle, control period T = {T * 1e3:g} ms, {n_steps} steps")

# %%
# The loop
# --------
# One call of ``step`` per period. The torque returned is the controller's own buffer,
# overwritten at the next call, so it is copied into the log, with the end-effector
# position [m] of the measured ``q`` (:meth:`~avsc.Controller.end_effector`).

q, dq = plant.q, plant.dq  # the plant's state, advanced in place
obs_pos, obs_vel = np.empty((ctl.m, 2)), np.empty((ctl.m, 2))
t_log, q_log, tau_log = np.empty(n_steps), np.empty((n_steps, ctl.n)), np.empty((n_steps, ctl.n))
p = np.empty((n_steps, 2))
ctl.reset(q, dq, t=0.0)
for k in range(n_steps):
    t = k * T
    obstacles(t, obs_pos, obs_vel)  # positions [m] and velocities [m/s], in place
    tau = ctl.step(t, q, dq, obs_pos, obs_vel)  # [N m]
    t_log[k], q_log[k], tau_log[k], p[k] = t, q, tau, ctl.end_effector()
    plant.advance(tau, obs_pos)  # your plant: the torque held constant over [t, t + T)

# %%
# Against ``avsc.simulate``
# -------------------------
# ``simulate`` logs every ``simulation.log_every``-th step of the same loop; compare those
# samples.

result = avsc.simulate(scenario)
every = scenario.simulation.log_every
joints = [f"q{i + 1}" for i in range(ctl.n)]
torques = [f"tau{i + 1}" for i in range(ctl.n)]
dq_max = np.abs(q_log[::every] - result.block(*joints)).max()
dtau_max = np.abs(tau_log[::every] - result.block(*torques)).max()
p_sim = result.block("x", "y")  # the simulator's log of the end effector
dp_max = np.abs(p[::every] - p_sim).max()
print(f"max |q - q_simulate| = {dq_max:.3g} rad, max |tau - tau_simulate| = {dtau_max:.3g} N m,"
      f" max |x - x_simulate| = {dp_max:.3g} m")

fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4.5))
ax1.plot(*result.block("x_d", "y_d").T, "--", color="0.5", lw=1, label="desired $x_d$")
ax1.plot(*p.T, color="C0", lw=2.5, alpha=0.5, label="own loop")
ax1.plot(*p_sim.T, color="k", lw=0.8, label="avsc.simulate")
ax1.set_xlabel("x [m]")
ax1.set_ylabel("y [m]")
ax1.set_aspect("equal", adjustable="datalim")
ax1.legend(fontsize=8)
for i in range(ctl.n):
    ax2.plot(t_log, tau_log[:, i], color=f"C{i}", lw=0.6, label=f"tau{i + 1}")
ax2.set_xlabel("t [s]")
ax2.set_ylabel("torque [N m]")
ax2.legend(fontsize=8)
fig.tight_layout()
