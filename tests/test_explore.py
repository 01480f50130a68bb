"""covplan.explore: the interactive map's content, its offline page, and a real browser.

The map's layers are read back from folium's element tree and checked against
values computed here independently (pyproj for coordinates, the walk's edge
energies for the battery); the saved page is parsed for remote resources; and
headless Chromium (Debian's ``chromium``) renders it to a screenshot whose
pixels must show the walk and the importance classes.
"""

from __future__ import annotations

import html.parser
import os
import shutil
import subprocess
import tempfile
from pathlib import Path
from types import SimpleNamespace

import folium
import geopandas as gpd
import matplotlib.colors as mcolors
import matplotlib.image as mimage
import numpy as np
import pyproj
import pytest
import shapely

import covplan
from covplan import CovplanInputError, WalkError, plan_coverage
from covplan.datasets import hawaii_boundary, hawaii_grid
from covplan.explore import FLEET_COLORS, NO_FLY_COLOR, explore, save_map
from covplan.grid import cell_at, grid_from_dims
from covplan.importance import set_importance
from covplan.plan import make_plan
from covplan.plot import CLASS_COLORS, OUTBOUND_COLOR, RETURN_COLOR

MAUNA_LOA = (-155.608, 19.475)
MAGENTA = "#ff00ff"


# --------------------------------------------------------------------------- helpers
def elements(m: folium.Map):
    """Every element of the map's tree, depth first."""
    stack = [m]
    while stack:
        el = stack.pop()
        yield el
        stack.extend(reversed(list(el._children.values())))


def of_type(m: folium.Map, cls: type) -> list:
    return [el for el in elements(m) if type(el) is cls]


def geojson_named(m: folium.Map, name: str) -> folium.GeoJson:
    found = [g for g in of_type(m, folium.GeoJson) if g.layer_name == name]
    assert len(found) == 1, [g.layer_name for g in of_type(m, folium.GeoJson)]
    return found[0]


class _Resources(html.parser.HTMLParser):
    """The src of every <script> and the href of every <link> of a page."""

    def __init__(self) -> None:
        super().__init__()
        self.urls: list[tuple[str, str]] = []
        self.inline_scripts = 0

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "script":
            if a.get("src"):
                self.urls.append((tag, a["src"]))
            else:
                self.inline_scripts += 1
        if tag == "link" and a.get("href"):
            self.urls.append((tag, a["href"]))
        if tag in ("img", "iframe") and a.get("src"):
            self.urls.append((tag, a["src"]))


def resources_of(page: str) -> _Resources:
    parser = _Resources()
    parser.feed(page)
    return parser


@pytest.fixture(scope="module")
def hawaii():
    G = hawaii_grid(5000)
    base = cell_at(G, *MAUNA_LOA, crs="EPSG:4326")
    plan = plan_coverage(G, base, 40, method="paper")
    return G, plan


@pytest.fixture
def small():
    G = set_importance(grid_from_dims(2, 3), [[0, 1, 10], [1, 100, 0]])
    walk = [(1, 0), (1, 1), (0, 1), (0, 2), (0, 1), (0, 0), (1, 0)]
    plan = make_plan(G, walk, battery=8, method="manual", targets=[(0, 1), (0, 2)])
    return G, plan


def lonlat(G, nodes):
    tr = pyproj.Transformer.from_crs(G.graph["crs"], "EPSG:4326", always_xy=True)
    xs = np.array([G.nodes[n]["x"] for n in nodes])
    ys = np.array([G.nodes[n]["y"] for n in nodes])
    return tr.transform(xs, ys)


