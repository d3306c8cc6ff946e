"""MuJoCo as the plant (``plant.engine = "mujoco"``).

The arm is the MJCF model of :func:`avsc.robot.mjcf.arm_mjcf`, stepped by
MuJoCo's own RK4 integrator (``mj_step``, ``plant_substeps`` steps of
``control_period / plant_substeps`` per control period).  The controller side
is the compiled code of the built-in loop, called in the same order as
:func:`avsc.sim.loop.run_chunk`:

1. :func:`~avsc.sim.loop.controller_sample` and :func:`~avsc.sim.loop.log_sample`
   at ``t = kT``;
2. the torque goes to the motors (``d.ctrl``), the obstacles' states at
   ``kT`` to their mocap bodies, and both are held while MuJoCo steps;
3. ``(q, dq)`` is read back from ``d.qpos, d.qvel``;
4. :func:`~avsc.sim.loop.advance_controller_state`, :func:`~avsc.sim.loop.check_state`.

The whole chunk is one compiled call: ``mj_step`` is called by address from
the compiled loop (:mod:`avsc.sim.engines.native`), so no Python runs per step.

Friction: viscous friction is MuJoCo's joint damping.  The smooth Coulomb
friction ``-f tanh(dq / v_c)`` of the built-in plant has no MuJoCo element, so
it is added to ``qfrc_passive`` by a compiled passive-force callback
(``mjcb_passive``), which MuJoCo calls at every RK4 stage with that stage's
velocity: both engines then integrate the same differential equation.  The
callback is global to the MuJoCo library; it is installed only while a run
with Coulomb friction steps, acts on that run's ``MjData`` only and restores
the previous callback afterwards (one such run at a time per process).
"""
from __future__ import annotations

import ctypes
from contextlib import contextmanager
from pathlib import Path
from typing import Callable, Iterator

import numpy as np
from numba import carray, cfunc, njit, types

from ..loop import (STATUS_OK, advance_controller_state, check_state, check_torque, contact_ws, controller_sample,
                    log_sample)
from ...robot.mjcf import arm_mjcf
from ...scenario import Scenario, ScenarioError
from .native import address_to_voidptr, call_void_pp, voidptr_to_address
from ..._glossary import ARM

INSTALL_HINT = "pip install 'avsc[mujoco]'"


def import_mujoco():
    """The ``mujoco`` module, or a one-line :class:`ScenarioError` saying how to install it."""
    try:
        import mujoco
    except ImportError:
        raise ScenarioError(
            f'plant.engine = "mujoco": MuJoCo is not installed; install it with {INSTALL_HINT}'
        ) from None
    return mujoco


def _libmujoco(mujoco) -> ctypes.CDLL:
    """The MuJoCo shared library that the ``mujoco`` bindings use (the same loaded instance)."""
    folder = Path(mujoco.__file__).parent
    for pattern in ("libmujoco.so*", "libmujoco*.dylib", "mujoco.dll"):
        found = sorted(folder.glob(pattern))
        if found:
            return ctypes.CDLL(str(found[0]))
    raise ScenarioError(f'plant.engine = "mujoco": no MuJoCo shared library next to {mujoco.__file__}')


@ARM
def build_model(sc: Scenario):
    """Compile the scenario's MJCF: ``(MjModel, MjData, xml)``.

    Raises
    ------
    ScenarioError
        One line, if MuJoCo is missing or cannot represent the scenario.
    """
    mujoco = import_mujoco()
    xml = arm_mjcf(sc)
    try:
        model = mujoco.MjModel.from_xml_string(xml)
    except ValueError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ScenarioError(f'plant.engine = "mujoco": MuJoCo cannot represent this scenario ({first})') from None
    data = mujoco.MjData(model)
    return model, data, xml


# --- Coulomb friction: a compiled passive-force callback --------------------------

_SLOT = np.zeros(5, dtype=np.int64)
"""What the callback acts on: ``[MjData address, qvel, qfrc_passive, params, n]`` (addresses)."""
_CALLBACK = None


