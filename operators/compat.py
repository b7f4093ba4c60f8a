# SPDX-License-Identifier: GPL-3.0-or-later
"""Every difference between the supported Blender versions (4.2 LTS .. 5.0) lives here.

Blender 4.4 introduced slotted (layered) actions: F-curves live in a channelbag per
action slot, NLA strips and animation data name the slot they use. Blender 5.0 removed
the legacy ``Action.fcurves``. Blender 4.2/4.3 only have ``Action.fcurves``.
"""

import bpy

SLOTTED_ACTIONS = bpy.app.version >= (4, 4, 0)


def _channelbag(action, slot):
    from bpy_extras import anim_utils

    return anim_utils.action_get_channelbag_for_slot(action, slot)


def object_slot(obj):
    """The action slot the object's animation data uses (None before 4.4)."""
    adt = obj.animation_data
    if adt is None or not SLOTTED_ACTIONS:
        return None
    return getattr(adt, "action_slot", None)


def action_fcurves(action, slot=None):
    """The F-curves of ``action`` that animate ``slot`` (a list, maybe empty).

    ``slot`` None means: the first slot for objects (or the only slot).
    """
    if action is None:
        return []
    if SLOTTED_ACTIONS and hasattr(action, "slots"):
        if slot is None:
            slot = next((s for s in action.slots if getattr(s, "target_id_type", "OBJECT") == "OBJECT"), None)
            if slot is None and len(action.slots):
                slot = action.slots[0]
        bag = _channelbag(action, slot) if slot is not None else None
        return list(bag.fcurves) if bag is not None else []
    return list(action.fcurves)


def new_action_for(obj_name, name):
    """A new empty action and a container to create F-curves in.

    Returns ``(action, slot, fcurves)``: ``slot`` is None before 4.4 (then the action's
    ``id_root`` is OBJECT), ``fcurves`` has ``new(data_path, index, group)`` via :func:`new_fcurve`.
    """
    action = bpy.data.actions.new(name)
    if SLOTTED_ACTIONS and hasattr(action, "slots"):
        from bpy_extras import anim_utils

        slot = action.slots.new(id_type='OBJECT', name=obj_name)
        if hasattr(anim_utils, "action_ensure_channelbag_for_slot"):   # 5.0+
            bag = anim_utils.action_ensure_channelbag_for_slot(action, slot)
        else:                                                          # 4.4, 4.5
            layer = action.layers[0] if len(action.layers) else action.layers.new("Layer")
            strip = layer.strips[0] if len(layer.strips) else layer.strips.new(type='KEYFRAME')
            bag = strip.channelbag(slot, ensure=True)
        return action, slot, bag.fcurves
    # Legacy actions say what they animate in id_root, which Blender sets only when the action
    # is first assigned: an action never assigned (a clip) would stay unset, and 4.2's glTF
    # exporter (like the Action editor's filter) takes only OBJECT actions.
    action.id_root = 'OBJECT'
    return action, None, action.fcurves


def new_fcurve(fcurves, data_path, index, group):
    """Create an F-curve in an action's (or a channelbag's) F-curve collection.

    The group is ``group_name`` on 5.0, ``action_group`` on 4.2/4.3; the 4.4/4.5
    channelbag ``fcurves.new`` takes none, so there the curve stays ungrouped (groups only
    arrange the channel list).
    """
    params = fcurves.bl_rna.functions["new"].parameters.keys()
    for key in ("group_name", "action_group"):
        if key in params and group:
            return fcurves.new(data_path, index=index, **{key: group})
    return fcurves.new(data_path, index=index)


def set_strip_slot(strip, slot):
    """Point an NLA strip at the action slot (4.4+); a no-op before."""
    if slot is not None and hasattr(strip, "action_slot"):
        if strip.action_slot != slot:
            strip.action_slot = slot


def assign_action(obj, action, slot=None):
    """Assign ``action`` (and its ``slot`` on 4.4+) to the object's animation data."""
    adt = obj.animation_data or obj.animation_data_create()
    adt.action = action
    if slot is not None and hasattr(adt, "action_slot"):
        adt.action_slot = slot


def is_editable(id_data):
    """False for linked (library) data and non-editable overrides."""
    if id_data is None:
        return False
    if getattr(id_data, "library", None) is not None:
        return False
    return bool(getattr(id_data, "is_editable", True))
