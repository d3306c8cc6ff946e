"""Spatial arms from MJCF or URDF files, through MuJoCo's compiler.

:func:`load_arm` turns ``robot.model`` (a built-in name, an ``.xml`` MJCF file
or a ``.urdf`` file) into a :class:`LoadedArm`: the compiled MuJoCo model of
the plant, with one torque motor per controlled joint, and the plain arrays
(:class:`~avsc.robot.spatial.SpatialKin`) that the compiled kinematics of
:mod:`avsc.robot.spatial` read.  The arrays hold geometry only (frames,
axes, capsules, limits): no mass, inertia, damping or armature, so that the
controller side never sees the plant's dynamics.

What the loader does to the model
---------------------------------
* Every joint not in ``joints`` is locked (deleted, so its child body is welded
  to its parent at the joint's reference position): a gripper's fingers, say.
* Every actuator is removed, then one plain motor (gain 1, no bias) is added
  per controlled joint, in chain order, with ``ctrlrange`` equal to the joint's
  torque limit.  The limit is the tightest of the original actuators' force
  ranges (times their gear), of a motor's control range, and of the joint's
  ``actuatorfrcrange`` (URDF ``effort``); without any, the motor is unlimited.
  A position servo is thereby replaced by a torque motor with its force limit.
* Equalities, tendons, sensors and keyframes are removed (they may name a
  locked joint).  The ``home`` keyframe (or the first one) gives
  :attr:`LoadedArm.q_home`; a model without keyframes gets the middle of each
  controlled joint's range (0 for a joint without limits), not ``qpos0``: a URDF's
  ``qpos0`` is all zeros, the stretched arm, singular for the pose task and often
  outside a joint's range (the Panda's joint 4 runs from -3.07 to -0.07 rad).
* The controlled joints' ``armature`` [kg m^2], ``damping`` [N m s/rad] and
  ``frictionloss`` [N m] are the file's unless given (one number, or one per
  joint).  A model that gives none of them an armature (every URDF: the format
  has no rotor inertia) gets ``default_armature`` when it is asked for
  (:data:`DEFAULT_ARMATURE`, the scenario layer asks for it); these are plant
  properties, kept out of :class:`~avsc.robot.spatial.SpatialKin`.
* URDF: ``package://pkg/path`` is looked up as ``folder/pkg/path`` and
  ``folder/path`` in each of ``package_paths``; relative mesh paths are
  relative to the URDF's folder; static links are kept as bodies (so that a
  fixed frame such as ``panda_link8`` can be the end effector); visual
  geometry is discarded unless the URDF's own ``<mujoco><compiler .../></mujoco>``
  block says otherwise (its other compiler options are kept; ``fusestatic`` and
  ``strippath`` are set off, which the loader needs).
* The default end effector is the first site carried by the last controlled joint's
  body or a body below it (the built-in arms' ``flange``, and so that of a copy of
  their files), else that body.
"""
# Over 400 lines only with its numpydoc docstrings (every parameter documented, with units and
# shapes); its code is about 375 lines, which read as one piece.
from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Sequence

import numpy as np

from .spatial import SpatialKin

#: Built-in arms: file in ``avsc/robot/models`` and default end effector.
BUILTIN = {"panda": ("panda.xml", "flange"), "iiwa14": ("iiwa14.xml", "flange")}

DEFAULT_ARMATURE = 0.1
"""Armature [kg m^2] of every controlled joint of a model that gives none of them one.

A geared joint's motor rotor, seen through the gear, adds ``N^2 J_rotor`` to the joint's
inertia: about 0.1 kg m^2 for a rotor of 1e-5 kg m^2 behind a 100:1 gear, the order of a
7-DOF arm's joints.  0.1 is the value of the MuJoCo Menagerie model of the Franka Panda
(``franka_emika_panda/panda_nohand.xml``, Apache-2.0), which the built-in ``panda`` and
``iiwa14`` carry too.  Without it the light wrist links of an arm from a URDF (about 1e-3 kg m^2
about their axes) ring at the sampling rate under a 1 kHz controller."""

