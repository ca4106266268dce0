"""Output files, written atomically, claimed before any work.

:class:`Output` creates its temporary file in the target folder when it is
opened (so a path that cannot be written is refused before the computation,
as bad input), and renames it over the target only when the content is
complete.  If anything goes wrong before that -- an error, Ctrl-C -- the
temporary file is removed and the target is untouched.  A failure while
writing (a full disk) is an OutputError (exit 1): not the user's input.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import sys
import tempfile
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from .errors import FlowThresholdError, InputError


class OutputError(FlowThresholdError):
    """An output file could not be written (exit 1)."""

    exit_code = 1


def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "" if math.isnan(v) else repr(v)
    if hasattr(v, "item"):  # numpy scalar
        return _fmt(v.item())
    return str(v)


def csv_text(header: Sequence[str], rows: Iterable[Sequence]) -> str:
    """A plain CSV: comma, one header row, repr floats, empty cells for None."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for row in rows:
        w.writerow([_fmt(v) for v in row])
    return buf.getvalue()


def _clean(obj: Any) -> Any:
    """JSON-safe: numpy scalars to Python, NaN and inf to None."""
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if hasattr(obj, "item") and not isinstance(obj, (str, bytes)):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def json_text(obj: Any) -> str:
    return json.dumps(_clean(obj), allow_nan=False) + "\n"


def ordinary_mode(path: str) -> None:
    """mkstemp makes files 0600; give an output the usual 0666 & ~umask."""
    mask = os.umask(0)
    os.umask(mask)
    os.chmod(path, 0o666 & ~mask)


class Output:
    """One output path (``-`` means stdout).  Use as a context manager; ``suffixes``
    restricts the file type (pictures)."""

    def __init__(self, path: str | os.PathLike | None, what: str = "output", suffixes: Sequence[str] = ()):
        self.path = None if path is None else str(path)
        self.what = what
        self.suffixes = tuple(suffixes)
        self.tmp: str | None = None
        self.done = False

    @property
    def stdout(self) -> bool:
        return self.path == "-"

    def __enter__(self) -> Output:
        self.claim()
        return self

    def claim(self) -> None:
        """Check the path and create the temporary file now (InputError if not possible)."""
        if self.path is None or self.stdout or self.tmp is not None:
            return
        p = Path(self.path)
        if self.suffixes and p.suffix.lower() not in self.suffixes:
            raise InputError(f"{self.what} path {self.path!r} has suffix {p.suffix!r}; allowed: {', '.join(self.suffixes)}")
        if p.is_dir():
            raise InputError(f"{self.what} path {self.path!r} is a directory; allowed: a file path")
        parent = p.parent if str(p.parent) else Path(".")
        if not parent.is_dir():
            raise InputError(f"{self.what} path {self.path!r}: folder {str(parent)!r} does not exist")
        try:
            fd, self.tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=p.suffix or ".tmp", dir=parent)
            os.close(fd)
        except OSError as exc:
            raise InputError(f"{self.what} path {self.path!r} cannot be written ({exc.strerror or exc}); allowed: "
                             "a file in a writable folder, or '-' for stdout") from None

    def write_text(self, text: str) -> None:
        if self.path is None:
            return
        if self.stdout:
            sys.stdout.write(text)
            sys.stdout.flush()
            self.done = True
            return
        self.claim()
        try:
            with open(self.tmp, "w", newline="") as fh:  # type: ignore[arg-type]
                fh.write(text)
            self.commit()
        except OSError as exc:
            self.discard()
            raise OutputError(f"could not write {self.what} {self.path!r}: {exc.strerror or exc}") from None

    def save_figure(self, fig) -> None:
        """Save a matplotlib figure (format from the suffix)."""
        self.claim()
        try:
            fig.savefig(self.tmp, dpi=150, format=Path(self.path).suffix.lstrip(".").lower())  # type: ignore[arg-type]
            self.commit()
        except OSError as exc:
            self.discard()
            raise OutputError(f"could not write {self.what} {self.path!r}: {exc.strerror or exc}") from None

    def commit(self) -> None:
        ordinary_mode(self.tmp)  # type: ignore[arg-type]
        os.replace(self.tmp, self.path)  # type: ignore[arg-type]
        self.tmp = None
        self.done = True

    def discard(self) -> None:
        if self.tmp is not None:
            try:
                os.unlink(self.tmp)
            except OSError:
                pass
            self.tmp = None

    def __exit__(self, *exc) -> None:
        self.discard()


def write_csv(path, header: Sequence[str], rows: Iterable[Sequence]) -> None:
    """Write a CSV atomically (``-`` for stdout)."""
    with Output(path, "csv") as out:
        out.write_text(csv_text(header, rows))


def write_json(path, obj: Any) -> None:
    with Output(path, "json") as out:
        out.write_text(json_text(obj))
