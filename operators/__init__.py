# SPDX-License-Identifier: GPL-3.0-or-later
"""Operators: read the action, call the core, write markers / NLA / results."""

import bpy

from . import batch, clips, count, edit, import_acclaim, library_clip, segment, takes

classes = (*segment.classes, *takes.classes, *clips.classes, *edit.classes, *count.classes, *library_clip.classes)
_register, _unregister = bpy.utils.register_classes_factory(classes)
_cli_commands = []


def register():
    _register()
    import_acclaim.register()          # operator, file handler, File > Import menu entry
    library_clip.register_menu()       # the Asset Browser's context menu
    if hasattr(bpy.utils, "register_cli_command"):      # Blender 4.2+
        _cli_commands.append(bpy.utils.register_cli_command(batch.PROG, batch.cli_command))


def unregister():
    while _cli_commands:
        bpy.utils.unregister_cli_command(_cli_commands.pop())
    import_acclaim.unregister()
    library_clip.unregister_menu()
    _unregister()