#: Geometry that :func:`load_arm` turns into link capsules (sphere: length 0).
_CAPSULE_TYPES = ("capsule", "sphere", "cylinder")


class RobotModelError(ValueError):
    """A robot model that cannot be used; the message is one line naming the field.

    Parameters
    ----------
    message : str
        Why, naming the field; its whitespace (newlines included) is collapsed into single
        spaces so the message stays one line.
    """

    def __init__(self, message: str):
        super().__init__(" ".join(str(message).split()))


@dataclass(frozen=True)
class LoadedArm:
    """A spatial arm ready to simulate and to control.

    Attributes
    ----------
    name : str
        Built-in name or file stem.
    model : mujoco.MjModel
        The plant (torque motors ``0..n-1`` on ``joints``).  Simulator side only.
    kin : SpatialKin
        Geometry arrays for :mod:`avsc.robot.spatial` (controller side).
    joints : tuple of str
        Controlled joints in chain order (``n`` of them).
    end_effector : str
        The end-effector site or body name.
    qpos_adr, dof_adr : (n,) int arrays
        Addresses of the controlled joints in ``qpos`` and ``qvel``.
    q_min, q_max : (n,) float arrays
        Joint limits [rad] (``-inf``/``inf`` where the model has none).
    tau_max : (n,) float array
        Torque limits [N m] (``inf`` where the model has none).
    q_home : (n,) float array
        The ``home`` keyframe (or the first keyframe, or ``qpos0``) [rad].
    capsule_names : tuple of str
        One label per capsule in ``kin`` (geom name, or ``link{i}``).
    spec : mujoco.MjSpec
        The edited specification ``model`` was compiled from (to add scenery).
    armature, damping, frictionloss : (n,) float arrays
        The controlled joints' armature [kg m^2], viscous damping [N m s/rad] and dry friction
        (MuJoCo's ``frictionloss``) [N m] in ``model``.  Simulator side only.
    armature_defaulted : bool
        Whether ``armature`` is :func:`load_arm`'s ``default_armature``, the model giving none.
    """

    name: str
    model: object
    kin: SpatialKin
    joints: tuple
    end_effector: str
    qpos_adr: np.ndarray
    dof_adr: np.ndarray
    q_min: np.ndarray
    q_max: np.ndarray
    tau_max: np.ndarray
    q_home: np.ndarray
    capsule_names: tuple
    spec: object = None
    armature: np.ndarray = None
    damping: np.ndarray = None
    frictionloss: np.ndarray = None
    armature_defaulted: bool = False

    @property
    def n(self) -> int:
        """Number of controlled joints."""
        return len(self.joints)


def builtin_path(name: str) -> Path:
    """Path of the built-in MJCF file of arm ``name`` (see :data:`BUILTIN`).

    Parameters
    ----------
    name : str
        A key of :data:`BUILTIN` (``"panda"``, ``"iiwa14"``).

    Returns
    -------
    Path
        The MJCF file inside the installed package.

    Raises
    ------
    KeyError
        For a name that is not built in.
    """
    return Path(str(resources.files("avsc.robot") / "models" / BUILTIN[name][0]))


def _mujoco():
    try:
        import mujoco
    except ImportError:
        raise RobotModelError(
            "robot.model: spatial arms need MuJoCo; install it with pip install 'avsc[mujoco]'"
        ) from None
    return mujoco


def _first_line(exc: Exception) -> str:
    lines = [s.strip() for s in str(exc).splitlines() if s.strip()]
    return lines[0] if lines else type(exc).__name__


