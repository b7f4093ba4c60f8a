# SPDX-License-Identifier: GPL-3.0-or-later
"""File > Import > Acclaim Motion Capture (.asf/.amc): an armature and its action.

The ASF/AMC files are read by the core (:mod:`..bs_segment.io`); the conventions (axis
frames ``C``, dof rotation order, root pre-sets) are those of :mod:`..bs_segment.kinematics`.

Geometry. The armature space is the ASF global frame turned Y-up to Z-up
(``G`` = +90 degrees about X: ASF ``(x, y, z)`` -> Blender ``(x, -z, y)``), in metres times
``scale``. The object itself is left at the identity. Bone ``b`` starts where its parent ends
and points along ``G @ O @ direction`` (``O``: the root's pre-set orientation, zero in CMU
files). Its rest frame is ``R_b = F_b @ K_b`` with ``F_b = G @ O @ C_b`` (the ASF axis frame in
armature space) and ``K_b`` the turn about the axis frame's X axis (when the bone is
perpendicular to it, as in CMU skeletons) that takes +Y onto the bone: rolls follow the ASF
axes, so a one-dof ``rx`` bone (knee, elbow) turns about its own X axis only. The root bone points
along the ASF up axis with ``K = I``.

Motion. With ``M_b`` the AMC rotation of a bone (its dof values, applied in the dof order), the
ASF world rotation is ``W_b = W_parent @ C_b M_b C_b^-1`` (``W_root = O M_root``), and a bone's
posed frame must be ``Q_b = G W_b O^-1 G^-1 R_b`` (its rest frame carried by the ASF motion).
Blender poses a bone as ``Q_b = Q_parent @ R_parent^-1 @ R_b @ P_b``; substituting gives
``R_b P_b = F_b M_b F_b^-1 R_b``, i.e. the pose-bone rotation is exactly
``P_b = K_b^-1 @ M_b @ K_b`` (``K_b = F_b^-1 R_b``, with ``R_b`` the rest frame Blender actually
built, orthonormalised). The root's head must be at ``G (position + translation) * scale``, so its
location is ``R_root^-1 @ G @ translation * scale``. One key per imported frame per channel,
linear interpolation, written with ``foreach_set``. Euler curves are kept continuous (no 2 pi
jumps), quaternion curves keep their hemisphere.
"""

import math
import os
import time

import bpy
import numpy as np
from bpy.props import BoolProperty, CollectionProperty, EnumProperty, FloatProperty, IntProperty, StringProperty
from bpy_extras.io_utils import ImportHelper

from ..bs_segment import kinematics
from ..bs_segment.errors import BSSegmentError, MotionFileError, ParameterError
from ..bs_segment.io import read_amc, read_asf
from ..bs_segment.io.amc import CMU_FPS
from . import compat

__all__ = [
    "import_asf_amc",
    "find_asf_for",
    "ImportStats",
    "ASF_TO_BLENDER",
    "BSSEG_OT_import_acclaim",
    "classes",
    "menu_func_import",
    "register",
    "unregister",
]

#: ASF (Y up) to Blender armature space (Z up): +90 degrees about X.
ASF_TO_BLENDER = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])

ROTATION_MODES = ("XYZ", "QUATERNION")
ROOT_BONE_LENGTH_M = 0.1
MIN_BONE_LENGTH_M = 1e-3
#: The multipliers on real size the importer takes: below 1e-4 Blender's float32 bones (a
#: 0.1 mm rig) no longer hold the rest frames the skeleton designs.
SCALE_RANGE = (1e-4, 1e6)


class ImportStats:
    """What :func:`import_asf_amc` did (stored on the returned object as ``obj["bsseg_import"]``)."""

    def __init__(self):
        self.n_bones = 0
        self.n_frames = 0
        self.n_fcurves = 0
        self.seconds = 0.0


# ---------------------------------------------------------------------------------------------
# numpy helpers


def _unit(v):
    n = float(np.linalg.norm(v))
    return v / n if n > 1e-12 else None


