# SPDX-License-Identifier: GPL-3.0-or-later
"""Use Library Clip: a clip of the asset library onto the active armature.

Blender 4.2-4.5 gives an Action asset of another file no way onto a rig (dragging it onto the
rig does nothing; Assign Action works only for the current file's assets). This operator, in
the Asset Browser's context menu and the Behavior sidebar, links or appends the selected Action
asset (as the Asset Browser's import method says: Link, Append, Append (Reuse Data) or the
library's own setting), makes it the armature's action and sets the scene's preview range to the
clip's frames (its stored frame range: the take's frame numbers), so playback plays the clip.

The asset is the Asset Browser's active one (``context.asset``), or, given ``filepath`` and
``asset_name``, the action of that name in that .blend (the sidebar's form, and a script's).
One undo step. The rig's earlier action is kept (given a fake user when the rig was its only
user: saving would otherwise drop it). Refused with a message, nothing changed: no armature
active, no Action asset, an asset file that does not hold the action.
"""

import os

import bpy
from bpy.props import EnumProperty, StringProperty

from . import compat

__all__ = ["BSSEG_OT_use_library_clip", "classes", "register_menu", "unregister_menu"]

_METHODS = [('FOLLOW_PREFS', "Follow Browser", "The Asset Browser's import method (else the library's setting)"),
            ('LINK', "Link", "Link the clip: it stays in the asset file, read-only"),
            ('APPEND', "Append", "Append a copy of the clip into this file"),
            ('APPEND_REUSE', "Append (Reuse Data)", "Append it once: the clip appended before is used again")]


def _library_method(context, path):
    """The import method of the asset library that holds ``path`` (Preferences), else APPEND_REUSE."""
    real = os.path.realpath(path)
    for lib in context.preferences.filepaths.asset_libraries:
        root = os.path.realpath(bpy.path.abspath(lib.path)) if lib.path else ""
        if root and real.startswith(root.rstrip(os.sep) + os.sep):
            return getattr(lib, "import_method", 'APPEND_REUSE')
    return 'APPEND_REUSE'


def _browser_method(context):
    params = getattr(getattr(context, "space_data", None), "params", None)
    return getattr(params, "import_method", 'FOLLOW_PREFS') if params is not None else 'FOLLOW_PREFS'


def _existing(path, name, link):
    """The action this file already holds for ``name`` of ``path``: linked from it, or appended
    from it by this operator (for Append (Reuse Data))."""
    real = os.path.realpath(path)
    for action in bpy.data.actions:
        lib = action.library
        if link and lib is not None and action.name == name and \
                os.path.realpath(bpy.path.abspath(lib.filepath)) == real:
            return action
        if not link and lib is None and action.get("bsseg_library_clip") == f"{real}#{name}":
            return action
    return None


def _load(path, name, method):
    """The action ``name`` of ``path`` in this file (linked or appended); None when it has none."""
    link = method == 'LINK'
    if method in ('LINK', 'APPEND_REUSE'):
        found = _existing(path, name, link)
        if found is not None:
            return found
    before = set(bpy.data.actions)
    with bpy.data.libraries.load(path, link=link) as (src, dst):
        if name not in src.actions:
            return None
        dst.actions = [name]
    new = [a for a in bpy.data.actions if a not in before]
    action = new[0] if new else dst.actions[0]
    if not link and action.library is None:
        action["bsseg_library_clip"] = f"{os.path.realpath(path)}#{name}"
        action.use_fake_user = False
        if action.asset_data is not None:   # the copy is the rig's action, not one more asset of this file
            action.asset_clear()
    return action


def _slot(action):
    """The action's slot for an object (4.4+), or None."""
    for slot in getattr(action, "slots", ()):
        if getattr(slot, "target_id_type", 'OBJECT') == 'OBJECT':
            return slot
    return None


def _clip_names(self, _context, text):
    """The actions of the dialog's asset file whose names hold ``text`` (the Clip field's search)."""
    path = bpy.path.abspath(self.filepath)
    if not os.path.isfile(path):
        return []
    try:
        with bpy.data.libraries.load(path, assets_only=True) as (src, _dst):
            names = list(src.actions)
    except (OSError, RuntimeError):
        return []
    return [n for n in names if text.lower() in n.lower()]