def _resolve_packages(text: str, folder: Path, package_paths: Sequence) -> str:
    """URDF text with every ``package://`` URI replaced by an existing file path."""

    def resolve(match: re.Match) -> str:
        uri = match.group(1)
        pkg, _, rest = uri[len("package://"):].partition("/")
        for base in package_paths:
            for cand in (Path(base) / pkg / rest, Path(base) / rest):
                if cand.is_file():
                    return f'filename="{cand.resolve()}"'
        raise RobotModelError(
            f"robot.package_paths: {uri} not found in any of "
            f"[{', '.join(str(p) for p in package_paths) or 'no folders given'}]"
        )

    text = re.sub(r'filename="(package://[^"]*)"', resolve, text)
    start = text.find("<robot")
    if start < 0:
        raise RobotModelError("robot.model: the URDF file has no <robot> element")
    if re.search(r"<mujoco[\s>/]", text):
        return _merge_compiler(text, folder)
    head = text.index(">", start) + 1
    compiler = (f'<mujoco><compiler strippath="false" fusestatic="false" '
                f'discardvisual="true" meshdir="{folder.resolve()}"/></mujoco>')
    return text[:head] + compiler + text[head:]


def _merge_compiler(text: str, folder: Path) -> str:
    """URDF text whose own ``<mujoco>`` blocks are merged into one, with the loader's compiler options.

    MuJoCo reads one ``<mujoco><compiler .../></mujoco>`` in a URDF.  The file's options are kept,
    except ``strippath`` and ``fusestatic`` (off: mesh paths are absolute, and a fixed frame may
    be the end effector); ``discardvisual`` is on unless the file says; a relative ``meshdir``
    is taken from the URDF's folder.
    """
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise RobotModelError(f"robot.model: the URDF file is not valid XML: {exc}") from None
    blocks = [el for el in root if el.tag == "mujoco"]
    block = blocks[0]
    for extra in blocks[1:]:
        block.extend(list(extra))
        root.remove(extra)
    compilers = [el for el in block if el.tag == "compiler"]
    compiler = compilers[0] if compilers else ET.SubElement(block, "compiler")
    for extra in compilers[1:]:
        compiler.attrib.update(extra.attrib)
        block.remove(extra)
    compiler.set("strippath", "false")
    compiler.set("fusestatic", "false")
    compiler.attrib.setdefault("discardvisual", "true")
    meshdir = Path(compiler.get("meshdir", "."))
    compiler.set("meshdir", str((meshdir if meshdir.is_absolute() else folder / meshdir).resolve()))
    root.remove(block)
    root.insert(0, block)
    return ET.tostring(root, encoding="unicode")


def _read_spec(model: str, package_paths: Sequence):
    """``(name, MjSpec)`` of a built-in name or a model file."""
    mujoco = _mujoco()
    if model in BUILTIN:
        path = builtin_path(model)
    else:
        path = Path(model)
        if path.suffix.lower() not in (".xml", ".mjcf", ".urdf"):
            raise RobotModelError(
                f"robot.model: {model!r} is neither a built-in arm ({', '.join(BUILTIN)}) "
                "nor an .xml (MJCF) or .urdf file")
        if not path.is_file():
            raise RobotModelError(f"robot.model: file {model} does not exist")
    try:
        if path.suffix.lower() == ".urdf":
            text = _resolve_packages(path.read_text(), path.parent, package_paths)
            spec = mujoco.MjSpec.from_string(text)
        else:
            spec = mujoco.MjSpec.from_file(str(path))
        spec.compile()
    except RobotModelError:
        raise
    except Exception as exc:  # MuJoCo's parser and compiler raise ValueError and others
        raise RobotModelError(f"robot.model: MuJoCo cannot compile {path}: {_first_line(exc)}") from None
    return (model if model in BUILTIN else path.stem), spec


def _quat_to_mat(q) -> np.ndarray:
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def _relative(m, body: int, ancestor: int):
    """Pose ``(p, R)`` of ``body`` in the frame of ``ancestor`` at ``qpos0``, or None."""
    p, R = np.zeros(3), np.eye(3)
    b = body
    while b != ancestor:
        if b == 0:
            return None
        Rb = _quat_to_mat(m.body_quat[b])
        p = m.body_pos[b] + Rb @ p
        R = Rb @ R
        b = m.body_parentid[b]
    return p, R