# --------------------------------------------------------------------------- offline page
def test_saved_page_loads_nothing_from_the_network(hawaii, tmp_path):
    G, plan = hawaii
    out = save_map(explore(G, plan, boundary=hawaii_boundary()), tmp_path / "map.html")
    page = out.read_text(encoding="utf-8")
    res = resources_of(page)
    remote = [(t, u) for t, u in res.urls if u.startswith(("http:", "https:", "//"))]
    assert remote == []
    assert res.urls == []  # nothing linked at all: Leaflet is inline
    assert "Leaflet 1.9.4" in page and "L.map(" in page
    assert "sourceMappingURL" not in page
    # folium's other CDN resources are gone, not only unlinked
    for lib in ("jquery", "bootstrap", "awesome-markers", "fontawesome", "glyphicons-halflings"):
        assert lib not in page.lower()
    # the CSS images are data URIs
    assert "url(images/" not in page and "url(data:image/png;base64," in page


def test_save_map_is_atomic_and_checks_its_arguments(small, tmp_path):
    G, plan = small
    m = explore(G, plan)
    target = tmp_path / "map.html"
    assert save_map(m, str(target)) == target
    assert target.read_text(encoding="utf-8") == m.get_root().render()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["map.html"]  # no temporary left
    with pytest.raises(CovplanInputError, match=r"directory .* does not exist"):
        save_map(m, tmp_path / "missing" / "map.html")
    with pytest.raises(CovplanInputError, match=r"expected a folium Map.*got str"):
        save_map("map", target)  # type: ignore[arg-type]


def test_top_level_names():
    assert covplan.explore is explore and covplan.save_map is save_map


# --------------------------------------------------------------------------- content
def test_cells_are_the_grid_coloured_by_class(hawaii):
    G, plan = hawaii
    cells = geojson_named(explore(G, plan, cells="polygons"), "importance")
    feats = cells.data["features"]
    assert len(feats) == G.number_of_nodes()
    size = G.graph["cell_size"]
    to_grid = pyproj.Transformer.from_crs("EPSG:4326", G.graph["crs"], always_xy=True)
    for f in feats:
        r, c = (int(v) for v in f["properties"]["cell"].strip("()").split(","))
        node = G.nodes[(r, c)]
        assert f["properties"]["importance"] == node["importance"]
        assert f["properties"]["style"]["fillColor"] == CLASS_COLORS[node["importance"]]
        ring = np.array(f["geometry"]["coordinates"][0])
        x, y = to_grid.transform(ring[:, 0], ring[:, 1])
        # the square of the cell, to the written precision (1e-6 degree ~ 0.1 m)
        h = size / 2
        want_x = node["x"] + np.array([-h, h, h, -h, -h])
        want_y = node["y"] + np.array([-h, -h, h, h, -h])
        assert np.abs(x - want_x).max() < 0.2 and np.abs(y - want_y).max() < 0.2


def test_continuous_importance_uses_the_plot_colormap(small):
    G, _ = small
    G = set_importance(G, [[0.0, 0.5, 2.0], [1.0, 3.0, 4.0]])
    feats = geojson_named(explore(G), "importance").data["features"]
    import matplotlib

    cm = matplotlib.colormaps["viridis"]
    for f in feats:
        want = mcolors.to_hex(cm(f["properties"]["importance"] / 4.0))
        assert f["properties"]["style"]["fillColor"] == want


def test_walk_follows_the_cells_leg_by_leg(hawaii):
    G, plan = hawaii
    m = explore(G, plan)
    lines = of_type(m, folium.PolyLine)
    split = len(plan.outbound) - 1
    legs = [plan.walk[: split + 1], plan.walk[split:]]
    assert [line.options["color"] for line in lines] == [OUTBOUND_COLOR, RETURN_COLOR]
    lane = 0.15 * G.graph["cell_size"]
    to_grid = pyproj.Transformer.from_crs("EPSG:4326", G.graph["crs"], always_xy=True)
    for line, leg in zip(lines, legs, strict=True):
        pts = np.array(line.locations)  # [lat, lon]
        assert len(pts) == len(leg)
        x, y = to_grid.transform(pts[:, 1], pts[:, 0])
        cx = np.array([G.nodes[n]["x"] for n in leg])
        cy = np.array([G.nodes[n]["y"] for n in leg])
        # each vertex is its cell's centre, shifted sideways by the lane (at most
        # lane * sqrt(2) at a corner)
        d = np.hypot(x - cx, y - cy)
        assert np.all(d <= lane * np.sqrt(2) + 0.5) and np.all(d >= lane - 0.5)