def _bone_frame_in_axis(u):
    """``K`` (3, 3): a rotation taking +Y onto the unit vector ``u`` (given in the axis frame).

    The bone's X axis is the axis frame's X made perpendicular to ``u`` (so a bone perpendicular
    to X keeps X exactly); when ``u`` is nearly along X, Z plays that part.
    """
    ref = np.array([1.0, 0.0, 0.0])
    x = _unit(ref - np.dot(ref, u) * u) if abs(u[0]) < 0.99 else None
    if x is None:
        ref = np.array([0.0, 0.0, 1.0])
        z = _unit(ref - np.dot(ref, u) * u)
        x = np.cross(u, z)
    z = np.cross(x, u)
    return np.column_stack([x, u, z])


def _quat_mul(a, b):
    """Hamilton products ``a b`` of quaternions given as ``(w, x, y, z)`` tuples of arrays
    (broadcast): the rotation ``b`` then ``a`` (as the matrix product ``A @ B``)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw)


def _euler_xyz(q):
    """Blender 'XYZ' Euler angles ``(x, y, z)`` in radians of unit quaternions ``q = (w, x, y,
    z)`` (a tuple of arrays): ``R = Rz Ry Rx`` read from the rotation matrix's entries."""
    w, x, y, z = q
    r00, r10, r20 = 1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y)
    r21, r22 = 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)
    return np.arctan2(r21, r22), np.arctan2(-r20, np.hypot(r00, r10)), np.arctan2(r10, r00)


def _continuous_euler(q, last=None):
    """XYZ Euler angles ``(x, y, z)``, each (n, k) radians, of k bones' rotation tracks ``q``
    (a ``(w, x, y, z)`` tuple of (n, k) arrays), continuous along the frames; and what the
    next frames continue from (``last``: pass it with the frames that follow).

    Every rotation has two solutions, ``(a, b, c)`` and ``(a + pi, pi - b, c + pi)``. Each frame
    takes the one nearer the previous frame's (each angle by its nearest turn), then every
    angle is unwrapped. Staying on the same solution costs the same from either (the angle
    steps only change sign), and so does changing, so a frame changes solution exactly where
    changing is nearer: the choice is the parity of those frames so far (no loop over frames).
    """
    two_pi = 2.0 * math.pi
    raw = _euler_xyz(q)
    if last is not None:                              # the previous frame leads
        raw = tuple(np.concatenate([p[None], v]) for p, v in zip(last[0], raw))
    a, b, c = raw

    def turn(v):                                     # |v| by its nearest turn
        return np.abs(v - two_pi * np.rint(v / two_pi))
    stay = turn(np.diff(a, axis=0)) + turn(np.diff(b, axis=0)) + turn(np.diff(c, axis=0))
    move = turn(np.diff(a, axis=0) + math.pi) + turn(math.pi - b[1:] - b[:-1]) + turn(np.diff(c, axis=0) + math.pi)
    second = np.zeros(a.shape, dtype=bool)
    second[0] = False if last is None else last[1]
    second[1:] = second[0] ^ (np.cumsum(move < stay, axis=0) % 2 == 1)
    out, turns_at = [], []
    for i, v in enumerate((np.where(second, a + math.pi, a), np.where(second, math.pi - b, b),
                           np.where(second, c + math.pi, c))):
        turns = np.zeros_like(v)
        turns[0] = 0.0 if last is None else last[2][i]
        np.cumsum(np.round((v[:-1] - v[1:]) / two_pi), axis=0, out=turns[1:])
        turns[1:] += turns[0]
        lead = 0 if last is None else 1
        out.append((v + two_pi * turns)[lead:])
        turns_at.append(turns[-1])
    return out, ((a[-1], b[-1], c[-1]), second[-1], turns_at)


def _hemisphere(q, last=None):
    """Quaternion tracks ``(w, x, y, z)`` ((n, k) arrays) made sign-continuous along the
    frames, the first frame with w >= 0 (or on the side of ``last``, the previous frame's
    output: pass the second value returned with the frames that follow)."""
    flips = sum(c[1:] * c[:-1] for c in q) < 0
    sign = np.empty(q[0].shape)
    lead = q[0][0] if last is None else sum(p * c[0] for p, c in zip(last, q))
    sign[0] = np.where(lead < 0, -1.0, 1.0)
    sign[1:] = sign[0] * np.where(np.cumsum(flips, axis=0) % 2 == 1, -1.0, 1.0)
    out = [c * sign for c in q]
    return out, tuple(c[-1] for c in out)