def _chain_joints(m, mujoco, joints):
    """Validated joint ids of ``joints`` (all hinges in the model when None)."""
    names = [m.joint(j).name for j in range(m.njnt)]
    if joints is None:
        joints = [nm for j, nm in enumerate(names) if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
    ids = []
    for nm in joints:
        if nm not in names:
            raise RobotModelError(f"robot.joints: no joint named {nm!r} in the model "
                                  f"(joints: {', '.join(n for n in names if n)})")
        j = names.index(nm)
        kind = mujoco.mjtJoint(m.jnt_type[j])
        if kind in (mujoco.mjtJoint.mjJNT_FREE, mujoco.mjtJoint.mjJNT_BALL):
            raise RobotModelError(f"robot.joints: joint {nm!r} is a {kind.name[6:].lower()} joint; "
                                  "only hinge joints can be in the chain")
        if kind != mujoco.mjtJoint.mjJNT_HINGE:
            raise RobotModelError(f"robot.joints: joint {nm!r} is a slide joint; "
                                  "only hinge joints are supported in the chain")
        ids.append(j)
    if len(set(ids)) != len(ids):
        raise RobotModelError("robot.joints: a joint is listed twice")
    n = len(ids)
    if n < 4:
        raise RobotModelError(f"robot.joints: {n} joints give k = n - 3 = {n - 3} null-space "
                              "coordinates even for the position task; the arm needs at least 4 joints")
    return ids


def _end_effector(m, mujoco, name):
    """``(body, pos, R)`` of the end-effector site or body ``name`` in its body's frame."""
    sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, name)
    if sid >= 0:
        return m.site_bodyid[sid], m.site_pos[sid].copy(), _quat_to_mat(m.site_quat[sid])
    bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
    if bid > 0:
        return bid, np.zeros(3), np.eye(3)
    sites = [m.site(i).name for i in range(m.nsite) if m.site(i).name]
    raise RobotModelError(f"robot.end_effector: the scenario expects a site or body named {name!r}, which the "
                          f"model does not have (its sites: {', '.join(sites[:8]) or 'none'}"
                          f"{', ...' if len(sites) > 8 else ''}); name one of its sites or bodies")


def _default_end_effector(m, j) -> str:
    """The first named site carried by the body of joint ``j`` (the last controlled one) or by a body
    below it (welded to it once the other joints are locked), else that body's name."""
    b = m.jnt_bodyid[j]
    for sid in range(m.nsite):
        c = m.site_bodyid[sid]
        while c not in (b, 0):
            c = m.body_parentid[c]
        if c == b and m.site(sid).name:
            return m.site(sid).name
    return m.body(b).name


def _force_limit(m, mujoco, j) -> float:
    """Tightest torque limit of joint ``j`` [N m] in the original model (inf if none)."""
    lim = np.inf
    if m.jnt_actfrclimited[j]:
        lim = min(lim, np.max(np.abs(m.jnt_actfrcrange[j])))
    for a in range(m.nu):
        if m.actuator_trntype[a] != mujoco.mjtTrn.mjTRN_JOINT or m.actuator_trnid[a, 0] != j:
            continue
        gear = abs(m.actuator_gear[a, 0])
        if m.actuator_forcelimited[a]:
            lim = min(lim, gear * np.max(np.abs(m.actuator_forcerange[a])))
        elif (m.actuator_ctrllimited[a] and m.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_NONE):
            lim = min(lim, gear * abs(m.actuator_gainprm[a, 0]) * np.max(np.abs(m.actuator_ctrlrange[a])))
    return float(lim)


JOINT_PROPERTY_MAX = 1e6
"""Largest ``armature`` [kg m^2], ``damping`` [N m s/rad] or ``frictionloss`` [N m] accepted."""


def _per_joint(key: str, value, n: int):
    """``value`` (None, one number or ``n`` numbers) as ``n`` floats in ``[0, 1e6]``, or None."""
    if value is None:
        return None
    try:
        v = np.atleast_1d(np.asarray(value, dtype=float)).ravel()
    except (TypeError, ValueError):
        raise RobotModelError(f"robot.{key}: must be a number or a list of numbers; got {value!r:.60}") from None
    if v.size == 1:
        v = np.full(n, v[0])
    if v.size != n:
        raise RobotModelError(f"robot.{key}: needs {n} entries, one per controlled joint, or one number; "
                              f"got {v.size}")
    for i, x in enumerate(v):
        if not 0.0 <= x <= JOINT_PROPERTY_MAX:     # NaN too
            raise RobotModelError(f"robot.{key}[{i}]: must be >= 0 and <= {JOINT_PROPERTY_MAX:g}; got {x:g}")
    return v