def test_arrowheads_point_along_the_moves(small):
    G, plan = small
    m = explore(G, plan)
    arrows = [mk for mk in of_type(m, folium.Marker) if "polygon" in mk.icon.options["html"]]
    assert len(arrows) == len(plan.walk) - 1  # short walk: one per move
    angles = []
    for mk in arrows:
        html = mk.icon.options["html"]
        angles.append(float(html.split("rotate(")[1].split("deg")[0]))
    # screen angle of each move: x right, y down (north is -90 degrees)
    want = []
    for a, b in zip(plan.walk, plan.walk[1:], strict=False):
        dx = G.nodes[b]["x"] - G.nodes[a]["x"]
        dy = G.nodes[b]["y"] - G.nodes[a]["y"]
        want.append(np.degrees(np.arctan2(-dy, dx)))
    assert np.allclose(angles, want, atol=0.06)


def test_arrowheads_are_capped(hawaii):
    G, plan = hawaii
    n = lambda m: sum("polygon" in mk.icon.options["html"] for mk in of_type(m, folium.Marker))  # noqa: E731
    assert len(plan.walk) - 1 > 10
    assert n(explore(G, plan, max_arrows=10)) <= 10 + 1
    assert n(explore(G, plan, max_arrows=0)) == 0


def test_targets_popups_give_order_importance_and_battery(hawaii):
    G, plan = hawaii
    layer = geojson_named(explore(G, plan), f"{plan.method}: targets")
    feats = layer.data["features"]
    assert len(feats) == len(plan.targets)
    fields = layer._children
    popup = next(c for c in fields.values() if isinstance(c, folium.GeoJsonPopup))
    assert popup.fields == ["target_no", "order", "cell", "importance", "energy_used",
                            "battery_left"]  # fmt: skip
    # independently: the position of each target along the walk and the battery there
    used = np.concatenate(
        [
            [0.0],
            np.cumsum(
                [G.edges[a, b]["energy"] for a, b in zip(plan.walk, plan.walk[1:], strict=False)]
            ),
        ]
    )
    k = 0
    expect = []
    for i, node in enumerate(plan.walk):
        if i > 0 and k < len(plan.targets) and node == plan.targets[k]:
            expect.append((k + 1, i, node))
            k += 1
    lon, lat = lonlat(G, plan.targets)
    for f, (no, i, node), x, y in zip(feats, expect, lon, lat, strict=True):
        p = f["properties"]
        assert (p["target_no"], p["order"], p["cell"]) == (no, i, str(node))
        assert p["importance"] == G.nodes[node]["importance"]
        assert p["battery_left"] == pytest.approx(plan.battery - used[i])
        assert f["geometry"]["coordinates"] == pytest.approx([x, y])


def test_base_marker_sits_on_the_base(hawaii):
    G, plan = hawaii
    bases = [mk for mk in of_type(explore(G, plan), folium.Marker)
             if "border" in mk.icon.options["html"]]  # fmt: skip
    lon, lat = lonlat(G, [plan.base])
    assert len(bases) == 1
    assert bases[0].location == pytest.approx([lat[0], lon[0]], abs=1e-6)


def test_grid_without_crs_is_drawn_in_grid_units(small):
    G, plan = small
    m = explore(G, plan)
    assert m.crs == "Simple"
    outbound = of_type(m, folium.PolyLine)[0]
    cx = [G.nodes[n]["x"] for n in plan.outbound]
    cy = [G.nodes[n]["y"] for n in plan.outbound]
    pts = np.array(outbound.locations)
    assert np.all(np.hypot(pts[:, 1] - cx, pts[:, 0] - cy) <= 0.15 * np.sqrt(2) + 1e-9)
    with pytest.raises(CovplanInputError, match=r"tiles='OpenStreetMap' needs a georeferenced"):
        explore(G, plan, tiles="OpenStreetMap")


