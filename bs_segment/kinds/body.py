"""The body's own signals for naming: where the pelvis, feet, hands and head are, by forward
kinematics of the skeleton a reader kept in ``Motion.meta`` (a BVH ``hierarchy``, an ASF
skeleton ``asf``, or a ``rig`` of bones with rest frames, as Blender's armatures have).

A skeleton is read as a tree of nodes; node ``k`` sits at ``p_parent + W @ offset_k``, where
``W`` is its parent's world rotation (BVH: a joint's offset lives in its parent's frame) or its
own (ASF: a bone runs along its own direction, ``kinematics.py``), and its world rotation is
``W_parent @ C R C^T`` (``R`` the joint's rotation in the motion, ``C`` the ASF axis frame;
identity for BVH) or, for a rig, ``W_parent @ B R`` (``B`` the bone's rest frame in its parent's). The rest pose (every rotation the identity) gives each node's place in the
body: the legs are the root's subtrees that reach the floor, the feet their nodes within an
ankle height of their lowest point, the hands the ends of the subtrees that branch off the
spine to the sides, the head the highest end.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..features import _up, analysis_step, joint_quat, root_translation
from ..kinematics import axis_matrix, euler_matrices, root_orientation_matrix
from ..rotations import matrix_from_quat

__all__ = ["Body", "body_signals", "SIGNAL_FPS"]

#: The signals are read at most this many samples per second (a foot's contact lasts a
#: tenth of a second or more even in a sprint).
SIGNAL_FPS = 60.0


@dataclass
class _Node:
    name: str
    parent: int  # -1 for the root
    offset: np.ndarray
    joint: str | None  # the motion joint rotating it
    axis: np.ndarray | None  # ASF axis frame C: the joint turns by C R C^T
    own: bool  # its offset turns with its own rotation (ASF), else with its parent's (BVH)
    rest: np.ndarray | None = None  # a rig bone's rest frame in its parent's: it turns by rest @ R


@dataclass
class Body:
    """Per-sample signals of a take, in the skeleton's size.

    ``fps`` is the signals' rate, ``step`` source frames per sample, ``leg`` the rest height
    (file units), ``metres`` metres per file unit or None, ``up`` the unit up vector.
    ``root`` (n, 3) is the pelvis, ``heading`` (n,) its facing about up (radians,
    unwrapped) or None; ``feet`` is a list of (n, k, 3) foot points per leg, ``limbs``
    ``{name: (n, 3)}`` the end of each limb, ``head`` and ``chest`` (where the arms branch off) (n, 3) or None; positions are in
    file units.
    """

    fps: float
    step: int
    leg: float
    metres: float | None
    up: np.ndarray
    root: np.ndarray
    heading: np.ndarray | None
    feet: list
    limbs: dict
    head: np.ndarray | None
    chest: np.ndarray | None

    def height(self, p):
        """Heights along up of points ``p`` (..., 3)."""
        return p @ self.up


def _bvh_nodes(hierarchy):
    nodes, index = [], {}
    for j in hierarchy:
        parent = index.get(j.parent, -1) if nodes else -1
        index[j.name] = len(nodes)
        nodes.append(_Node(j.name, parent, np.asarray(j.offset, float), j.name, None, False))
        if j.end_site is not None:
            nodes.append(_Node(j.name + ".end", index[j.name], np.asarray(j.end_site, float), None, None, False))
    return nodes


def _asf_nodes(skel):
    nodes, index, stack = [], {}, ["root"]
    while stack:  # parents before children
        name = stack.pop()
        bone = skel.bones[name]
        index[name] = len(nodes)
        off = np.zeros(3) if name == "root" else np.asarray(bone.direction, float) * bone.length
        nodes.append(_Node(name, index.get(bone.parent, -1), off, name,
                           None if name == "root" else axis_matrix(skel, name), True))
        stack.extend(reversed(bone.children))
    return nodes


def _rig_nodes(rig):
    """Nodes of ``meta["rig"]``: rows ``(name, parent, head, rest, tail)``, parents first: the
    bone's head in its parent's frame, its rest frame in its parent's (3, 3), and its tail in its
    own frame (Blender's ``matrix_local`` of parent and bone, and ``(0, length, 0)``), all in
    the frame and units of the root's translation (the root's own rest frame)."""
    nodes, index, parents = [], {}, {row[1] for row in rig}
    for name, parent, head, rest, tail in rig:
        index[name] = len(nodes)
        nodes.append(_Node(name, index.get(parent, -1), np.asarray(head, float), name, None, False,
                           np.asarray(rest, float)))
        if name not in parents:
            nodes.append(_Node(name + ".end", index[name], np.asarray(tail, float), None, None, False))
    nodes[0].offset = np.zeros(3)
    return nodes


def _nodes(motion):
    meta = motion.meta or {}
    if meta.get("rig"):
        return _rig_nodes(meta["rig"])
    if meta.get("asf") is not None:
        return _asf_nodes(meta["asf"])
    if meta.get("hierarchy"):
        return _bvh_nodes(meta["hierarchy"])
    return None


def _rotations(motion, rows, only=None):
    """World-free rotation matrices (n, 3, 3) of the motion's joints (``only``: of these names)."""
    out = {}
    for j in motion.joints:
        if only is not None and j.name not in only:
            continue
        if j.kind == "euler":
            out[j.name] = euler_matrices(motion.values[np.ix_(rows, list(j.channels))], j.order)
        elif j.kind in ("quaternion", "axis_angle"):
            out[j.name] = matrix_from_quat(joint_quat(motion, j)[rows])
    return out


