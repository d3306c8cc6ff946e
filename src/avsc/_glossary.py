"""The parameter descriptions shared by the docstrings of the package, one per meaning.

Each glossary serves one part of the package (:class:`avsc._paramdoc.Glossary`); its entries
are in alphabetical order.
"""
from __future__ import annotations

from ._paramdoc import Glossary

#: A planar arm, its dynamics, its reference and obstacles, the laws and the studies over them.
ARM = Glossary("""
A : (k, k) float array
    Symmetric positive semi-definite.
base : dict
    The base scenario as a dictionary (``Scenario.model_dump()``).
c : Controller
    The ``[controller]`` table.
code : int
    Dispatch code of the law.
control_period : float
    The control period ``T`` [s], > 0.
coul : (n,) float array
    Coulomb friction per joint [N m].
cp : (4,) float array
    ``[ct_Kp [1/s^2], ct_Kv [1/s], dls_sigma, dls_damping]``.
ddq : (n,) float array
    Output: joint accelerations [rad/s^2].
delta : float
    Time step of the difference [s].
dq : (n,) float array
    Joint rates [rad/s].
dt : float
    Time step [s].
dyn : (n, 4) float array
    Links ``[length, mass, com, inertia]`` (:func:`avsc.sim.models.link_table`).
est_aux : (1 + n,) float array
    ``[g, estimated viscous friction per joint...]`` [m/s^2, N m s/rad].
est_dyn : (n, 4) float array
    The controller's *estimated* link parameters (never the plant's), as ``dyn``.
executor : dask.distributed.Client, optional
    Run on this Dask cluster (``None``: the process pool).
g : float
    Gravity [m/s^2], acting along -y.
header : sequence of str
    Column names (:func:`table_rows`).
k : int
    Index of the control period (time ``k T``).
keys : sequence of str
    The swept keys.
kin : SpatialKin
    The arm's geometry.
L : (n,) float array
    Link lengths [m].
link : int
    Link index, 0-based.
M : (n, n) float array
    Estimated joint-space mass matrix [kg m^2].
m : int
    Number of obstacles.
met : dict
    The run's metrics (:func:`avsc.results.metrics.compute_metrics`).
model : (3,) float array
    ``[a1, a2, b]`` of the reference model (eq. 8).
n : int
    Number of joints.
o : (2,) float array
    Centre of the circle [m].
ob : Obstacle
    One ``[[obstacles]]`` entry.
opos : (m, 2) float array
    Obstacle centres [m].
orad : (m,) float array
    Obstacle radii [m].
ovel : (m, 2) float array
    Obstacle velocities [m/s].
P : (n+1, 2) float array
    Joint positions [m] (:func:`avsc.robot.kinematics.link_points`); row n is the
    end effector.
path : (10,) float array
    Packed desired path ``[kind, cx, cy, cz, ax, ay, az, f, phase, dim]``
    (:func:`avsc.control.reference.pack_path`).
progress : callable, optional
    ``progress(t_done, t_total)`` [s], called after every chunk.
q : (n,) float array
    Joint angles [rad].
R : float
    Radius of the circle [m].
r : (n,) float array
    Reference input.
ref : Reference
    The ``[reference]`` table.
ref_model : (3,) float array
    ``[a1, a2, b]`` of the reference model (eq. 8).
report : bool
    Write ``report.html``.
rows : sequence of sequence
    One row per run, in the order of ``header``.
sc : Scenario
    A validated scenario.
scenario : Scenario, str or Path
    See :func:`~avsc.scenario.as_scenario`.
scenarios : sequence of Scenario
seed : int
    Seed of the faults (``faults.seed``).
spec : EnvelopeSpec
    The map's axes and the obstacle's motion.
substeps : int
    Number of RK4 steps over ``dt``.
t : float
    Time [s].
tau : (n,) float array
    Applied joint torques [N m].
u : (n,) float array, out
    Joint torques [N m].
ustar : (n,) float array, out
    Extended-space control ``u*``.
V : (n, n) float array, out
    Orthonormal eigenvectors in the columns.
v_coul : float
    Velocity scale of the smooth Coulomb model [rad/s].
visc : (n,) float array
    Viscous friction per joint [N m s/rad].
w : (n,) float array, out
    Eigenvalues (unsorted).
workers : int or None
    Worker processes (None: :func:`avsc.studies.batch.default_workers`).
xm : (2n,) float array
    Reference-model state.
xs : (2n,) float array
    Measured extended state ``[X; Xdot]``.
""")