def _set_joint_properties(spec, names, armature, damping, frictionloss) -> None:
    """Set the given joint properties of the joints ``names`` in ``spec`` (None: the file's)."""
    by_name = {el.name: el for el in spec.joints}
    for i, nm in enumerate(names):
        el = by_name[nm]
        if armature is not None:
            el.armature = float(armature[i])
        if damping is not None:
            d = np.array(el.damping, dtype=float)   # [linear, polynomial terms]: the linear one
            d[0] = damping[i]
            el.damping = d
        if frictionloss is not None:
            el.frictionloss = float(frictionloss[i])


def _edit(spec, mujoco, m0, jids, tau_max):
    """Lock the other joints, drop what may name them, add one motor per chain joint (in place)."""
    keep = {m0.joint(j).name for j in jids}
    for group in ("actuators", "equalities", "tendons", "sensors", "keys"):
        for el in list(getattr(spec, group)):
            spec.delete(el)
    for el in list(spec.joints):
        if el.name not in keep:
            spec.delete(el)
    for j, lim in zip(jids, tau_max):
        name = m0.joint(j).name
        act = spec.add_actuator(name=f"avsc_motor_{name}", target=name,
                                trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_motor()
        if np.isfinite(lim):
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
            act.ctrlrange = [-lim, lim]
    try:
        return spec.compile()
    except Exception as exc:
        raise RobotModelError(f"robot.model: MuJoCo cannot compile the edited model: {_first_line(exc)}") from None


def _capsules_from_geometry(m, mujoco, bodies):
    """Link capsules ``(link, a, b, r, name)`` from capsule, sphere and cylinder geoms."""
    n = len(bodies)
    base = set()
    b = m.body_parentid[bodies[0]]
    while b != 0:
        base.add(b)
        b = m.body_parentid[b]
    out = []
    types = {int(getattr(mujoco.mjtGeom, f"mjGEOM_{t.upper()}")) for t in _CAPSULE_TYPES}
    for g in range(m.ngeom):
        if int(m.geom_type[g]) not in types:
            continue
        gb = m.geom_bodyid[g]
        link, frame = None, None
        for i in range(n - 1, -1, -1):
            rel = _relative(m, gb, bodies[i])
            if rel is not None:
                link, frame = i, rel
                break
        if link is None:
            if gb not in base:
                continue                         # scenery, not the arm
            link, frame = -1, _relative(m, gb, 0)
        p, R = frame
        Rg = R @ _quat_to_mat(m.geom_quat[g])
        c = p + R @ m.geom_pos[g]
        half = 0.0 if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE else m.geom_size[g, 1]
        out.append((link, c - half * Rg[:, 2], c + half * Rg[:, 2], m.geom_size[g, 0],
                    m.geom(g).name or f"geom{g}"))
    return out


def _capsules_from_joints(kin_T_pos, kin_T_rot, j_pos, radius):
    """Link capsules from each joint's anchor to the next (the last to the end effector)."""
    n = j_pos.shape[0]
    out = []
    for i in range(n):
        a = j_pos[i]
        b = kin_T_pos[i + 1] + (kin_T_rot[i + 1] @ j_pos[i + 1] if i + 1 < n else 0.0)
        if np.linalg.norm(b - a) > 1e-9:
            out.append((i, a, b, radius, f"link{i + 1}"))
    return out


def load_arm(model: str, joints: Sequence[str] | None = None, end_effector: str | None = None,
             capsules: str = "geometry", capsule_radius: float | None = None,
             package_paths: Sequence = (), armature=None, damping=None, frictionloss=None,
             default_armature: float | None = None) -> LoadedArm:
    """Load a spatial arm of ``n >= 4`` hinges (the task's ``k = n - m >= 1`` is checked by the scenario).

    Parameters
    ----------
    model : str
        A built-in name (:data:`BUILTIN`) or the path of an MJCF (``.xml``) or
        URDF (``.urdf``) file.
    joints : sequence of str, optional
        Controlled hinge joints in chain order (default: every hinge joint).
    end_effector : str, optional
        Site or body name (default: the built-in's flange, else the body of
        the last joint).
    capsules : {"geometry", "joints"}
        Link capsules from the model's capsule/sphere/cylinder geoms, or one per
        link from each joint anchor to the next, of radius ``capsule_radius``.
    capsule_radius : float, optional
        Radius [m] for ``capsules = "joints"``.
    package_paths : sequence of path-like
        Folders searched for URDF ``package://`` URIs.
    armature, damping, frictionloss : float or (n,) sequence of float, optional
        The controlled joints' armature [kg m^2], viscous damping [N m s/rad] and dry friction
        (MuJoCo's ``frictionloss``) [N m], each in ``[0, 1e6]``: one number for every joint or
        one per joint (None: the file's).
    default_armature : float, optional
        The armature [kg m^2] of every controlled joint when ``armature`` is None and the model
        gives none of them one (:data:`DEFAULT_ARMATURE` is the documented value); None: none.

    Raises
    ------
    RobotModelError
        One line naming the field: an unknown file, joint, site or body, a free,
        ball or slide joint in the chain, a joint out of chain order, fewer than 4
        joints, no capsule, a joint property of the wrong length or range, or a file
        that MuJoCo cannot compile.
    """
    mujoco = _mujoco()
    name, spec = _read_spec(model, package_paths)
    m0 = spec.compile()
    jids = _chain_joints(m0, mujoco, joints)
    jnames = tuple(m0.joint(j).name for j in jids)
    if end_effector is None:
        end_effector = BUILTIN[model][1] if model in BUILTIN else _default_end_effector(m0, jids[-1])
    _end_effector(m0, mujoco, end_effector)
    # Nothing but the chain may move between the world and the end effector.
    ee_body0 = _end_effector(m0, mujoco, end_effector)[0]
    b = ee_body0
    while b != 0:
        for j in range(m0.body_jntadr[b], m0.body_jntadr[b] + m0.body_jntnum[b]):
            kind = mujoco.mjtJoint(m0.jnt_type[j])
            if kind in (mujoco.mjtJoint.mjJNT_FREE, mujoco.mjtJoint.mjJNT_BALL):
                raise RobotModelError(f"robot.model: joint {m0.joint(j).name!r} between the world and "
                                      f"the end effector is a {kind.name[6:].lower()} joint; "
                                      "the arm's base must be fixed and its chain made of hinges")
        b = m0.body_parentid[b]
    tau_max = np.array([_force_limit(m0, mujoco, j) for j in jids])
    if m0.nkey:
        q_home = m0.key_qpos[m0.key("home").id if "home" in [m0.key(i).name for i in range(m0.nkey)] else 0]
        q_home = q_home[m0.jnt_qposadr[jids]].copy()
    else:                                   # the middle of the ranges (module docstring)
        lim = m0.jnt_limited[jids].astype(bool)
        q_home = np.where(lim, 0.5 * (m0.jnt_range[jids, 0] + m0.jnt_range[jids, 1]), 0.0)
    n = len(jids)
    armature = _per_joint("armature", armature, n)
    damping = _per_joint("damping", damping, n)
    frictionloss = _per_joint("frictionloss", frictionloss, n)
    dofs = m0.jnt_dofadr[jids]
    defaulted = armature is None and default_armature is not None and not np.any(m0.dof_armature[dofs] > 0.0)
    if defaulted:
        armature = _per_joint("armature", default_armature, n)
    _set_joint_properties(spec, jnames, armature, damping, frictionloss)
    m = _edit(spec, mujoco, m0, jids, tau_max)
    jid = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, nm) for nm in jnames])
    bodies = [int(m.jnt_bodyid[j]) for j in jid]
    n = len(jid)
    T_pos, T_rot = np.zeros((n + 1, 3)), np.zeros((n + 1, 3, 3))
    parent = 0
    for i, b in enumerate(bodies):
        rel = None if (i > 0 and b == parent) else _relative(m, b, parent)
        if rel is None:
            raise RobotModelError(f"robot.joints: joint {jnames[i]!r} does not follow "
                                  f"{jnames[i - 1]!r} down the kinematic chain (list them base to tip, "
                                  "one joint per body)")
        T_pos[i], T_rot[i] = rel
        parent = b
    eb, epos, erot = _end_effector(m, mujoco, end_effector)
    rel = _relative(m, eb, parent)
    if rel is None:
        raise RobotModelError(f"robot.end_effector: {end_effector!r} is not carried by the last "
                              f"joint {jnames[-1]!r}")
    T_pos[n] = rel[0] + rel[1] @ epos
    T_rot[n] = rel[1] @ erot
    j_pos = m.jnt_pos[jid].copy()
    j_axis = m.jnt_axis[jid] / np.linalg.norm(m.jnt_axis[jid], axis=1)[:, None]
    q_ref = m.qpos0[m.jnt_qposadr[jid]].copy()
    if capsules == "geometry":
        caps = _capsules_from_geometry(m, mujoco, bodies)
    elif capsules == "joints":
        if capsule_radius is None or not capsule_radius > 0:
            raise RobotModelError("robot.capsule_radius: must be > 0 [m] with robot.capsules = \"joints\"")
        caps = _capsules_from_joints(T_pos, T_rot, j_pos, float(capsule_radius))
    else:
        raise RobotModelError(f"robot.capsules: {capsules!r} is not one of geometry, joints")
    if not caps:
        raise RobotModelError("robot.capsules: the model has no capsule, sphere or cylinder geometry "
                              "on the arm; use robot.capsules = \"joints\" with a radius")
    kin = SpatialKin(
        T_pos=T_pos, T_rot=T_rot, j_pos=j_pos, j_axis=j_axis, q_ref=q_ref,
        cap_link=np.array([c[0] for c in caps], dtype=np.int64),
        cap_a=np.array([c[1] for c in caps]), cap_b=np.array([c[2] for c in caps]),
        cap_r=np.array([c[3] for c in caps], dtype=np.float64),
    )
    limited = m.jnt_limited[jid].astype(bool)
    return LoadedArm(
        name=name, model=m, kin=kin, joints=jnames, end_effector=end_effector,
        qpos_adr=m.jnt_qposadr[jid].copy(), dof_adr=m.jnt_dofadr[jid].copy(),
        q_min=np.where(limited, m.jnt_range[jid, 0], -np.inf),
        q_max=np.where(limited, m.jnt_range[jid, 1], np.inf),
        tau_max=tau_max, q_home=q_home, capsule_names=tuple(c[4] for c in caps), spec=spec,
        armature=m.dof_armature[m.jnt_dofadr[jid]].copy(), damping=m.dof_damping[m.jnt_dofadr[jid]].copy(),
        frictionloss=m.dof_frictionloss[m.jnt_dofadr[jid]].copy(), armature_defaulted=bool(defaulted),
    )


def arm_of(robot) -> LoadedArm:
    """The arm of a validated scenario's ``[robot]`` table, its joint properties as resolved.

    Parameters
    ----------
    robot : avsc.scenario.Robot
        The ``robot`` table of a validated spatial scenario (model, joints, end effector, capsules,
        package paths, and the resolved ``armature``, ``damping`` and ``frictionloss``).

    Returns
    -------
    LoadedArm
    """
    return load_arm(robot.model, joints=robot.joints, end_effector=robot.end_effector, capsules=robot.capsules,
                    capsule_radius=robot.capsule_radius, package_paths=robot.package_paths,
                    armature=robot.armature or None, damping=robot.damping or None,
                    frictionloss=robot.frictionloss or None)
