"""``results.csv``: the columns, the append-only store and :func:`read_results`."""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import io
import math
import os
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from covplan._errors import CovplanWarning, ScenarioError
from covplan.metrics import Metrics

__all__ = ["COLUMNS", "read_results"]

_METRIC_FIELDS = [f.name for f in dataclasses.fields(Metrics) if f.name != "battery"]
_INT_METRICS = {
    f.name for f in dataclasses.fields(Metrics) if f.type in (int, "int") and f.name != "battery"
}

#: The columns of ``results.csv`` and of :func:`run_batch`'s DataFrame, in order.
COLUMNS: tuple[str, ...] = (
    "run_id",
    "scenario",
    "map",
    "base",
    "base_row",
    "base_col",
    "battery",
    "method",
    "params",
    "reserve",
    "revisit_penalty",
    "unspent_penalty",
    "alpha",
    "uav",
    "battery_wh",
    "wind",
    "departure",
    *_METRIC_FIELDS,
    "targets",
    "run_time",
    "status",
    "error",
)
_INT_COLUMNS = {"base_row", "base_col", "targets", *_INT_METRICS}
_STR_COLUMNS = {
    "run_id", "scenario", "map", "base", "method", "params", "alpha", "status", "error",
    "uav", "wind", "departure",
}  # fmt: skip
_OPTIONAL_STR = {"error", "uav", "wind", "departure"}  # empty: None
_FLOAT_COLUMNS = set(COLUMNS) - _INT_COLUMNS - _STR_COLUMNS
_MAX_ERROR = 500


def _row_strings(row: Mapping[str, Any]) -> list[str]:
    """A row as the exact strings written to results.csv (floats round-trip)."""
    out = []
    for col in COLUMNS:
        v = row.get(col)
        if v is None:
            out.append("")
        elif isinstance(v, float):
            out.append(repr(v))
        else:
            s = str(v)
            if col == "error":
                s = " ".join(s.split())[:_MAX_ERROR]
            out.append(s)
    return out