#: frames converted at a time (their arrays stay in the cache)
_CHUNK_FRAMES = 4096


def _rotation_curves(skel, motion, rows, bones, k, rotation_mode):
    """The pose-bone rotation curves of ``bones``: (components, len(bones), n), the components
    Euler x, y, z or quaternion w, x, y, z; converted ``_CHUNK_FRAMES`` at a time."""
    out = np.empty((4 if rotation_mode == "QUATERNION" else 3, len(bones), rows.size))
    last = None
    for at in range(0, rows.size, _CHUNK_FRAMES):
        q = _pose_quaternions(skel, motion, rows[at:at + _CHUNK_FRAMES], bones, k)
        got, last = _hemisphere(q, last) if rotation_mode == "QUATERNION" else _continuous_euler(q, last)
        for i, v in enumerate(got):
            out[i, :, at:at + v.shape[0]] = v.T
    return out


def _pose_quaternions(skel, motion, rows, bones, k):
    """Pose-bone rotations ``P_b = K_b^-1 M_b K_b`` as unit quaternions: a ``(w, x, y, z)``
    tuple of (n, len(bones)) arrays.

    ``M_b`` are the AMC rotations (as :func:`kinematics.dof_rotations` builds them: the
    bone's rotation dofs applied in the dof order, degrees); ``k`` (len(bones), 3, 3) the
    ``K_b``. ``M_b`` is a product of turns about coordinate axes ``e``, so ``P_b`` is the same
    product of the turns by the same angles about ``K_b^-1 e`` (a row of ``K_b``): quaternion
    products over all bones at once, no (n, 3, 3) matrix per bone.
    """
    cols = {c: i for i, c in enumerate(motion.channels)}
    rot = [[d for d in skel.bones[b].dofs if d.startswith("r")] for b in bones]
    p = None
    for place in range(max((len(r) for r in rot), default=0)):      # the first dof, the second, ...
        picked = [j for j, dofs in enumerate(rot) if place < len(dofs)]
        half = np.zeros((rows.size, len(bones)))
        half[:, picked] = motion.values[np.ix_(rows, [cols[f"{bones[j]}.{rot[j][place]}"] for j in picked])]
        half = np.radians(half) / 2.0
        axis = np.zeros((3, len(bones)))                             # K_b^-1 e, zero where no dof
        for j in picked:
            axis[:, j] = k[j, "xyz".index(rot[j][place][1])]
        sin = np.sin(half)
        turn = (np.cos(half), sin * axis[0], sin * axis[1], sin * axis[2])
        p = turn if p is None else _quat_mul(turn, p)                   # after the earlier dofs
    if p is None:
        p = (np.ones((rows.size, len(bones))),) + tuple(np.zeros((rows.size, len(bones))) for _ in range(3))
    return p


# ---------------------------------------------------------------------------------------------
# the rest layout (numpy, before anything is created in Blender)


