"""Atomic file writes: a temporary file in the target's directory, then :func:`os.replace`.

Every covplan writer goes through :func:`atomic_path` (for libraries that
write a file themselves, e.g. GDAL) or :func:`atomic_write` (for text or
bytes it makes), so a crash, a full disk or a bad value never leaves a
half-written file: the target is either the old file or the complete new one.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, Any

from covplan._errors import CovplanInputError

__all__ = ["atomic_path", "atomic_write", "check_output_path", "read_vector"]


def check_output_path(path: Any, what: str = "the output") -> Path:
    """``path`` as a :class:`~pathlib.Path` whose directory exists and that is not a directory.

    Parameters
    ----------
    path
        A ``str`` or :class:`os.PathLike` naming a file to write.
    what
        What is written, for the message.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    CovplanInputError
        ``path`` is not a path, names a directory, or its directory is missing.

    Examples
    --------
    >>> import tempfile
    >>> check_output_path(tempfile.gettempdir()).is_dir()
    Traceback (most recent call last):
    ...
    covplan._errors.CovplanInputError: cannot write the output to ... it is a directory; ...
    """
    if not isinstance(path, str | os.PathLike) or isinstance(path, bytes):
        msg = (
            f"cannot write {what}: {path!r} (a {type(path).__name__}) is not a file path; "
            "pass a str or pathlib.Path"
        )
        raise CovplanInputError(msg)
    p = Path(path)
    if p.is_dir():
        msg = f"cannot write {what} to {str(p)!r}: it is a directory; pass a file name inside it"
        raise CovplanInputError(msg)
    parent = p.parent
    if not parent.is_dir():
        msg = f"the directory {str(parent)!r} of {str(p)!r} does not exist; create it first"
        raise CovplanInputError(msg)
    return p


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], what: str = "the output") -> Iterator[Path]:
    """Yield a temporary path next to ``path``; move it into place on success.

    The temporary file lives in a fresh directory inside ``path``'s directory
    (same file system, so :func:`os.replace` is atomic) and has ``path``'s
    name (drivers that choose the format by extension see the right one). On
    any error the temporary directory is removed and ``path`` is left as it was.

    Parameters
    ----------
    path
        The file to write (checked by :func:`check_output_path`).
    what
        What is written, for error messages.

    Yields
    ------
    pathlib.Path
        Where to write.

    Raises
    ------
    CovplanInputError
        See :func:`check_output_path`; also when the directory is not writable.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> target = pathlib.Path(tempfile.mkdtemp()) / "a.txt"
    >>> with atomic_path(target) as tmp:
    ...     _ = tmp.write_text("done")
    >>> target.read_text()
    'done'
    """
    target = check_output_path(path, what)
    try:
        tmpdir = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent))
    except OSError as exc:
        msg = (
            f"cannot write {what} to {str(target)!r}: its directory is not writable "
            f"({exc.strerror}); choose another directory"
        )
        raise CovplanInputError(msg) from exc
    try:
        tmp = tmpdir / target.name
        yield tmp
        os.replace(tmp, target)
    finally:
        shutil.rmtree(tmpdir, ignore_errors=True)


def atomic_write(
    path: str | os.PathLike[str],
    data: str | bytes | Callable[[IO[Any]], Any],
    *,
    what: str = "the output",
) -> Path:
    """Write text, bytes, or what a callable writes to an open file, atomically.

    Text is written as UTF-8 with ``\\n`` line ends; the file is flushed and
    fsync'd before it replaces ``path``.

    Parameters
    ----------
    path
        The file to write.
    data
        ``str`` (text), ``bytes``, or a callable ``f(fh)`` given the open
        binary file.
    what
        What is written, for error messages.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    CovplanInputError
        See :func:`atomic_path`.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> out = atomic_write(pathlib.Path(tempfile.mkdtemp()) / "a.txt", "one\\ntwo\\n")
    >>> out.read_text().splitlines()
    ['one', 'two']
    """
    with atomic_path(path, what) as tmp, open(tmp, "wb") as fh:
        if isinstance(data, str):
            fh.write(data.encode("utf-8"))
        elif isinstance(data, bytes | bytearray):
            fh.write(data)
        else:
            data(fh)
        fh.flush()
        os.fsync(fh.fileno())
    return Path(path)


def read_vector(
    path: str | os.PathLike[str],
    label: str,
    *,
    error: type[CovplanInputError] = CovplanInputError,
) -> Any:
    """A vector file (shapefile, GeoPackage, GeoJSON) as a GeoDataFrame, or a covplan error.

    Parameters
    ----------
    path
        The file.
    label
        What the file is, for the message (e.g. ``"boundary file"``).
    error
        The error class raised when the file is missing or unreadable.

    Returns
    -------
    geopandas.GeoDataFrame
        The file's first layer.

    Raises
    ------
    CovplanInputError
        (or ``error``) The file does not exist, or geopandas cannot read it.

    Examples
    --------
    >>> read_vector("nowhere.gpkg", "zone file")
    Traceback (most recent call last):
    ...
    covplan._errors.CovplanInputError: zone file 'nowhere.gpkg' does not exist; pass the path ...
    """
    import geopandas as gpd

    where = Path(path)
    if not where.exists():
        msg = (
            f"{label} {str(where)!r} does not exist; pass the path of a shapefile, "
            "GeoPackage or GeoJSON"
        )
        raise error(msg)
    try:
        return gpd.read_file(where)
    except Exception as exc:
        msg = (
            f"{label} {str(where)!r} is not a vector file geopandas can read "
            f"({type(exc).__name__}: {exc}); pass a shapefile, GeoPackage or GeoJSON"
        )
        raise error(msg) from exc