class BSSEG_OT_use_library_clip(bpy.types.Operator):
    """Put the selected clip of the asset library on the active armature and set the preview range to it"""

    bl_idname = "bsseg.use_library_clip"
    bl_label = "Use Clip on Active Rig"
    bl_options = {'REGISTER', 'UNDO'}

    filepath: StringProperty(name="Asset File", subtype='FILE_PATH',
                             description="The asset library's .blend (empty: the Asset Browser's selected asset)")
    asset_name: StringProperty(name="Clip", description="The Action asset's name in the asset file",
                               search=_clip_names)
    import_method: EnumProperty(name="Import", items=_METHODS, default='FOLLOW_PREFS',
                                description="Link or append the clip")

    def invoke(self, context, _event):
        if not self.filepath and getattr(context, "asset", None) is None:
            return context.window_manager.invoke_props_dialog(self, width=420)
        return self.execute(context)

    def _asset(self, context):
        """``(path, name, local action)`` of the clip asked for, or a message."""
        if self.filepath:
            path = bpy.path.abspath(self.filepath)
            if not os.path.isfile(path):
                return f"No asset file {path}"
            if not self.asset_name:
                return "Give the clip's name (the Action asset's name)"
            return path, self.asset_name, None
        asset = getattr(context, "asset", None)
        if asset is None:
            return "No asset selected: select a clip in the Asset Browser (or give the asset file and clip)"
        if asset.id_type != 'ACTION':
            return f"'{asset.name}' is not an Action asset (it is {asset.id_type.title()})"
        local = getattr(asset, "local_id", None)
        if local is not None:
            return None, asset.name, local
        path = getattr(asset, "full_library_path", "")
        if not path or not os.path.isfile(path):
            return f"The file of asset '{asset.name}' is not found ({path or 'no path'})"
        return path, asset.name, None

    def execute(self, context):
        obj = context.view_layer.objects.active
        if obj is None or obj.type != 'ARMATURE':
            self.report({'ERROR'}, "Select an armature (the rig to put the clip on) and make it active")
            return {'CANCELLED'}
        got = self._asset(context)
        if isinstance(got, str):
            self.report({'ERROR'}, got)
            return {'CANCELLED'}
        path, name, action = got
        if action is None:
            method = self.import_method
            if method == 'FOLLOW_PREFS':
                method = _browser_method(context)
            if method == 'FOLLOW_PREFS':
                method = _library_method(context, path)
            try:
                action = _load(path, name, method)
            except (OSError, RuntimeError) as exc:
                self.report({'ERROR'}, f"Cannot read {path}: {' '.join(str(exc).split())}")
                return {'CANCELLED'}
            if action is None:
                self.report({'ERROR'}, f"{os.path.basename(path)} holds no action '{name}'")
                return {'CANCELLED'}
        before = obj.animation_data.action if obj.animation_data else None
        kept = ""
        if before is not None and before != action and before.users <= 1 and not before.use_fake_user \
                and before.library is None:
            before.use_fake_user = True     # the rig's action would have no user left: saving would drop it
            kept = f"; '{before.name}' kept (fake user)"
        compat.assign_action(obj, action, _slot(action))
        start, end = (int(round(v)) for v in action.frame_range)
        scene = context.scene
        scene.use_preview_range = True
        scene.frame_preview_start, scene.frame_preview_end = start, max(end, start + 1)
        scene.frame_current = start
        bones = {b.name for b in obj.pose.bones}
        used = {fc.data_path.split('"')[1] for fc in compat.action_fcurves(action, _slot(action))
                if fc.data_path.startswith('pose.bones["')}
        how = "linked" if action.library is not None else "appended"
        if used and not used & bones:
            self.report({'WARNING'}, f"'{action.name}' {how} on {obj.name}, but it animates none of its bones "
                                     f"(a rig of the take's skeleton plays it){kept}")
        else:
            self.report({'INFO'}, f"'{action.name}' {how} on {obj.name}: frames {start}-{end} (preview range){kept}")
        return {'FINISHED'}


def _menu(self, context):
    asset = getattr(context, "asset", None)
    if asset is not None and getattr(asset, "id_type", None) == 'ACTION':
        self.layout.separator()
        self.layout.operator(BSSEG_OT_use_library_clip.bl_idname, icon='ARMATURE_DATA')


def register_menu():
    menu = getattr(bpy.types, "ASSETBROWSER_MT_context_menu", None)
    if menu is not None:
        menu.append(_menu)


def unregister_menu():
    menu = getattr(bpy.types, "ASSETBROWSER_MT_context_menu", None)
    if menu is not None:
        menu.remove(_menu)


classes = (BSSEG_OT_use_library_clip,)
