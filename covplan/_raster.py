"""Zonal statistics of a raster over the cells of a grid (for ``importance_from_raster``).

The rule: a raster pixel belongs to the cell whose square holds the pixel's
centre, the centre taken into the grid's CRS. Pixels are never resampled or
warped: each pixel centre is transformed once (pyproj, vectorised) and binned
into the grid's raster of cells with :func:`numpy.bincount`, so the mean of a
cell is exactly the mean of the valid pixels whose centres lie in its square.
A cell that holds no pixel centre (a cell smaller than a pixel) takes the
value of the pixel under its own centre. The raster is read in blocks of
rows, only over the window that covers the grid.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyproj

from covplan._errors import CovplanInputError

__all__ = ["RasterSource", "open_raster", "zonal_values"]

STATS = ("mean", "max", "centre")
#: Pixels read and transformed at a time (rows of the window x its width).
BLOCK_PIXELS = 4_000_000


@dataclass
class RasterSource:
    """One band of a raster: its affine transform, CRS, shape and a block reader."""

    transform: Any  # affine.Affine or a 6-tuple (a, b, c, d, e, f)
    crs: pyproj.CRS | None
    height: int
    width: int
    read: Any  # read(row0, row1, col0, col1) -> 2-D masked array (mask: no data)
    close: Any = None


def open_raster(raster: Any, band: int, what: str) -> RasterSource:
    """A :class:`RasterSource` from a GeoTIFF path, an open rasterio dataset or a tuple.

    The tuple is ``(array, transform, crs)``: a 2-D array (or 3-D, bands
    first), its affine transform and CRS; masked, NaN or infinite values are
    no data.
    """
    if isinstance(band, bool) or not isinstance(band, int) or band < 1:
        msg = f"{what}: band={band!r} must be a whole number >= 1 (bands are numbered from 1)"
        raise CovplanInputError(msg)
    if isinstance(raster, str | os.PathLike):
        import rasterio

        path = Path(raster)
        if not path.exists():
            msg = f"{what}: raster file {str(path)!r} does not exist; pass a GeoTIFF path"
            raise CovplanInputError(msg)
        try:
            ds = rasterio.open(path)
        except rasterio.errors.RasterioIOError as exc:
            msg = f"{what}: {str(path)!r} is not a raster rasterio can read ({exc})"
            raise CovplanInputError(msg) from exc
        src = _from_dataset(ds, band, what)
        src.close = ds.close
        return src
    if hasattr(raster, "read") and hasattr(raster, "transform") and hasattr(raster, "count"):
        return _from_dataset(raster, band, what)
    if isinstance(raster, tuple) and len(raster) == 3:
        return _from_array(*raster, band=band, what=what)
    msg = (
        f"{what}: raster of type {type(raster).__name__} is not supported; pass a GeoTIFF "
        "path, an open rasterio dataset or a tuple (array, affine transform, crs)"
    )
    raise CovplanInputError(msg)


def _from_dataset(ds: Any, band: int, what: str) -> RasterSource:
    from rasterio.windows import Window

    if band > ds.count:
        msg = f"{what}: band={band} but the raster has {ds.count} band(s)"
        raise CovplanInputError(msg)

    def read(r0: int, r1: int, c0: int, c1: int) -> np.ma.MaskedArray:
        data = ds.read(band, window=Window(c0, r0, c1 - c0, r1 - r0), masked=True)
        return _invalid_masked(data)

    crs = pyproj.CRS.from_user_input(ds.crs.to_wkt()) if ds.crs else None
    return RasterSource(ds.transform, crs, int(ds.height), int(ds.width), read)


def _from_array(array: Any, transform: Any, crs: Any, *, band: int, what: str) -> RasterSource:
    arr = np.ma.asarray(array)
    if arr.ndim == 3:
        if band > arr.shape[0]:
            msg = f"{what}: band={band} but the array has {arr.shape[0]} band(s) (bands first)"
            raise CovplanInputError(msg)
        arr = arr[band - 1]
    if arr.ndim != 2 or not np.issubdtype(arr.dtype, np.number):
        msg = (
            f"{what}: the raster array must be a 2-D (or bands-first 3-D) numeric array, "
            f"got shape {arr.shape} of {arr.dtype}"
        )
        raise CovplanInputError(msg)
    try:
        coeffs = tuple(float(v) for v in tuple(transform)[:6])
    except (TypeError, ValueError):
        coeffs = ()
    if len(coeffs) != 6 or coeffs[0] * coeffs[4] - coeffs[1] * coeffs[3] == 0:
        msg = (
            f"{what}: transform={transform!r} is not an invertible affine transform; pass "
            "affine.Affine(a, b, c, d, e, f) (rasterio's dataset.transform)"
        )
        raise CovplanInputError(msg)
    src_crs = pyproj.CRS.from_user_input(crs) if crs is not None else None

    def read(r0: int, r1: int, c0: int, c1: int) -> np.ma.MaskedArray:
        return _invalid_masked(arr[r0:r1, c0:c1])

    return RasterSource(coeffs, src_crs, int(arr.shape[0]), int(arr.shape[1]), read)


def _invalid_masked(data: Any) -> np.ma.MaskedArray:
    values = np.ma.getdata(data).astype(float)
    mask = np.ma.getmaskarray(data) | ~np.isfinite(values)
    return np.ma.MaskedArray(values, mask=mask)


def _window(src: RasterSource, to_raster: Any, bounds: tuple) -> tuple[int, int, int, int]:
    """Rows and columns ``r0, r1, c0, c1`` of the pixels that can fall in the grid."""
    x0, y0, x1, y1 = bounds
    t = np.linspace(0.0, 1.0, 51)
    ex = np.concatenate([x0 + (x1 - x0) * t, np.full(51, x1), x1 - (x1 - x0) * t, np.full(51, x0)])
    ey = np.concatenate([np.full(51, y0), y0 + (y1 - y0) * t, np.full(51, y1), y1 - (y1 - y0) * t])
    rx, ry = to_raster(ex, ey)
    a, b, c, d, e, f = _coeffs(src.transform)
    det = a * e - b * d
    dx, dy = rx - c, ry - f
    cols = (e * dx - b * dy) / det
    rows = (-d * dx + a * dy) / det
    ok = np.isfinite(cols) & np.isfinite(rows)
    if not ok.any():
        return 0, 0, 0, 0
    pad = 2
    r0 = max(0, math.floor(rows[ok].min()) - pad)
    r1 = min(src.height, math.ceil(rows[ok].max()) + pad)
    c0 = max(0, math.floor(cols[ok].min()) - pad)
    c1 = min(src.width, math.ceil(cols[ok].max()) + pad)
    return r0, max(r0, r1), c0, max(c0, c1)


def _coeffs(transform: Any) -> tuple[float, float, float, float, float, float]:
    a, b, c, d, e, f = (float(v) for v in tuple(transform)[:6])
    return a, b, c, d, e, f


def _blocks(r0: int, r1: int, c0: int, c1: int) -> Iterator[tuple[int, int]]:
    step = max(1, BLOCK_PIXELS // max(1, c1 - c0))
    for r in range(r0, r1, step):
        yield r, min(r1, r + step)


def zonal_values(
    src: RasterSource,
    xs: np.ndarray,
    ys: np.ndarray,
    *,
    cell_size: float,
    crs: Any,
    stat: str,
) -> tuple[np.ndarray, np.ndarray]:
    """The ``stat`` of the raster in each cell square, and which cells have data.

    ``xs``, ``ys`` are the cell centres in ``crs`` (the grid's), ``cell_size``
    the side of a cell. Returns ``(values, has_data)`` aligned with ``xs``.
    """
    half = cell_size / 2.0
    n = len(xs)
    if src.crs is not None and crs is not None and not src.crs.equals(crs):
        fwd = pyproj.Transformer.from_crs(crs, src.crs, always_xy=True)
        back = pyproj.Transformer.from_crs(src.crs, crs, always_xy=True)

        def to_raster(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            return fwd.transform(x, y)

        def to_grid(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            return back.transform(x, y)
    else:

        def to_raster(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            return x, y

        to_grid = to_raster
    # the cells as a dense index over their bounding raster (xs, ys are cell centres)
    gx0, gy1 = float(xs.min()) - half, float(ys.max()) + half
    gcols = round((float(xs.max()) + half - gx0) / cell_size)
    grows = round((gy1 - (float(ys.min()) - half)) / cell_size)
    ci = np.floor((xs - gx0) / cell_size).astype(np.int64)
    ri = np.floor((gy1 - ys) / cell_size).astype(np.int64)
    dense = np.full(grows * gcols, -1, dtype=np.int64)
    dense[ri * gcols + ci] = np.arange(n)

    total = np.zeros(n)
    count = np.zeros(n)
    top = np.full(n, -np.inf)
    centre = np.full(n, np.nan)
    a, b, c, d, e, f = _coeffs(src.transform)
    det = a * e - b * d
    cx, cy = to_raster(xs, ys)
    ccol = np.floor((e * (cx - c) - b * (cy - f)) / det)
    crow = np.floor((-d * (cx - c) + a * (cy - f)) / det)
    r0, r1, c0, c1 = _window(
        src, to_raster, (gx0, gy1 - grows * cell_size, gx0 + gcols * cell_size, gy1)
    )
    for b0, b1 in _blocks(r0, r1, c0, c1):
        block = src.read(b0, b1, c0, c1)
        # the cells whose centre lies on a pixel of this block
        inb = (crow >= b0) & (crow < b1) & (ccol >= c0) & (ccol < c1)
        if inb.any():
            k = np.flatnonzero(inb)
            v = block[crow[k].astype(np.int64) - b0, ccol[k].astype(np.int64) - c0]
            good = ~np.ma.getmaskarray(v)
            centre[k[good]] = np.ma.getdata(v)[good]
        if stat == "centre":
            continue
        valid = ~np.ma.getmaskarray(block)
        if not valid.any():
            continue
        pr, pc = np.nonzero(valid)
        vals = np.ma.getdata(block)[pr, pc]
        fr = pr + (b0 + 0.5)  # pixel centres, in (fractional) rows and columns
        fc = pc + (c0 + 0.5)
        px, py = to_grid(a * fc + b * fr + c, d * fc + e * fr + f)
        col = np.floor((px - gx0) / cell_size)
        row = np.floor((gy1 - py) / cell_size)
        ok = (col >= 0) & (col < gcols) & (row >= 0) & (row < grows)
        cell = dense[row[ok].astype(np.int64) * gcols + col[ok].astype(np.int64)]
        keep = cell >= 0
        cell, vals = cell[keep], vals[ok][keep]
        if stat == "mean":
            total += np.bincount(cell, weights=vals, minlength=n)
            count += np.bincount(cell, minlength=n)
        else:
            np.maximum.at(top, cell, vals)
            count += np.bincount(cell, minlength=n)
    if stat == "centre":
        out = centre
    elif stat == "mean":
        out = np.where(count > 0, total / np.maximum(count, 1), centre)
    else:
        out = np.where(count > 0, top, centre)
    return out, np.isfinite(out)