def _forward(nodes, rotations, origin, root_w):
    """Positions (n_nodes, n, 3) of every node."""
    n = origin.shape[0]
    pos = np.empty((len(nodes), n, 3))
    world = [None] * len(nodes)
    for k, node in enumerate(nodes):
        if node.parent < 0:
            w = root_w @ rotations[node.joint] if node.joint in rotations else np.broadcast_to(root_w, (n, 3, 3))
            world[k], pos[k] = w, origin
            continue
        wp = world[node.parent]
        r = rotations.get(node.joint) if node.joint else None
        if r is not None and node.axis is not None:
            r = node.axis @ r @ node.axis.T
        if node.rest is not None:
            r = node.rest if r is None else node.rest @ r
        w = wp if r is None else wp @ r
        world[k] = w
        pos[k] = pos[node.parent] + (w if node.own else wp) @ node.offset
    return pos


def _rest(nodes):
    """Every node's rest position (the root at the origin, every joint unturned)."""
    return _forward(nodes, {}, np.zeros((1, 3)), np.eye(3))[:, 0]


def _parts(nodes, rest, up, leg):
    """Indices of the feet (a list per leg), the limb ends ``{name: index}``, the head and the
    chest (or None), and the body's facing at rest (or None)."""
    children = [[] for _ in nodes]
    for k, node in enumerate(nodes):
        if node.parent >= 0:
            children[node.parent].append(k)
    h = rest @ up
    legs, spine = [], []
    for c in children[0]:
        sub = _subtree(children, c)
        (legs if h[min(sub, key=lambda i: h[i])] < -0.7 * leg else spine).append(sub)
    feet, limbs, toes, knees = [], {}, [], []
    for sub in legs:
        low = min(sub, key=lambda i: h[i])
        feet.append([i for i in sub if h[i] < h[low] + ANKLE_SHARE * leg])
        toes.append(rest[low])
        knees.append(rest[min(sub, key=lambda i: abs(h[i] + 0.5 * leg))])
    forward = None
    if legs:  # knees to toes, the legs' splay cancelling: the facing
        f = np.mean(toes, axis=0) - np.mean(knees, axis=0)
        f -= (f @ up) * up
        forward = f / np.linalg.norm(f) if np.linalg.norm(f) > 1e-9 * leg else None
    side = np.cross(up, forward) if forward is not None else None
    for k, sub in enumerate(legs):
        limbs[_side(nodes, sub, rest, side, k) + " leg"] = min(sub, key=lambda i: h[i])
    head = chest = None
    depth = _depths(nodes)
    for sub in spine:
        arms = _arms(children, depth, sub)
        if arms is not None:
            branches, head, chest = arms
            for k, br in enumerate(branches):
                limbs[_side(nodes, br, rest, side, k) + " arm"] = max(br, key=lambda i: depth[i])
            break
    return feet, limbs, head, chest, forward


def _subtree(children, k):
    out, stack = [], [k]
    while stack:
        i = stack.pop()
        out.append(i)
        stack.extend(children[i])
    return out


def _depths(nodes):
    """Rest length of the chain from the root to every node."""
    d = np.zeros(len(nodes))
    for k, node in enumerate(nodes):
        if node.parent >= 0:
            d[k] = d[node.parent] + float(np.linalg.norm(node.offset))
    return d