def _coulomb_callback():
    """The compiled ``mjcb_passive`` (built once per process: it holds the address of ``_SLOT``)."""
    global _CALLBACK
    if _CALLBACK is None:
        slot_address = _SLOT.ctypes.data

        @cfunc(types.void(types.voidptr, types.voidptr))
        def passive(m, d):  # pragma: no cover - runs inside MuJoCo
            slot = carray(address_to_voidptr(slot_address), (5,), np.int64)
            if voidptr_to_address(d) != slot[0]:
                return
            n = slot[4]
            qvel = carray(address_to_voidptr(slot[1]), (n,), np.float64)
            qfrc = carray(address_to_voidptr(slot[2]), (n,), np.float64)
            par = carray(address_to_voidptr(slot[3]), (n + 1,), np.float64)
            for i in range(n):
                qfrc[i] -= par[1 + i] * np.tanh(qvel[i] / par[0])

        _CALLBACK = passive
    return _CALLBACK


class MujocoPlant:
    """The scenario's arm in MuJoCo, with what the compiled loop needs to step it.

    Parameters
    ----------
    sc : Scenario
        A validated scenario (any ``plant.engine``: the model is built from its robot).

    Attributes
    ----------
    model, data : mujoco.MjModel, mujoco.MjData
    xml : str
        The MJCF it was built from.
    coulomb : (n + 1,) float array
        ``[v_c, f_1 .. f_n]``: the Coulomb friction added by the callback.
    """

    def __init__(self, sc: Scenario):
        self.mujoco = import_mujoco()
        self.model, self.data, self.xml = build_model(sc)
        rb = sc.robot
        self.n = rb.n
        self.substeps = int(sc.simulation.plant_substeps)
        self.coulomb = np.array([rb.coulomb_velocity, *rb.coulomb_friction], dtype=float)
        self.has_coulomb = bool(np.any(self.coulomb[1:] > 0.0))
        self._lib = _libmujoco(self.mujoco)
        self._step = ctypes.cast(self._lib.mj_step, ctypes.c_void_p).value
        self.data.qpos[:] = rb.q0
        self.data.qvel[:] = rb.dq0

    def engine_tuple(self) -> tuple:
        """``(mj_step, model, data, qpos, qvel, ctrl, mocap_pos, substeps)`` for :func:`run_chunk_mujoco`."""
        d = self.data
        return (
            self._step,
            self.model._address,
            d._address,
            d.qpos,
            d.qvel,
            d.ctrl,
            d.mocap_pos,
            self.substeps,
        )

    @contextmanager
    def friction_installed(self) -> Iterator[None]:
        """Install the Coulomb-friction callback for this plant's data while the block runs."""
        if not self.has_coulomb:
            yield
            return
        mj = self.mujoco
        cb = _coulomb_callback()
        previous = mj.get_mjcb_passive()
        d = self.data
        _SLOT[:] = [d._address, d.qvel.ctypes.data, d.qfrc_passive.ctypes.data, self.coulomb.ctypes.data, self.n]
        mj.set_mjcb_passive(cb.ctypes)
        try:
            installed = ctypes.c_void_p.in_dll(self._lib, "mjcb_passive").value
            if installed != cb.address:
                raise RuntimeError("the MuJoCo library seen by avsc is not the one the mujoco bindings use")
            yield
        finally:
            mj.set_mjcb_passive(previous)
            _SLOT[:] = 0

    def forward(self, q, dq, tau) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """MuJoCo's dynamics at one state, friction included.

        Parameters
        ----------
        q, dq, tau : (n,) arrays
            [rad], [rad/s], motor torques [N m].

        Returns
        -------
        M : (n, n) array
            Joint-space inertia [kg m^2].
        bias : (n,) array
            ``C(q, dq) dq + G(q)`` [N m] (``qfrc_bias``).
        qacc : (n,) array
            Joint accelerations [rad/s^2] (damping and Coulomb friction included).
        """
        mj = self.mujoco
        d = self.data
        d.qpos[:] = q
        d.qvel[:] = dq
        d.ctrl[:] = tau
        with self.friction_installed():
            mj.mj_forward(self.model, d)
        M = np.zeros((self.n, self.n))
        mj.mj_fullM(self.model, d, M)
        return M, d.qfrc_bias.copy(), d.qacc.copy()