class _Layout:
    """Rest heads/tails/frames of every bone in armature space."""

    def __init__(self, skel, scale):
        self.skel = skel
        self.unit = skel.length_to_m * scale          # ASF length unit -> scene units
        self.order = []                               # topological, root first
        self.head, self.tail, self.frame, self.axis_frame = {}, {}, {}, {}
        self.end = {}                                 # where the ASF bone ends (children start)
        self.connect, self.short = {}, {}
        g = ASF_TO_BLENDER
        o = kinematics.root_orientation_matrix(skel)
        go = g @ o
        root_head = g @ np.asarray(skel.root_position, dtype=float) * self.unit
        stack = ["root"]
        while stack:
            name = stack.pop()
            self.order.append(name)
            stack.extend(reversed(skel.bones[name].children))
        for name in self.order:
            bone = skel.bones[name]
            if name == "root":
                f = go
                self.head[name] = root_head
                self.end[name] = root_head
                self.axis_frame[name] = f
                self.frame[name] = f                    # K = I: points along the ASF up axis
                self.tail[name] = root_head + f[:, 1] * ROOT_BONE_LENGTH_M * scale
                self.connect[name] = False
                self.short[name] = False
                continue
            f = go @ kinematics.axis_matrix(skel, name)
            head = self.end[bone.parent]
            d = _unit(go @ np.asarray(bone.direction, dtype=float))
            length = bone.length * self.unit
            self.end[name] = head + (d * length if d is not None else 0.0)
            short = d is None or length < MIN_BONE_LENGTH_M * scale
            if short:
                # zero-length ASF bone: a short stand-in along its direction (or its parent's);
                # its children start at its head (= its ASF end), so they are not connected
                if d is None:
                    d = self.frame[bone.parent][:, 1]
                length = MIN_BONE_LENGTH_M * scale
            k = _bone_frame_in_axis(f.T @ d)
            self.axis_frame[name] = f
            self.frame[name] = f @ k
            self.head[name] = head
            self.tail[name] = head + d * length
            self.short[name] = short
            self.connect[name] = bone.parent != "root" and not self.short[bone.parent]


def _check_skeleton(skel, path):
    """What the importer cannot build (the reader already refused broken hierarchies)."""
    for name, bone in skel.bones.items():
        if name == "root":
            continue
        for d in bone.dofs:
            if d in ("tx", "ty", "tz", "l"):
                raise MotionFileError(path, f"bone {name!r}: the {d!r} dof (translation/length on a "
                                            "non-root bone) is not supported by the importer")


def find_asf_for(amc_path):
    """The skeleton beside an AMC file: ``<subject>.asf`` (``86.asf`` for ``86_01.amc``), else the
    only ``.asf`` in its folder, else None."""
    folder = os.path.dirname(os.path.abspath(amc_path))
    stem = os.path.splitext(os.path.basename(amc_path))[0]
    cand = os.path.join(folder, stem.split("_", 1)[0] + ".asf")
    if os.path.isfile(cand):
        return cand
    try:
        asfs = [f for f in os.listdir(folder) if f.lower().endswith(".asf")]
    except OSError:
        return None
    return os.path.join(folder, asfs[0]) if len(asfs) == 1 else None


# ---------------------------------------------------------------------------------------------
# Blender side


def _euler_or_quat_paths(rotation_mode):
    if rotation_mode == "QUATERNION":
        return "rotation_quaternion", 4
    return "rotation_euler", 3


def _write_curve(fcurves, data_path, index, group, co, values, linear):
    """One F-curve, one linear key per frame: ``co`` (n, 2) float32 holds the frames in its first
    column (the second is overwritten with ``values``). ``linear`` is a (n,) uint8 array of the LINEAR
    interpolation value (uint8 is the keyframe's own type: the copy is direct). The keys are
    in frame order and ``co_ui`` moves each new key's handles with it (they are unused by
    linear keys; Blender recomputes them when a key is edited), so ``FCurve.update()`` (sort
    and handles, most of the time of a curve) has nothing to do and is not called."""
    fc = compat.new_fcurve(fcurves, data_path, index, group)
    kps = fc.keyframe_points
    kps.add(co.shape[0])
    co[:, 1] = values
    kps.foreach_set("co_ui", co.ravel())
    kps.foreach_set("interpolation", linear)
    return fc


def _set_mode_object(context):
    obj = context.view_layer.objects.active if context.view_layer else None
    if obj is not None and obj.mode != 'OBJECT':
        bpy.ops.object.mode_set(mode='OBJECT')


def _discard(created, context):
    """Remove what a failed import created (object, armature, action)."""
    obj = created.get("object")
    try:
        if obj is not None and context.view_layer.objects.active == obj and obj.mode != 'OBJECT':
            bpy.ops.object.mode_set(mode='OBJECT')
    except (RuntimeError, ReferenceError):
        pass
    for key, coll in (("action", bpy.data.actions), ("object", bpy.data.objects),
                      ("armature", bpy.data.armatures)):
        idb = created.get(key)
        if idb is not None:
            try:
                coll.remove(idb)
            except (ReferenceError, RuntimeError):
                pass


