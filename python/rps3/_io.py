"""Output files written atomically: to a temporary name beside the target,
renamed onto it only once complete — a failure or a refusal never leaves a
half-written file or clobbers an existing one."""

from __future__ import annotations

import contextlib
import os
from typing import Any, Iterator

from ._rps3 import ArgumentError

#: Figure formats the plots write (by file extension).
FIGURE_FORMATS = ("png", "pdf", "svg", "jpg", "jpeg")


def output_path(path: Any, what: str) -> str:
    """``path`` as a str naming a file that may be (over)written: not a
    directory, nor a device or other special file, in a directory that exists.
    ArgumentError otherwise (naming ``what`` and the path)."""
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"{what} must be a path, got {type(path).__name__}")
    p = os.fspath(path)
    if isinstance(p, bytes):
        p = os.fsdecode(p)
    if not p or os.path.isdir(p):
        raise ArgumentError(f"{what}: {p!r} is a directory, not a file")
    if os.path.exists(p) and not os.path.isfile(p):
        raise ArgumentError(f"{what}: {p!r} exists and is not a regular file")
    parent = os.path.dirname(os.path.abspath(p))
    if not os.path.isdir(parent):
        raise ArgumentError(f"{what}: the directory {parent!r} does not exist")
    return p


def figure_path(path: Any) -> str:
    """An :func:`output_path` whose extension is a figure format."""
    p = output_path(path, "figure path")
    ext = os.path.splitext(p)[1].lower().lstrip(".")
    if ext not in FIGURE_FORMATS:
        raise ArgumentError(f"figure path {p!r} must end in one of .{', .'.join(FIGURE_FORMATS)}")
    return p


@contextlib.contextmanager
def atomic(path: str) -> Iterator[str]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` when
    the block ends normally, remove it when the block raises. OSError from
    the rename names the path."""
    d, name = os.path.split(os.path.abspath(path))
    temp = os.path.join(d, f".{name}.{os.getpid()}.tmp")
    try:
        yield temp
        os.replace(temp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.remove(temp)
        raise


def write_text(path: str, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    with atomic(path) as temp:
        with open(temp, "w", encoding="utf-8") as f:
            f.write(text)
