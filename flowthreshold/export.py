"""Atomic CSV writing: a temporary file in the target folder, then a rename."""

from __future__ import annotations

import csv
import io
import os
import sys
import tempfile
from collections.abc import Iterable, Sequence
from pathlib import Path

from .errors import InputError


def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)
    return str(v)


def ordinary_mode(path: str) -> None:
    """mkstemp makes files 0600; give the output the usual 0666 & ~umask."""
    mask = os.umask(0)
    os.umask(mask)
    os.chmod(path, 0o666 & ~mask)


def check_writable(path: str | os.PathLike) -> None:
    """Raise InputError before any work when ``path`` cannot be written."""
    if str(path) == "-":
        return
    p = Path(path)
    parent = p.parent if str(p.parent) else Path(".")
    if p.is_dir():
        raise InputError(f"csv path {str(p)!r} is a directory; allowed: a file path or '-'")
    if not parent.is_dir():
        raise InputError(f"csv path {str(p)!r}: folder {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK):
        raise InputError(f"csv path {str(p)!r}: folder {str(parent)!r} is not writable")


def write_csv(path: str | os.PathLike, header: Sequence[str], rows: Iterable[Sequence]) -> None:
    """Write a plain CSV (comma, header row, repr floats); ``-`` means stdout.

    The file appears complete or not at all: rows go to a temporary file in the
    same folder, which is renamed over ``path`` only after it was closed.
    """
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for row in rows:
        w.writerow([_fmt(v) for v in row])
    text = buf.getvalue()
    if str(path) == "-":
        sys.stdout.write(text)
        sys.stdout.flush()
        return
    check_writable(path)
    p = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent if str(p.parent) else ".")
    try:
        with os.fdopen(fd, "w", newline="") as fh:
            fh.write(text)
        ordinary_mode(tmp)
        os.replace(tmp, p)
    except OSError as exc:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise InputError(f"csv path {str(p)!r} could not be written: {exc.strerror}") from None