def import_asf_amc(context, asf_path, amc_path=None, *, scale=1.0, step=1, start_frame=None,
                   rotation_mode="XYZ", skeleton_only=False, fps=None, set_scene=True):
    """Import an ASF skeleton (and optionally an AMC motion) as an armature object.

    Parameters
    ----------
    context : bpy.types.Context
    asf_path, amc_path : str
        The skeleton and the motion (None, or ``skeleton_only``: the armature only).
    scale : float
        Multiplier on real size: 1.0 gives metres (ASF units via ``:units length``).
    step : int
        Import every ``step``-th AMC frame (4 takes CMU's 120 fps to 30 fps).
    start_frame : int or None
        Scene frame of the first imported sample; None: the AMC's first frame number.
    rotation_mode : {"XYZ", "QUATERNION"}
        Pose-bone rotation mode and the F-curves written.
    fps : float or None
        The capture rate (AMC files do not store it); None: CMU's 120.
    set_scene : bool
        Set the scene's frame rate and frame range from the motion.

    Returns
    -------
    bpy.types.Object
        The armature object, active and selected; ``obj.animation_data.action`` is the new
        action named after the AMC file.

    Raises
    ------
    BSSegmentError
        Bad or mismatched files (:class:`MotionFileError`) or options (:class:`ParameterError`);
        nothing is left behind in the blend data.
    """
    t0 = time.perf_counter()
    context = context or bpy.context
    if not (isinstance(scale, (int, float)) and math.isfinite(scale) and SCALE_RANGE[0] <= scale <= SCALE_RANGE[1]):
        raise ParameterError(f"scale must be a multiplier from {SCALE_RANGE[0]:g} to {SCALE_RANGE[1]:g}, got {scale!r}")
    if int(step) != step or step < 1:
        raise ParameterError(f"frame step must be a whole number >= 1, got {step!r}")
    step = int(step)
    if rotation_mode not in ROTATION_MODES:
        raise ParameterError(f"rotation mode must be one of {', '.join(ROTATION_MODES)}, got {rotation_mode!r}")
    rate = CMU_FPS if fps is None else float(fps)
    if not (math.isfinite(rate) and rate > 0):
        raise ParameterError(f"frame rate must be positive, got {fps!r}")
    if not asf_path:
        raise ParameterError("no skeleton (.asf) file given")

    # Everything that can fail on bad input happens before any datablock exists.
    skel = read_asf(asf_path)
    _check_skeleton(skel, asf_path)
    motion = None
    if amc_path and not skeleton_only:
        motion = read_amc(amc_path, asf=skel, fps=rate)
        if motion.n_frames < 1:
            raise MotionFileError(amc_path, "no frames")
    layout = _Layout(skel, float(scale))
    rows = np.arange(0, motion.n_frames, step) if motion is not None else None
    trans = kinematics.root_translation(skel, motion, rows) if motion is not None else None
    if start_frame is None:
        start_frame = motion.frame_start if motion is not None else context.scene.frame_start
    start_frame = int(start_frame)

    stats = ImportStats()
    created = {}
    scene = context.scene
    prev_active = context.view_layer.objects.active
    prev_selected = [o for o in context.view_layer.objects if o.select_get()]
    try:
        _set_mode_object(context)
        name = os.path.splitext(os.path.basename(asf_path))[0] or "acclaim"
        arm = bpy.data.armatures.new(name)
        created["armature"] = arm
        obj = bpy.data.objects.new(name, arm)
        created["object"] = obj
        collection = context.collection or scene.collection
        collection.objects.link(obj)
        if obj.name not in context.view_layer.objects:
            collection.objects.unlink(obj)
            scene.collection.objects.link(obj)
        for o in prev_selected:
            o.select_set(False)
        context.view_layer.objects.active = obj
        obj.select_set(True)

        bpy.ops.object.mode_set(mode='EDIT')
        ebs = {}
        for bname in layout.order:
            eb = arm.edit_bones.new(bname)
            eb.head = layout.head[bname].tolist()
            eb.tail = layout.tail[bname].tolist()
            eb.align_roll(layout.frame[bname][:, 2].tolist())
            parent = skel.bones[bname].parent
            if parent is not None:
                eb.parent = ebs[parent]
                eb.use_connect = bool(layout.connect[bname])
            ebs[bname] = eb
        bpy.ops.object.mode_set(mode='OBJECT')
        if len(arm.bones) != len(layout.order):
            raise RuntimeError(f"armature has {len(arm.bones)} bones, expected {len(layout.order)}")

        # Convert with the rest frames Blender built (head/tail/roll in float32: within ~1e-6 of
        # the design), made exactly orthonormal, so the pose is exact for this armature.
        rest = {}
        for bname in layout.order:
            built = np.array(arm.bones[bname].matrix_local, dtype=np.float64)[:3, :3]
            if np.abs(built - layout.frame[bname]).max() > 1e-3:
                raise RuntimeError(f"bone '{bname}': Blender built a different rest frame than designed")
            u, _s, vt = np.linalg.svd(built)
            rest[bname] = u @ vt
        stats.n_bones = len(layout.order)

        path_name, size = _euler_or_quat_paths(rotation_mode)
        for pb in obj.pose.bones:
            pb.rotation_mode = rotation_mode

        if motion is not None:
            n = rows.shape[0]
            co = np.empty((n, 2), dtype=np.float32)                   # frame, value of each key
            co[:, 0] = start_frame + np.arange(n, dtype=np.float64)
            animated = [b for b in layout.order if any(d.startswith("r") for d in skel.bones[b].dofs)]
            k = np.array([layout.axis_frame[b].T @ rest[b] for b in animated]).reshape(-1, 3, 3)  # K_b = F_b^-1 R_b
            values = _rotation_curves(skel, motion, rows, animated, k, rotation_mode)   # per component

            action_name = os.path.splitext(os.path.basename(amc_path))[0] or "acclaim"
            action, slot, fcurves = compat.new_action_for(obj.name, action_name)
            created["action"] = action
            linear = np.full(n, bpy.types.Keyframe.bl_rna.properties["interpolation"].enum_items["LINEAR"].value,
                             dtype=np.uint8)
            if "root" in skel.bones and any(d.startswith("t") for d in skel.bones["root"].dofs):
                loc = (rest["root"].T @ (ASF_TO_BLENDER @ trans.T)).T * layout.unit
                for i in range(3):
                    _write_curve(fcurves, 'pose.bones["root"].location', i, "root", co, loc[:, i], linear)
                    stats.n_fcurves += 1
            for j, bname in enumerate(animated):
                path = f'pose.bones["{_escape(bname)}"].{path_name}'
                for i in range(size):
                    _write_curve(fcurves, path, i, bname, co, values[i, j], linear)
                    stats.n_fcurves += 1
            compat.assign_action(obj, action, slot)
            action["bsseg_amc"] = os.path.abspath(amc_path)
            action["bsseg_source_fps"] = rate
            action["bsseg_frame_step"] = step
            action["bsseg_amc_first_frame"] = int(motion.frame_start)
            stats.n_frames = n
            if set_scene:
                eff = rate / step
                ifps = max(1, int(round(eff)))
                scene.render.fps = ifps
                scene.render.fps_base = ifps / eff
                scene.frame_start = start_frame
                scene.frame_end = start_frame + n - 1
                scene.frame_current = start_frame
                scene.frame_preview_start = start_frame
                scene.frame_preview_end = start_frame + n - 1
        obj["bsseg_asf"] = os.path.abspath(asf_path)
        obj["bsseg_length_unit"] = layout.unit
    except BaseException:
        _discard(created, context)
        try:
            for o in prev_selected:
                o.select_set(True)
            context.view_layer.objects.active = prev_active
        except (ReferenceError, RuntimeError):
            pass
        raise
    stats.seconds = time.perf_counter() - t0
    obj["bsseg_import"] = {"bones": stats.n_bones, "frames": stats.n_frames,
                           "fcurves": stats.n_fcurves, "seconds": stats.seconds}
    return obj


