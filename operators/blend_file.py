# SPDX-License-Identifier: GPL-3.0-or-later
"""Saving a .blend so that a full disk never leaves a broken one in place.

Blender's own save reports "Saved" when the disk filled up half way (its writer does not
check every write): the file it leaves will not open ("Missing DNA block"). :func:`save_blend`
saves a copy under a temporary name beside the target, reads that copy back with Blender's
own reader, and only then renames it over the target; a copy that does not read back is
removed and the target is left as it was.
"""

import os
import stat

from ..bs_segment.output_files import OutputFileError

__all__ = ["save_blend"]


def _mode(path):
    try:
        return stat.S_IMODE(os.stat(path).st_mode)
    except FileNotFoundError:
        mask = os.umask(0)
        os.umask(mask)
        return 0o666 & ~mask


def _reads_back(bpy, path):
    """None when Blender reads ``path`` as a .blend file, else why not."""
    try:
        with bpy.data.libraries.load(path) as (_src, _dst):
            pass
    except (OSError, ValueError, RuntimeError) as exc:
        why = " ".join(str(exc).split()).removeprefix("Error: ")
        return why.replace(f"Failed to read blend file '{path}': ", "")
    return None


def save_blend(bpy, path, *, label=".blend", backup=False):
    """Save the open file as ``path`` (a copy: the open file keeps its name) through a temporary
    file in the same folder that is read back before the rename. ``backup``: keep the file
    replaced as ``path + "1"`` (Blender's ``.blend1``). Raises :class:`OutputFileError` naming
    ``path``; on any failure ``path`` is unchanged and no temporary file is left."""
    path = os.path.abspath(path)
    target = os.path.realpath(path)
    folder = os.path.dirname(target)
    tmp = os.path.join(folder, f".bs_segment-{os.getpid()}-{os.path.basename(target)}")
    try:
        try:
            bpy.ops.wm.save_as_mainfile(filepath=tmp, copy=True, check_existing=False)
        except RuntimeError as exc:
            why = " ".join(str(exc).split()).removeprefix("Error: ")
            raise OutputFileError(f"{label} {path}: cannot be saved ({why})") from None
        why = None if os.path.isfile(tmp) else "no file was written"
        why = why or _reads_back(bpy, tmp)
        if why is not None:
            raise OutputFileError(f"{label} {path}: the saved file does not read back ({why}; is the disk "
                                  "full?): it was not replaced")
        try:
            os.chmod(tmp, _mode(target))
            if backup and os.path.isfile(target):
                try:
                    os.link(target, tmp + "1")
                except OSError:
                    pass                        # no hard links here: no backup, the save goes on
                else:
                    os.replace(tmp + "1", target + "1")
            os.replace(tmp, target)
        except OSError as exc:
            raise OutputFileError(f"{label} {path}: cannot be replaced ({exc.strerror or exc})") from None
    finally:
        for leftover in (tmp, tmp + "1"):
            if os.path.lexists(leftover):
                os.unlink(leftover)