def _arms(children, depth, spine):
    """The two arm subtrees, the head's index and the chest's: at the first spine node (the
    chest) with three branches or more, its two longest branches are the arms and the end of
    the others the head."""
    for i in sorted(spine, key=lambda k: depth[k]):
        if len(children[i]) < 3:
            continue
        reach = sorted(((depth[_subtree(children, c)].max(), _subtree(children, c)) for c in children[i]),
                       key=lambda r: -r[0])
        others = [j for _, sub in reach[2:] for j in sub]
        return [reach[0][1], reach[1][1]], max(others, key=lambda j: depth[j]), i
    return None


def _side(nodes, sub, rest, side, k):
    """``"left"`` or ``"right"``: by where the limb stands out to a side at rest, else by its
    name (``Left...``, ``L_...``), else by its order."""
    if side is not None:
        x = float(np.mean(rest[sub] @ side))
        if abs(x) > 1e-6 * max(1.0, float(np.abs(rest).max())):
            return "left" if x > 0 else "right"
    name = nodes[sub[0]].name.lower()
    if name.startswith(("left", "l_")):
        return "left"
    if name.startswith(("right", "r_")):
        return "right"
    return ("first", "second")[k % 2]


#: A foot's points are those within an ankle height of its lowest: the ankle stands 0.039 of the
#: body's height over the floor and the hip 0.530 (Winter 2009, anthropometric table 4.1), so
#: 0.074 of the leg.
ANKLE_SHARE = 0.039 / 0.530


def body_signals(motion, *, fps=SIGNAL_FPS):
    """The take's :class:`Body` at most ``fps`` samples per second, or None where the motion
    has no up, rest height, root translation or skeleton."""
    meta = motion.meta or {}
    leg = meta.get("rest_height")
    up = _up(motion)
    trans = root_translation(motion)
    if up is None or trans is None or leg is None or not np.isfinite(leg) or not leg > 0:
        return None
    step = analysis_step(motion.fps, fps)
    rows = np.arange(0, motion.n_frames, step)
    origin = motion.values[np.ix_(rows, list(trans.channels))]
    nodes = _nodes(motion)
    rot = next((j for j in motion.joints if j.is_root and j.kind != "translation"), None)
    metres = meta.get("metres_per_unit")
    feet, limbs, head, chest, heading = [], {}, None, None, None
    if nodes is not None:
        skel = meta.get("asf")
        root_w = root_orientation_matrix(skel) if skel is not None else np.eye(3)
        if skel is not None:
            origin = origin + np.asarray(skel.root_position, float)
        rotations = _rotations(motion, rows)
        if rot is not None and nodes[0].joint != rot.name:
            nodes[0].joint = rot.name
        pos = _forward(nodes, rotations, origin, root_w)
        rest = _rest(nodes)
        f_idx, l_idx, h_idx, c_idx, fwd = _parts(nodes, rest, up, leg)
        feet = [pos[i].transpose(1, 0, 2) for i in f_idx]
        limbs = {k: pos[i] for k, i in l_idx.items()}
        head = pos[h_idx] if h_idx is not None else None
        chest = pos[c_idx] if c_idx is not None else None
    else:
        root_w, fwd, rotations = np.eye(3), None, _rotations(motion, rows, only={rot.name}) if rot is not None else {}
    if rot is not None:  # any axis on the floor turns as the body's facing does
        fwd = _floor_axis(up) if fwd is None or not np.linalg.norm(fwd - (fwd @ up) * up) > 0 else fwd - (fwd @ up) * up
        heading = _heading(np.einsum("nij,j->ni", root_w @ rotations[rot.name], fwd), up)
    return Body(fps=motion.fps / step, step=step, leg=float(leg), metres=metres, up=up, root=origin,
                heading=heading, feet=feet, limbs=limbs, head=head, chest=chest)


def _floor_axis(up):
    """A unit vector on the floor (perpendicular to ``up``)."""
    a = np.array([1.0, 0.0, 0.0]) if abs(up[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e = a - (a @ up) * up
    return e / np.linalg.norm(e)


def _heading(facing, up):
    """Unwrapped angle (radians) of ``facing`` (n, 3) about ``up`` on the floor."""
    e1 = _floor_axis(up)
    e2 = np.cross(up, e1)
    return np.unwrap(np.arctan2(facing @ e2, facing @ e1))