@njit(cache=True)
def run_chunk_mujoco(k0, k1, ctrl, loopset, state, log, engine):
    """Advance the loop over control periods ``k0 <= k < k1`` with MuJoCo as the plant.

    Parameters
    ----------
    k0, k1 : int
    ctrl, loopset, state : ControllerModel, LoopSettings, LoopState
        As for :func:`avsc.sim.loop.run_chunk`.
    log : (rows, ncol) float array, out
    engine : tuple
        :meth:`MujocoPlant.engine_tuple`: the address of ``mj_step``, of the
        model and the data, the data's ``qpos, qvel, ctrl`` (n,) and
        ``mocap_pos`` (m, 3) arrays, and ``substeps``.

    Returns
    -------
    status, k_end, n_logged, bad : int
        As for :func:`avsc.sim.loop.run_chunk`.
    """
    step, m_addr, d_addr, qpos, qvel, motor, mocap_pos, substeps = engine
    log_every = loopset.log_every
    q = state.q
    dq = state.dq
    n = q.shape[0]
    m = ctrl.obs_rows.shape[0]
    tau = np.empty(n)
    opos = np.empty((m, 2))
    ovel = np.empty((m, 2))
    X = np.empty(n)
    P = np.empty((n + 1, 2))
    n_logged = 0
    for k in range(k0, k1):
        controller_sample(k, ctrl, loopset, state, tau, opos, ovel, X)
        contact_ws(k, ctrl, loopset, state, opos, P)
        if k % log_every == 0:
            log_sample(log[n_logged], k, ctrl, loopset, state, tau, opos, X)
            n_logged += 1
        status, bad = check_torque(loopset, tau)
        if status != STATUS_OK:
            return status, k, n_logged, bad
        for i in range(n):
            qpos[i] = q[i]
            qvel[i] = dq[i]
            motor[i] = tau[i]
        for j in range(m):
            mocap_pos[j, 0] = opos[j, 0]
            mocap_pos[j, 1] = opos[j, 1]
        for _ in range(substeps):
            call_void_pp(step, m_addr, d_addr)
        for i in range(n):
            q[i] = qpos[i]
            dq[i] = qvel[i]
        advance_controller_state(k, ctrl, loopset, state)
        status, bad = check_state(loopset, state)
        if status != STATUS_OK:
            return status, k + 1, n_logged, bad
    return STATUS_OK, k1, n_logged, -1


@contextmanager
@ARM
def mujoco_chunks(sc: Scenario, ctrl, loopset, state) -> Iterator[Callable]:
    """A chunk runner ``advance(k0, k1, log) -> (status, k_end, n_logged, bad)`` on MuJoCo.

    The MuJoCo model is built on entry (a one-line :class:`ScenarioError` if it
    cannot be) and the Coulomb callback stays installed until exit.

    Parameters
    ----------
    ctrl : tuple
        The controller's arrays (:func:`avsc.sim.simulate.loop_tuples`): what the law
        may see.
    loopset : tuple
        The loop settings (period, log stride, fault settings, ...) of
        :func:`avsc.sim.simulate.loop_tuples`.
    state : tuple
        The loop state arrays (``q``, ``dq``, ``xm``, ``kappa``, ...), advanced in
        place.
    """
    plant = MujocoPlant(sc)
    plant.data.qpos[:] = state.q
    plant.data.qvel[:] = state.dq
    eng = plant.engine_tuple()

    def advance(k0: int, k1: int, log: np.ndarray):
        return run_chunk_mujoco(k0, k1, ctrl, loopset, state, log, eng)

    with plant.friction_installed():
        yield advance
