"""Checks on photo names delivered by a source, before anything is written (issue 8)."""

from __future__ import annotations

import fnmatch

__all__ = ["name_problem"]


def name_problem(name: str, pattern: str) -> str | None:
    """Why a delivered photo name cannot be used, or None when it is safe.

    A name must be a plain file name: no ``/`` or ``\\``, not ``.``/``..``, no control
    character (newline, NUL…), not hidden (``.`` first: our own temporary names), and it must
    match the source's ``pattern`` (a glob, compared without regard to case: cameras write
    ``.JPG`` as often as ``.jpg``). The checks make it impossible to write outside the site.
    """
    if not isinstance(name, str) or not name:
        return "empty name"
    if any(ord(c) < 32 or ord(c) == 127 for c in name):
        return "control character in the name"
    if "/" in name or "\\" in name:
        return "path separator in the name"
    if name in (".", "..") or ".." in name:
        return "'..' in the name"
    if name.startswith("."):
        return "hidden or temporary name"
    if len(name.encode("utf-8", "surrogatepass")) > 255:
        return "name longer than 255 bytes"
    if not fnmatch.fnmatchcase(name.lower(), pattern.lower()):
        return f"does not match the source pattern {pattern!r}"
    return None