def _escape(name):
    return name.replace("\\", "\\\\").replace('"', '\\"')


# ---------------------------------------------------------------------------------------------
# operator


class BSSEG_OT_import_acclaim(bpy.types.Operator, ImportHelper):
    """Import an Acclaim skeleton (.asf) and motion (.amc), e.g. from the CMU motion capture database"""
    bl_idname = "bsseg.import_acclaim"
    bl_label = "Import Acclaim"
    bl_options = {'REGISTER', 'UNDO', 'PRESET'}

    filter_glob: StringProperty(default="*.asf;*.amc", options={'HIDDEN'})
    files: CollectionProperty(type=bpy.types.OperatorFileListElement, options={'HIDDEN', 'SKIP_SAVE'})
    directory: StringProperty(subtype='DIR_PATH', options={'HIDDEN', 'SKIP_SAVE'})

    asf_filepath: StringProperty(
        name="Skeleton", subtype='FILE_PATH', options={'SKIP_SAVE'},
        description="ASF file for the motion; empty: the .asf selected with it, "
                    "or <subject>.asf beside the .amc (86.asf for 86_01.amc)")
    scale: FloatProperty(
        name="Scale", default=1.0, min=SCALE_RANGE[0], max=SCALE_RANGE[1], soft_min=0.001, soft_max=100.0,
        description="Multiplier on real size: 1.0 imports in metres (ASF units converted "
                    "with the file's :units length)")
    frame_step: IntProperty(
        name="Frame Step", default=1, min=1, max=1000,
        description="Import every n-th frame (4: CMU's 120 fps becomes 30 fps)")
    source_fps: FloatProperty(
        name="Capture Rate", default=CMU_FPS, min=1.0, max=10000.0,
        description="Frames per second of the AMC file (not stored in it; CMU: 120)")
    use_file_start: BoolProperty(
        name="File's Frame Numbers", default=True,
        description="The first imported frame keeps the AMC's frame number (CMU: 1)")
    start_frame: IntProperty(
        name="Start Frame", default=1, description="Scene frame of the first imported frame")
    rotation_mode: EnumProperty(
        name="Rotation", default='XYZ',
        items=(('XYZ', "Euler XYZ", "Pose bones use XYZ Euler rotation"),
               ('QUATERNION', "Quaternion", "Pose bones use quaternion rotation")))
    skeleton_only: BoolProperty(
        name="Skeleton Only", default=False, description="Build the armature, ignore the motion")
    set_scene: BoolProperty(
        name="Set Scene Range", default=True,
        description="Set the scene's frame rate, frame range and preview range to the imported frames, "
                    "and show them in the timeline and animation editors")

    def draw(self, context):
        # The file browser's sidebar is narrow: labels above their fields, short names,
        # the details in the tooltips.
        layout = self.layout
        layout.use_property_split = False
        layout.use_property_decorate = False
        layout.label(text="Skeleton (.asf)")
        layout.prop(self, "asf_filepath", text="")
        layout.prop(self, "scale")
        layout.prop(self, "rotation_mode")
        layout.prop(self, "skeleton_only")
        col = layout.column()
        col.enabled = not self.skeleton_only
        col.prop(self, "source_fps")
        col.prop(self, "frame_step")
        col.label(text=f"Imported: {self.source_fps / self.frame_step:.4g} fps")
        col.prop(self, "use_file_start")
        sub = col.column()
        sub.enabled = not self.use_file_start
        sub.prop(self, "start_frame")
        col.prop(self, "set_scene")

    def _paths(self):
        names = [f.name for f in self.files if f.name]
        if names:
            folder = self.directory or os.path.dirname(self.filepath)
            return [os.path.join(folder, n) for n in names]
        return [self.filepath] if self.filepath else []

    def execute(self, context):
        try:
            jobs = resolve_files(self._paths(), self.asf_filepath or None)
        except BSSegmentError as exc:
            self.report({'ERROR'}, str(exc))
            return {'CANCELLED'}
        done = []
        for asf, amc in jobs:
            try:
                obj = import_asf_amc(
                    context, asf, amc, scale=self.scale, step=self.frame_step,
                    start_frame=None if self.use_file_start else self.start_frame,
                    rotation_mode=self.rotation_mode, skeleton_only=self.skeleton_only,
                    fps=self.source_fps, set_scene=self.set_scene)
            except BSSegmentError as exc:
                self.report({'ERROR'}, str(exc))
                return {'FINISHED'} if done else {'CANCELLED'}
            except Exception as exc:  # never a traceback in the UI; nothing was left behind
                self.report({'ERROR'}, f"Acclaim import failed: {type(exc).__name__}: {exc}")
                return {'FINISHED'} if done else {'CANCELLED'}
            done.append(obj)
        if self.set_scene and any(o.animation_data and o.animation_data.action for o in done):
            show_scene_range(context)
        for obj in done:
            info = obj.get("bsseg_import", {})
            what = (f"{info.get('frames', 0)} frames" if obj.animation_data and obj.animation_data.action
                    else "skeleton only")
            self.report({'INFO'}, f"Imported '{obj.name}' ({info.get('bones', 0)} bones, {what}) "
                                  f"in {info.get('seconds', 0.0):.1f} s")
        return {'FINISHED'}


