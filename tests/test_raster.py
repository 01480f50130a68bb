"""importance_from_raster: zonal statistics checked against independent computations."""

from __future__ import annotations

import numpy as np
import pyproj
import pytest
import rasterio
import rasterio.features
import shapely
from affine import Affine
from shapely.geometry import box

from covplan import CovplanInputError, ImportanceError
from covplan.grid import grid_arrays, grid_from_boundary, grid_from_dims
from covplan.importance import importance_from_raster, set_importance

UTM5 = "EPSG:32605"
NODATA = -9999.0


@pytest.fixture(scope="module")
def grid():
    # 24 x 18 km near Hilo at 1 km cells, UTM zone 5N
    area = box(270_000, 2_170_000, 294_000, 2_188_000)
    return grid_from_boundary(area, 1_000, crs=UTM5, importance=0.0)


@pytest.fixture(scope="module")
def tif(tmp_path_factory):
    """A lon/lat GeoTIFF (0.0021 x 0.0017 degree pixels) over the grid, with nodata."""
    rng = np.random.default_rng(7)
    rows, cols = 130, 150
    data = rng.uniform(0, 100, size=(rows, cols))
    data[10:40, 20:60] = NODATA  # a hole of no data
    data[:, 140:] = NODATA
    transform = Affine(0.0021, 0.0, -155.20, 0.0, -0.0017, 19.82)
    path = tmp_path_factory.mktemp("raster") / "hazard.tif"
    with rasterio.open(path, "w", driver="GTiff", height=rows, width=cols, count=1,
                       dtype="float64", crs="EPSG:4326", transform=transform,
                       nodata=NODATA) as dst:  # fmt: skip
        dst.write(data, 1)
    return path, data, transform


def pixel_centres_utm(data, transform):
    rows, cols = data.shape
    cc, rr = np.meshgrid(np.arange(cols) + 0.5, np.arange(rows) + 0.5)
    lon = transform.a * cc.ravel() + transform.b * rr.ravel() + transform.c
    lat = transform.d * cc.ravel() + transform.e * rr.ravel() + transform.f
    tr = pyproj.Transformer.from_crs("EPSG:4326", UTM5, always_xy=True)
    x, y = tr.transform(lon, lat)
    return x, y, data.ravel()


def brute_zonal(G, data, transform, stat):
    """Per cell, the stat of the valid pixels whose centre (in UTM) lies in its square."""
    px, py, vals = pixel_centres_utm(data, transform)
    valid = vals != NODATA
    half = G.graph["cell_size"] / 2
    to_ll = pyproj.Transformer.from_crs(UTM5, "EPSG:4326", always_xy=True)
    out = {}
    for n in G:
        x, y = G.nodes[n]["x"], G.nodes[n]["y"]
        inside = (px >= x - half) & (px < x + half) & (py > y - half) & (py <= y + half) & valid
        if inside.any():
            out[n] = vals[inside].mean() if stat == "mean" else vals[inside].max()
            continue
        lon, lat = to_ll.transform(x, y)  # no pixel centre inside: the centre's pixel
        r = int(np.floor((lat - transform.f) / transform.e))
        c = int(np.floor((lon - transform.c) / transform.a))
        if 0 <= r < data.shape[0] and 0 <= c < data.shape[1] and data[r, c] != NODATA:
            out[n] = data[r, c]
    return out


@pytest.mark.parametrize("stat", ["mean", "max"])
def test_zonal_stat_equals_brute_force_in_another_crs(grid, tif, stat):
    path, data, transform = tif
    G = grid.copy()
    want = brute_zonal(G, data, transform, stat)
    importance_from_raster(G, path, stat=stat, how="replace")
    assert 0 < len(want) < G.number_of_nodes()  # some cells lie in the hole of no data
    for n in G:
        got = G.nodes[n]["importance"]
        assert got == pytest.approx(want.get(n, 0.0), rel=1e-12, abs=1e-12), n


def test_mean_equals_rasterio_features_mask_of_the_reprojected_squares(grid, tif):
    path, data, transform = tif
    G = importance_from_raster(grid.copy(), path, how="replace")
    to_ll = pyproj.Transformer.from_crs(UTM5, "EPSG:4326", always_xy=True)
    half = G.graph["cell_size"] / 2
    checked = 0
    for n in G:
        x, y = G.nodes[n]["x"], G.nodes[n]["y"]
        sq = shapely.segmentize(box(x - half, y - half, x + half, y + half), 50.0)
        sq = shapely.transform(sq, lambda c: np.column_stack(to_ll.transform(c[:, 0], c[:, 1])))
        inside = rasterio.features.geometry_mask(
            [sq], out_shape=data.shape, transform=transform, invert=True
        )
        vals = data[inside & (data != NODATA)]
        if vals.size:
            assert G.nodes[n]["importance"] == pytest.approx(vals.mean(), rel=1e-12), n
            checked += 1
    assert checked > 0.5 * G.number_of_nodes()