def _csv_line(values: Sequence[str]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(values)
    return buf.getvalue()


def _typed(col: str, s: str) -> Any:
    """One results.csv field as its Python value (ValueError when malformed)."""
    if col in _STR_COLUMNS:
        return s if s or col not in _OPTIONAL_STR else None
    if col in _INT_COLUMNS:
        return int(s) if s else None
    return float(s) if s else math.nan


def _frame(rows: Sequence[Sequence[str]]) -> pd.DataFrame:
    """The typed DataFrame of rows given as results.csv strings."""
    data: dict[str, list[Any]] = {c: [] for c in COLUMNS}
    for r in rows:
        for col, s in zip(COLUMNS, r, strict=True):
            data[col].append(_typed(col, s))
    df = pd.DataFrame(data, columns=list(COLUMNS))
    for col in _INT_COLUMNS:
        df[col] = df[col].astype("Int64")
    for col in _FLOAT_COLUMNS:
        df[col] = df[col].astype(float)
    return df


def _read_bytes(path: Path) -> bytes:
    """The bytes of a results file, or a :class:`ScenarioError` saying why it cannot be read."""
    if path.is_dir():
        msg = f"{str(path)!r} is a folder, not a results file; move it away or choose another --out"
        raise ScenarioError(msg)
    try:
        return path.read_bytes()
    except OSError as exc:
        msg = f"cannot read the results file {str(path)!r} ({exc}); choose another --out"
        raise ScenarioError(msg) from exc


def _complete_text(path: Path, data: bytes) -> tuple[str, bool]:
    """The complete lines of a results file as text, and whether an incomplete last line is cut.

    A file that is not UTF-8 text, or whose only (incomplete) line is not the
    start of the header, is not a results file: :class:`ScenarioError`, before
    anything is changed.
    """
    keep = data.rfind(b"\n") + 1
    if keep == 0 and data and not _csv_line(COLUMNS).encode().startswith(data):
        msg = f"{path} is not a covplan results file; move it away or choose another --out"
        raise ScenarioError(msg)
    try:
        text = data[:keep].decode("utf-8")
    except UnicodeDecodeError:
        msg = f"{path} is not a text results file; move it away or choose another --out"
        raise ScenarioError(msg) from None
    return text, keep < len(data)


def _parse_results(path: Path, text: str) -> tuple[list[list[str]], int]:
    """Rows of a results file's text and the number of bad (malformed or duplicate) lines."""
    lines = [line for line in text.split("\n") if line]  # one run per line (names are one-line)
    if not lines:
        return [], 0
    header = next(csv.reader([lines[0]]))
    if header != list(COLUMNS):
        msg = (
            f"{path} is not a results file of this covplan version (its columns are "
            f"{', '.join(header[:6])}...); move it away or choose another --out"
        )
        raise ScenarioError(msg)
    rows, bad, seen = [], 0, set()
    for line in lines[1:]:
        try:
            rec = next(csv.reader([line]))
        except (csv.Error, StopIteration):
            bad += 1
            continue
        if len(rec) != len(COLUMNS) or rec[-2] not in ("ok", "error") or not rec[0]:
            bad += 1
            continue
        try:
            for col, field_ in zip(COLUMNS, rec, strict=True):
                _typed(col, field_)
        except ValueError:
            bad += 1
            continue
        if rec[0] in seen:
            bad += 1
            continue
        seen.add(rec[0])
        rows.append(rec)
    return rows, bad


def read_results(path: str | os.PathLike[str]) -> pd.DataFrame:
    """Read a ``results.csv`` (or the folder holding it) into a typed DataFrame.

    Incomplete or malformed lines (e.g. the last line of a killed batch) are
    skipped; the file is not modified.

    Parameters
    ----------
    path
        The file, or the ``--out`` folder of a batch.

    Returns
    -------
    pandas.DataFrame
        The columns :data:`COLUMNS`, one row per finished run.

    Raises
    ------
    ScenarioError
        The file does not exist or is not a covplan results file.

    Examples
    --------
    >>> import tempfile
    >>> from covplan.batch import load_scenarios, run_batch
    >>> with tempfile.TemporaryDirectory() as d:
    ...     _ = run_batch(load_scenarios("paper")[:2], out=d, progress=False)
    ...     df = read_results(d)
    >>> len(df), list(df.status)
    (2, ['ok', 'ok'])
    """
    p = Path(path)
    if p.is_dir():
        p = p / "results.csv"
    if not p.exists():
        msg = f"results file {str(p)!r} does not exist"
        raise ScenarioError(msg)
    text, _ = _complete_text(p, _read_bytes(p))
    rows, _ = _parse_results(p, text)
    return _frame(rows)


class _ResultStore:
    """``results.csv``: append-only, one line per run, flushed and fsync'd at once."""

    def __init__(self, out: str | os.PathLike[str]) -> None:
        self.dir = Path(out)
        try:
            self.dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            msg = f"cannot create the output folder {str(self.dir)!r}: {exc}"
            raise ScenarioError(msg) from exc
        self.path = self.dir / "results.csv"
        self._lock_fh = self._lock()
        try:
            self.rows = self._recover()
            self.fh = self._open()
            if self.fh.tell() == 0:
                self._write(_csv_line(COLUMNS))
        except BaseException:
            self._unlock()
            raise

    def _unwritable(self, exc: OSError) -> ScenarioError:
        msg = f"cannot write to the output folder {str(self.dir)!r} ({exc}); choose another --out"
        return ScenarioError(msg)

    def _open(self) -> Any:
        try:
            return open(self.path, "a", encoding="utf-8", newline="")
        except OSError as exc:
            raise self._unwritable(exc) from exc

    def _lock(self) -> Any:
        try:
            fh = open(self.dir / ".covplan-run.lock", "a")  # noqa: SIM115
        except OSError as exc:
            raise self._unwritable(exc) from exc
        try:
            import fcntl
        except ImportError:  # pragma: no cover - not POSIX
            return fh
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            fh.close()
            msg = (
                f"another covplan run is writing to {str(self.dir)!r}; wait for it to finish "
                "or choose another --out"
            )
            raise ScenarioError(msg) from None
        return fh

    def _unlock(self) -> None:
        with contextlib.suppress(OSError):
            self._lock_fh.close()

    def _recover(self) -> dict[str, list[str]]:
        """Existing rows; a truncated last line or malformed lines are dropped."""
        if not self.path.exists() and not self.path.is_symlink():
            return {}
        data = _read_bytes(self.path)
        # every check before anything is changed: a file that is not ours is left alone
        text, cut = _complete_text(self.path, data)
        rows, bad = _parse_results(self.path, text)
        if cut:
            try:
                with open(self.path, "r+b") as fh:
                    fh.truncate(len(text.encode("utf-8")))
                    fh.flush()
                    os.fsync(fh.fileno())
            except OSError as exc:
                raise self._unwritable(exc) from exc
            warnings.warn(
                f"{self.path}: dropped an incomplete last line (a batch was killed while "
                "writing it); that run will be run again",
                CovplanWarning,
                stacklevel=4,
            )
        if bad:
            self._rewrite(rows)
            warnings.warn(
                f"{self.path}: dropped {bad} malformed or duplicate line(s); those runs will "
                "be run again",
                CovplanWarning,
                stacklevel=4,
            )
        return {r[0]: r for r in rows}

    def _rewrite(self, rows: Sequence[Sequence[str]]) -> None:
        """Replace the file atomically (a temporary file, fsync, then rename)."""
        from covplan._files import atomic_path

        try:
            with atomic_path(self.path) as tmp, open(tmp, "w", encoding="utf-8", newline="") as fh:
                fh.write(_csv_line(COLUMNS))
                for r in rows:
                    fh.write(_csv_line(r))
                fh.flush()
                os.fsync(fh.fileno())
        except OSError as exc:
            raise self._unwritable(exc) from exc

    def drop(self, run_ids: set[str]) -> None:
        """Remove rows (e.g. errors to retry) by rewriting the file atomically."""
        if not run_ids:
            return
        self.fh.close()
        self.rows = {k: v for k, v in self.rows.items() if k not in run_ids}
        self._rewrite(list(self.rows.values()))
        self.fh = open(self.path, "a", encoding="utf-8", newline="")  # noqa: SIM115

    def _write(self, line: str) -> None:
        try:
            self.fh.write(line)
            self.fh.flush()
            os.fsync(self.fh.fileno())
        except OSError as exc:
            raise self._unwritable(exc) from exc

    def append(self, values: list[str]) -> None:
        self._write(_csv_line(values))
        self.rows[values[0]] = values

    def close(self) -> None:
        with contextlib.suppress(OSError):
            self.fh.close()
        self._unlock()