def test_tiles_are_optional(hawaii):
    G, plan = hawaii
    assert of_type(explore(G, plan), folium.TileLayer) == []
    url = "https://tiles.example.org/{z}/{x}/{y}.png"
    (layer,) = of_type(explore(G, plan, tiles=url, attr="example"), folium.TileLayer)
    assert layer.tiles == url


@pytest.mark.parametrize(
    "zone_as",
    ["geometry", "wkt", "frame", "frame-lonlat"],
)
def test_no_fly_zones_from_the_graph(hawaii, zone_as):
    G, plan = hawaii
    G = G.copy()
    x, y = G.nodes[plan.base]["x"], G.nodes[plan.base]["y"]
    zone = shapely.box(x + 20_000, y - 5_000, x + 35_000, y + 5_000)
    stored = {
        "geometry": zone,
        "wkt": zone.wkt,
        "frame": gpd.GeoDataFrame({"name": ["test zone"]}, geometry=[zone], crs=G.graph["crs"]),
        "frame-lonlat": gpd.GeoDataFrame(
            {"name": ["test zone"]}, geometry=[zone], crs=G.graph["crs"]
        ).to_crs("EPSG:4326"),
    }[zone_as]
    G.graph["no_fly"] = stored
    layer = geojson_named(explore(G, plan), "no-fly zones")
    (feat,) = layer.data["features"]
    ring = np.array(feat["geometry"]["coordinates"][0])
    lon, lat = pyproj.Transformer.from_crs(G.graph["crs"], "EPSG:4326", always_xy=True).transform(
        *np.asarray(zone.exterior.coords).T
    )
    assert ring[:, 0] == pytest.approx(lon, abs=1e-9) and ring[:, 1] == pytest.approx(lat, abs=1e-9)
    assert layer.options["style"]["fillColor"] == NO_FLY_COLOR
    if zone_as.startswith("frame"):
        assert feat["properties"]["name"] == "test zone"
    assert "no-fly zones" not in [g.layer_name for g in of_type(explore(hawaii[0]), folium.GeoJson)]


def test_bad_no_fly_zones_are_named(hawaii):
    G, plan = hawaii
    G = G.copy()
    G.graph["no_fly"] = "not a polygon"
    with pytest.raises(CovplanInputError, match=r"G.graph\['no_fly'\] is a string that is not WKT"):
        explore(G, plan)
    G.graph["no_fly"] = 42
    with pytest.raises(CovplanInputError, match=r"G.graph\['no_fly'\] of type int cannot be"):
        explore(G, plan)


def test_fleet_one_colour_per_plan(hawaii):
    G, plan = hawaii
    other = plan_coverage(G, plan.base, 24, method="paper")
    for fleet in (SimpleNamespace(plans=[plan, other]), [plan, other]):
        m = explore(G, fleet=fleet)
        lines = of_type(m, folium.PolyLine)
        assert [ln.options["color"] for ln in lines] == [FLEET_COLORS[0]] * 2 + [
            FLEET_COLORS[1]
        ] * 2
        assert [ln.options.get("dashArray") for ln in lines] == [None, "8 5"] * 2
        groups = [g.layer_name for g in of_type(m, folium.FeatureGroup)]
        assert groups == ["plan 1 (paper)", "plan 2 (paper)"]
    m = explore(G, fleet=[plan, other], color=["red", "blue"])
    assert [ln.options["color"] for ln in of_type(m, folium.PolyLine)] == [
        "#ff0000", "#ff0000", "#0000ff", "#0000ff"
    ]  # fmt: skip