def test_centre_stat_reads_the_pixel_under_the_cell_centre(grid, tif):
    path, data, _ = tif
    G = importance_from_raster(grid.copy(), path, stat="centre", how="replace")
    with rasterio.open(path) as ds:
        to_ll = pyproj.Transformer.from_crs(UTM5, "EPSG:4326", always_xy=True)
        for n in G:
            lon, lat = to_ll.transform(G.nodes[n]["x"], G.nodes[n]["y"])
            r, c = ds.index(lon, lat)
            inside = 0 <= r < data.shape[0] and 0 <= c < data.shape[1]
            want = data[r, c] if inside and data[r, c] != NODATA else 0.0
            assert G.nodes[n]["importance"] == pytest.approx(want, rel=1e-12), n


def test_cells_without_data_keep_their_importance_and_how_combines(grid, tif):
    path, data, transform = tif
    base = set_importance(grid.copy(), {n: 50.0 for n in grid})
    mean = importance_from_raster(grid.copy(), path, how="replace")
    has = {n for n in grid if n in brute_zonal(grid, data, transform, "mean")}
    for how, f in (("max", max), ("sum", lambda a, b: a + b), ("replace", lambda a, b: b)):
        G = importance_from_raster(base.copy(), path, how=how)
        for n in G:
            want = f(50.0, mean.nodes[n]["importance"]) if n in has else 50.0
            assert G.nodes[n]["importance"] == pytest.approx(want, rel=1e-12), (how, n)


def test_array_input_equals_file_input_and_scale(grid, tif):
    path, data, transform = tif
    from_file = importance_from_raster(grid.copy(), path, how="replace")
    masked = np.ma.masked_equal(data, NODATA)
    from_array = importance_from_raster(
        grid.copy(), (masked, transform, "EPSG:4326"), how="replace"
    )
    assert dict(from_file.nodes(data="importance")) == dict(from_array.nodes(data="importance"))
    nan = np.where(data == NODATA, np.nan, data)[None]  # 3-D, bands first, NaN no data
    from_nan = importance_from_raster(grid.copy(), (nan, transform, "EPSG:4326"), how="replace")
    assert dict(from_file.nodes(data="importance")) == dict(from_nan.nodes(data="importance"))
    scaled = importance_from_raster(grid.copy(), path, how="replace", scale=lambda v: v / 10)
    for n in grid:
        assert scaled.nodes[n]["importance"] == pytest.approx(from_file.nodes[n]["importance"] / 10)
    classes = importance_from_raster(
        grid.copy(), path, how="replace", scale=([25, 50, 75], [0, 1, 10, 100])
    )
    for n in grid:
        v = from_file.nodes[n]["importance"]
        want = 0 if v < 25 else 1 if v < 50 else 10 if v < 75 else 100
        if v == 0:  # no data: kept at 0
            want = 0
        assert classes.nodes[n]["importance"] == want


def test_same_crs_and_coarse_pixels_take_the_centre_pixel():
    G = grid_from_dims(4, 4, cell_size=1.0)
    coarse = np.array([[1.0, 2.0], [3.0, 4.0]])  # pixels of 2 x 2 cells
    importance_from_raster(G, (coarse, Affine(2, 0, 0, 0, -2, 4), None))
    _, imp = grid_arrays(G, "importance")
    assert imp.reshape(4, 4).tolist() == [[1, 1, 2, 2], [1, 1, 2, 2], [3, 3, 4, 4], [3, 3, 4, 4]]


def test_raster_errors_name_the_problem(grid, tif, tmp_path):
    path, data, _ = tif
    G = grid.copy()
    with pytest.raises(CovplanInputError, match=r"stat='median' must be one of"):
        importance_from_raster(G, path, stat="median")
    with pytest.raises(CovplanInputError, match=r"how='min' must be one of"):
        importance_from_raster(G, path, how="min")
    with pytest.raises(CovplanInputError, match=r"band=2 but the raster has 1 band"):
        importance_from_raster(G, path, band=2)
    with pytest.raises(CovplanInputError, match=r"band=0 must be a whole number >= 1"):
        importance_from_raster(G, path, band=0)
    with pytest.raises(CovplanInputError, match=r"raster file .*nope.tif' does not exist"):
        importance_from_raster(G, tmp_path / "nope.tif")
    (tmp_path / "bad.tif").write_text("not a raster")
    with pytest.raises(CovplanInputError, match=r"is not a raster rasterio can read"):
        importance_from_raster(G, tmp_path / "bad.tif")
    with pytest.raises(CovplanInputError, match=r"raster of type list is not supported"):
        importance_from_raster(G, [1, 2])
    with pytest.raises(CovplanInputError, match=r"is not an invertible affine transform"):
        importance_from_raster(G, (data, (1, 0, 0, 0, 0, 0), "EPSG:4326"))
    with pytest.raises(CovplanInputError, match=r"scale=\(\[1, 2\], \[0, 1\]\) must be a callable"):
        importance_from_raster(G, path, scale=([1, 2], [0, 1]))
    with pytest.raises(ImportanceError, match=r"importance_from_raster: .* negative or not finite"):
        importance_from_raster(G, path, scale=lambda v: v - 1_000)