#: A spatial chain (MJCF/URDF): its kinematics and null space.
SPATIAL = Glossary("""
dJ : (n, m, n) float64 array
    ``dJ[k, :, j] = d J[:, j] / d q_k``.
dq : (n,) float64 array
    Joint rates [rad/s].
J : (m, n) float64 array, m = n - 1
    The Jacobian.
Jg : (6, n) float64 array
    Geometric Jacobian of the end effector.
kin : SpatialKin
    Geometry of the arm (``n`` joints).
N : (n, 1) float64 array
    Output: ``N[i, 0] = (-1)^i det(J without column i)``.
p : (n+1, 3) float64 array
    Frame origins [m] from :func:`frames_into` (uses ``p[n]``).
pe : (3,) float64 array
    The point [m] in the world, fixed to the last body (the end effector ``p[n]``).
perm : (n,) int64 array
    Scratch: the column permutation of the complete pivoting.
q : (n,) float64 array
    Joint angles [rad].
q0 : (n,) array_like
    Start joint angles [rad].
r : (3,) float64 array
    Rotation vector [rad].
sc : Scenario
    A validated scenario.
x : (6,) float64 array
    Pose task (uses the rotation vector ``x[3:]`` [rad]).
y : (n,) float64 array
    Scratch: the null vector of ``U`` in permuted order.
""")

#: Figures, animations, reports and the results they read.
VIEWS = Glossary("""
ax : matplotlib.axes.Axes, optional
    The axes to draw on; None makes a new figure.
fps : float, optional
    Frames per second of simulated time.
L : (n,) array
    Link lengths [m].
progress : callable, optional
    ``progress(frames_done, frames_total)``.
report : bool
    Write ``report.html``.
res : Result
    A run, from :func:`avsc.simulate` or :func:`avsc.load_run`.
runs : sequence of (str, Result)
    ``(label, run)`` pairs, one per law, all on the same scenario.
size : (int, int), optional
    Frame width and height [px].
table : dict
    The columns of a ``sweep.csv`` (:func:`read_table`).
""")

#: The deployed controller, its UDP protocol and its run logs.
DEPLOY = Glossary("""
dim : int, default 2
    Obstacle coordinates (2 planar, 3 spatial).
figures : bool, default True
    Write the run's figures.
kappa : (r, 8) float array, optional
    Adaptive gains ``kappa_hat`` (eq. 16).
kappa0 : (8,) array
    ``kappa_hat(0)``.
kind : int
    ``STATE``, ``TORQUE``, ``HELLO`` or ``END``.
max_gap : float
    Longest time between two calls [s].
out : str or path
    The run folder to write (:func:`avsc.deploy.runlog.write_run`).
overrides : sequence of str, optional
    ``section.key=value`` items applied to a name or a path, as ``--set``.
quiet : bool, default False
    Print no summary.
realtime : int, optional
    Ask for ``SCHED_FIFO`` at this priority (1-99) once the kernels are compiled
    (:func:`avsc.deploy.protocol.set_realtime`); None keeps the normal scheduling.
ref_model : (3,) array
    Reference model ``[a1, a2, b]`` (eq. 8).
report : bool, default True
    Write ``report.html``.
s : (r, n) float array, optional
    Switching vector.
sc : avsc.scenario.Scenario
    A validated spatial scenario.
T : float
    Nominal control period [s].
t : (r,) float array
    Times [s].
tau : (r, n) float array
    Torques [N m].
""")

#: The subcommands of ``avsc``.
CLI = Glossary("""
p : argparse.ArgumentParser
    The subcommand's parser.
quiet : bool
    Say nothing.
sub : argparse._SubParsersAction
    What ``ArgumentParser.add_subparsers`` returned.
""")

#: The ``cmd_*`` functions of the subcommands: the parsed arguments in, the exit status out.
COMMAND = CLI.but("""
args : argparse.Namespace
    The parsed command line (the subcommand's ``--help`` lists the options).
""", returns="""
int
    The exit status.
""")

#: The spatial arm's figures against time, each of which returns the axes it drew on.
SPATIAL_PLOTS = VIEWS.but("""
ax : matplotlib.axes.Axes, optional
    The axes to draw on; new axes in a new figure when omitted.
res : Result
    A spatial arm's run (columns of :func:`avsc.sim.spatial_loop.spatial_columns`).
""", returns="""
matplotlib.axes.Axes
    The axes drawn on.
""")