def test_errors_name_the_bad_value(hawaii, small):
    G, plan = hawaii
    with pytest.raises(CovplanInputError, match=r"either plan= .* or fleet="):
        explore(G, plan, fleet=[plan])
    with pytest.raises(CovplanInputError, match=r"fleet= must be a FleetPlan .* got Plan"):
        explore(G, fleet=plan)
    with pytest.raises(CovplanInputError, match="color='nocolour' is not a colour"):
        explore(G, plan, color="nocolour")
    with pytest.raises(CovplanInputError, match="cells='vector' must be"):
        explore(G, plan, cells="vector")
    with pytest.raises(CovplanInputError, match="opacity=2 must be a number from 0 to 1"):
        explore(G, plan, opacity=2)
    with pytest.raises(CovplanInputError, match="max_arrows=-1 must be"):
        explore(G, plan, max_arrows=-1)
    with pytest.raises(WalkError, match=r"walk position 0, \(1, 0\), is not a node of G"):
        explore(G, small[1])


# --------------------------------------------------------------------------- browser
def _chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser")


def screenshot(page: Path, out: Path) -> subprocess.CompletedProcess:
    exe = _chromium()
    if exe is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is not installed on CI; .ci/run installs Debian's chromium")
        pytest.skip("headless Chromium not installed (Debian: apt-get install chromium)")
    with tempfile.TemporaryDirectory() as profile:
        return subprocess.run(
            [exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
             "--no-first-run", "--disable-background-networking", "--disable-component-update",
             "--disable-sync", f"--user-data-dir={profile}", "--enable-logging=stderr", "--v=0",
             f"--screenshot={out}", "--window-size=800,600", "--virtual-time-budget=5000",
             page.resolve().as_uri()],
            capture_output=True, text=True, timeout=180, check=False,
        )  # fmt: skip


def pixels_near(img: np.ndarray, color: str, tol: float = 0.03) -> int:
    rgb = np.array(mcolors.to_rgb(color))
    return int((np.abs(img[..., :3] - rgb).max(axis=-1) <= tol).sum())


@pytest.mark.parametrize("cells", ["polygons", "image"])
def test_browser_screenshot_shows_the_plan(hawaii, tmp_path, cells):
    G, plan = hawaii
    page = save_map(
        explore(
            G,
            plan,
            boundary=hawaii_boundary(),
            color=MAGENTA,
            opacity=1.0,
            cells=cells,
            legend=False,
        ),
        tmp_path / "map.html",
    )
    shot = tmp_path / "map.png"
    proc = screenshot(page, shot)
    assert proc.returncode == 0 and shot.is_file(), proc.stderr[-2000:]
    console = [ln for ln in proc.stderr.splitlines() if "CONSOLE" in ln]
    assert not [ln for ln in console if "Uncaught" in ln or "Error" in ln], console
    if os.environ.get("COVPLAN_KEEP_SCREENSHOTS"):  # a directory, to look at them
        shutil.copy(shot, Path(os.environ["COVPLAN_KEEP_SCREENSHOTS"]) / f"explore-{cells}.png")
    img = mimage.imread(shot)
    assert img.shape[:2] == (600, 800)
    walk = pixels_near(img, MAGENTA)
    assert walk > 300, f"only {walk} magenta pixels: the walk is not drawn"
    counts = {v: pixels_near(img, c) for v, c in CLASS_COLORS.items() if v > 0}
    assert counts[1.0] > 20_000, counts  # land
    assert counts[10.0] > 300, counts  # rifts and summits of class 10
    # the walk lies over the island, where the cells are: magenta next to cell colours
    ys, xs = np.nonzero(np.abs(img[..., :3] - mcolors.to_rgb(MAGENTA)).max(axis=-1) <= 0.03)
    land = np.abs(img[..., :3] - mcolors.to_rgb(CLASS_COLORS[1.0])).max(axis=-1) <= 0.03
    ly, lx = np.nonzero(land)
    assert lx.min() <= xs.min() and xs.max() <= lx.max()
    assert ly.min() <= ys.min() and ys.max() <= ly.max()