_VIEW_ALL = {'DOPESHEET_EDITOR': "action", 'NLA_EDITOR': "nla", 'GRAPH_EDITOR': "graph"}


def show_scene_range(context):
    """Frame the scene's range in every timeline, dope sheet, NLA and graph editor of the
    window (after an import the views still show the old range, e.g. 1-250)."""
    window, screen = getattr(context, "window", None), getattr(context, "screen", None)
    if window is None or screen is None:
        return 0
    done = 0
    for area in screen.areas:
        module = _VIEW_ALL.get(area.type)
        region = next((r for r in area.regions if r.type == 'WINDOW'), None)
        if module is None or region is None:
            continue
        try:
            with context.temp_override(window=window, area=area, region=region):
                getattr(bpy.ops, module).view_all()
            done += 1
        except (RuntimeError, AttributeError):
            pass
    return done


def resolve_files(paths, asf=None):
    """Pair selected files into ``[(asf, amc or None), ...]``.

    One ASF with any number of AMCs (each gets its own armature); AMCs alone use the
    skeleton beside them (:func:`find_asf_for`); an ASF alone imports the skeleton.
    Raises :class:`MotionFileError` / :class:`ParameterError` with a one-line message.
    """
    if not paths:
        raise ParameterError("no file selected: pick an .asf and/or .amc file")
    asfs = [p for p in paths if p.lower().endswith(".asf")]
    amcs = [p for p in paths if p.lower().endswith(".amc")]
    other = [p for p in paths if p not in asfs and p not in amcs]
    if other:
        raise MotionFileError(other[0], "not an Acclaim file: select .asf and/or .amc files")
    if asf:
        asfs = [asf]
    if len(asfs) > 1:
        raise ParameterError(f"{len(asfs)} skeletons selected: select one .asf with its .amc files")
    from ..bs_segment.io._text import check_regular
    for p in asfs + amcs:
        check_regular(p)            # missing, a FIFO, a folder, a device: said as what it is
    if not amcs:
        return [(asfs[0], None)]
    jobs = []
    for amc in amcs:
        skel = asfs[0] if asfs else find_asf_for(amc)
        if skel is None:
            raise MotionFileError(amc, "no skeleton found beside it: select the .asf together with the .amc")
        jobs.append((skel, amc))
    return jobs


def menu_func_import(self, context):
    self.layout.operator(BSSEG_OT_import_acclaim.bl_idname, text="Acclaim Motion Capture (.asf/.amc)")


class BSSEG_FH_acclaim(bpy.types.FileHandler):
    """Drag and drop .asf/.amc files into the viewport."""
    bl_idname = "BSSEG_FH_acclaim"
    bl_label = "Acclaim Motion Capture"
    bl_import_operator = "bsseg.import_acclaim"
    bl_file_extensions = ".asf;.amc"

    @classmethod
    def poll_drop(cls, context):
        return context.area is not None and context.area.type == 'VIEW_3D'


classes = (BSSEG_OT_import_acclaim, BSSEG_FH_acclaim)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.TOPBAR_MT_file_import.append(menu_func_import)


def unregister():
    bpy.types.TOPBAR_MT_file_import.remove(menu_func_import)
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
