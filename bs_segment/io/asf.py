"""Acclaim skeleton (ASF) reader.

Reads the parts of an ASF file that the segmentation and the Blender importer need:
units, the root's channel order, and every bone's direction, length, axis (with its
rotation order), degrees of freedom, limits and parent. Windows line endings and
``#`` comments are accepted. The file is described in the Acclaim "ASF/AMC" note
(Lander, 1998; the format of the CMU Graphics Lab motion capture database).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import MotionFileError
from ._text import read_lines

#: The longest bone an ASF file may give, in its own length units (a kilometre-long bone is a typo).
MAX_BONE_LENGTH = 1e6

__all__ = ["Bone", "Skeleton", "read_asf", "DOF_NAMES"]

DOF_NAMES = ("tx", "ty", "tz", "rx", "ry", "rz", "l")


@dataclass
class Bone:
    """One ASF bone.

    ``direction`` is a unit vector in the global (rest) frame, ``length`` is in ASF
    length units (multiply by ``Skeleton.length_to_m`` for metres), ``axis`` are the
    x, y, z angles of the bone's local axis frame in the skeleton's angle unit (always
    listed x, y, z; ``axis_order`` says in which order they are applied),
    ``dofs`` are the animated channels in the order AMC lists their values.
    """

    name: str
    id: int | None = None
    direction: np.ndarray = field(default_factory=lambda: np.zeros(3))
    length: float = 0.0
    axis: np.ndarray = field(default_factory=lambda: np.zeros(3))
    axis_order: str = "XYZ"
    dofs: tuple = ()
    limits: list = field(default_factory=list)
    parent: str | None = None
    children: list = field(default_factory=list)


@dataclass
class Skeleton:
    """An ASF skeleton: ``bones`` in file order (the root is ``bones["root"]``)."""

    name: str
    units: dict
    angle_unit: str
    root_order: tuple
    root_axis_order: str
    root_position: np.ndarray
    root_orientation: np.ndarray
    bones: dict
    source: str | None = None

    @property
    def length_to_m(self) -> float:
        """Metres per ASF length unit.

        ASF ``length`` is the multiplier that takes file lengths to inches (CMU data:
        0.45, i.e. file units are 1/0.45 inch), so metres = value / length * 0.0254.
        """
        return 0.0254 / float(self.units.get("length", 1.0))

    def dof_bones(self):
        """Names of the bones that AMC frames carry values for (root first)."""
        return ["root"] + [b.name for b in self.bones.values() if b.name != "root" and b.dofs]

    def rest_points(self):
        """The end of every bone in the rest pose, the root at the origin (file length units,
        as the root's translation; :func:`bone_ends`)."""
        return bone_ends({b.name: (b.parent, b.direction, b.length) for b in self.bones.values() if b.name != "root"})

    def chain(self, name):
        """Bone names from the root down to ``name``."""
        out = []
        while name is not None:
            out.append(name)
            name = self.bones[name].parent
        return out[::-1]


def bone_ends(bones):
    """The rest-pose end of every bone of ``bones`` (name -> ``(parent, direction, length)``,
    ``direction`` in the global frame, any length) and of ``root`` at the origin: each bone runs
    ``length`` along its direction from its parent's end."""
    ends = {"root": np.zeros(3)}

    def end(name):
        if name not in ends:
            parent, direction, length = bones[name]
            d = np.asarray(direction, dtype=np.float64)
            n = np.linalg.norm(d)
            ends[name] = end(parent) + (length / n * d if n > 0 else 0.0)
        return ends[name]

    return [end(name) for name in ["root", *bones]]


def _floats(path, lineno, tokens, count=None):
    try:
        vals = [float(t) for t in tokens]
    except ValueError:
        raise MotionFileError(path, f"expected numbers, got {' '.join(tokens)!r}", lineno) from None
    if count is not None and len(vals) != count:
        raise MotionFileError(path, f"expected {count} numbers, got {len(vals)}", lineno)
    if not all(math.isfinite(v) for v in vals):
        raise MotionFileError(path, f"expected finite numbers, got {' '.join(tokens)!r}", lineno)
    return vals


def read_asf(path) -> Skeleton:
    """Read an ASF skeleton file.

    Raises
    ------
    MotionFileError
        Empty or malformed file, unknown keyword values, a hierarchy naming an unknown bone.
    """
    lines = read_lines(path)
    section = None
    units = {}
    name = ""
    root = {"order": ("TX", "TY", "TZ", "RX", "RY", "RZ"), "axis": "XYZ",
            "position": np.zeros(3), "orientation": np.zeros(3)}
    bones = {"root": Bone("root")}
    current = None
    in_limits = False
    saw_bonedata = False
    for lineno, raw in lines:
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        if line.startswith(":"):
            key, _, rest = line[1:].partition(" ")
            section = key.lower()
            in_limits = False
            if section == "name":
                name = rest.strip()
            elif section == "bonedata":
                saw_bonedata = True
            continue
        tokens = line.split()
        head = tokens[0].lower()
        if section == "units":
            if len(tokens) != 2:
                raise MotionFileError(path, f"bad units line {line!r}", lineno)
            units[head] = tokens[1] if head == "angle" else _floats(path, lineno, tokens[1:], 1)[0]
            if head == "length" and not units[head] > 0:  # file units -> inches: a divisor
                raise MotionFileError(path, f":units length must be a positive number, got {tokens[1]}", lineno)
        elif section == "root":
            if head == "order":
                order = tuple(t.upper() for t in tokens[1:])
                bad = [t for t in order if t.lower() not in DOF_NAMES]
                if bad:
                    raise MotionFileError(path, f"unknown root channel {bad[0]!r}", lineno)
                root["order"] = order
            elif head == "axis":
                root["axis"] = tokens[1].upper() if len(tokens) > 1 else "XYZ"
            elif head in ("position", "orientation"):
                root[head] = np.array(_floats(path, lineno, tokens[1:], 3))
        elif section == "bonedata":
            if head == "begin":
                current = Bone("")
                in_limits = False
            elif head == "end":
                if current is None or not current.name:
                    raise MotionFileError(path, "bone without a name", lineno)
                bones[current.name] = current
                current = None
                in_limits = False
            elif current is None:
                raise MotionFileError(path, f"{tokens[0]!r} outside begin/end", lineno)
            elif head == "id":
                current.id = int(_floats(path, lineno, tokens[1:], 1)[0])
            elif head == "name":
                if len(tokens) != 2:
                    raise MotionFileError(path, "bone name must be one word", lineno)
                current.name = tokens[1]
            elif head == "direction":
                current.direction = np.array(_floats(path, lineno, tokens[1:], 3))
            elif head == "length":  # 0 is a joint without extent (the importer draws a 1 mm bone)
                current.length = _floats(path, lineno, tokens[1:], 1)[0]
                if current.length < 0:
                    raise MotionFileError(path, f"bone length must be 0 or more, got {tokens[1]}", lineno)
                if current.length > MAX_BONE_LENGTH:     # 1e308: the importer's rest frames do not converge
                    raise MotionFileError(path, f"bone length must be at most {MAX_BONE_LENGTH:g}, got {tokens[1]}",
                                          lineno)
            elif head == "axis":
                if len(tokens) != 5:
                    raise MotionFileError(path, "axis needs three angles and an order", lineno)
                current.axis = np.array(_floats(path, lineno, tokens[1:4]))
                order = tokens[4].upper()
                if sorted(order) != ["X", "Y", "Z"]:
                    raise MotionFileError(path, f"bad axis order {tokens[4]!r}", lineno)
                current.axis_order = order
            elif head == "dof":
                dofs = tuple(t.lower() for t in tokens[1:])
                bad = [t for t in dofs if t not in DOF_NAMES]
                if bad:
                    raise MotionFileError(path, f"unknown dof {bad[0]!r}", lineno)
                current.dofs = dofs
            elif head == "limits" or (in_limits and line.startswith("(")):
                in_limits = True
                text = line[len("limits"):] if head == "limits" else line
                text = text.replace("(", " ").replace(")", " ")
                parts = [p for p in text.split()]
                if len(parts) != 2:
                    raise MotionFileError(path, f"bad limits {line!r}", lineno)
                lims = []
                for p in parts:
                    p = p.lower()
                    lims.append(float("inf") if p == "inf" else float("-inf") if p == "-inf" else
                                _floats(path, lineno, [p], 1)[0])
                current.limits.append(tuple(lims))
            elif head == "bodymass" or head == "cofmass":
                pass
            else:
                raise MotionFileError(path, f"unknown bone keyword {tokens[0]!r}", lineno)
        elif section == "hierarchy":
            if head in ("begin", "end"):
                continue
            parent = tokens[0]
            if parent not in bones:
                raise MotionFileError(path, f"hierarchy names unknown bone {parent!r}", lineno)
            for child in tokens[1:]:
                if child not in bones:
                    raise MotionFileError(path, f"hierarchy names unknown bone {child!r}", lineno)
                if child == "root" or bones[child].parent is not None:
                    raise MotionFileError(path, f"bone {child!r} has two parents in the :hierarchy", lineno)
                bones[child].parent = parent
                bones[parent].children.append(child)
    if not saw_bonedata:
        raise MotionFileError(path, "no :bonedata section (not an ASF file?)")
    norm = {}
    for b in bones.values():
        if b.name != "root":
            n = np.linalg.norm(b.direction)
            if n > 0:
                b.direction = b.direction / n
            if b.parent is None:
                norm.setdefault("orphans", []).append(b.name)
    if "orphans" in norm:
        raise MotionFileError(path, f"bone {norm['orphans'][0]!r} is not in the :hierarchy")
    for b in bones.values():  # every bone must reach the root (no loops)
        seen, name = set(), b.name
        while name is not None and name not in seen:
            seen.add(name)
            name = bones[name].parent
        if name is not None:
            raise MotionFileError(path, f"the :hierarchy has a loop through bone {name!r}")
    angle = str(units.get("angle", "deg")).lower()
    if angle not in ("deg", "rad"):
        raise MotionFileError(path, f"unknown angle unit {angle!r}")
    bones["root"].dofs = tuple(t.lower() for t in root["order"])
    bones["root"].axis_order = root["axis"]
    bones["root"].axis = root["orientation"]
    return Skeleton(name=name, units=units, angle_unit=angle, root_order=root["order"],
                    root_axis_order=root["axis"], root_position=root["position"],
                    root_orientation=root["orientation"], bones=bones, source=str(path))
