"""The documentation site: it builds with warnings as errors, and its code runs.

* ``mkdocs build --strict`` in a subprocess (what a reader gets):
  :func:`test_mkdocs_build_strict`; the key pages and the API reference are
  then checked in its output;
* every ```` ```python ```` block of the Quick start and of the User guide,
  executed in order in a fresh working directory (the guide's pages form one
  session, as a reader following them would run them), on the Agg backend and
  under the test suite's ``filterwarnings = error``.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"

#: The User guide's pages, in reading (and execution) order.
GUIDE = ["index", "grid", "importance", "planning", "export", "no_fly", "raster", "batch"]

#: Files the guide's code says it writes (in the working directory).
GUIDE_OUTPUTS = [
    "maui_grid.gpkg",
    "maui_zones.gpkg",
    "maui_rifts.gpkg",
    "maui_importance.png",
    "maui_plan.png",
    "maui_candidates.png",
    "maui_map.html",
    "maui_plan.geojson",
    "maui_legs.geojson",
    "maui_plan.gpkg",
    "maui_plan.csv",
    "maui_plan.kml",
    "maui.plan",
    "maui.waypoints",
    "maui_one_way.plan",
    "maui_no_fly.gpkg",
    "maui_no_fly.png",
    "maui_no_fly.plan",
    "maui_raster.png",
]

_FENCE = re.compile(r"^```python[^\n]*\n(.*?)^```", re.DOTALL | re.MULTILINE)


def python_blocks(page: Path) -> list[str]:
    """The ```` ```python ```` blocks of a Markdown page, in order.

    Every line of the page that opens a python fence gives one block (asserted,
    so a fence the pattern misses fails the test rather than going unrun).
    """
    text = page.read_text(encoding="utf-8")
    blocks = _FENCE.findall(text)
    opened = len(re.findall(r"^```python", text, flags=re.MULTILINE))
    assert len(blocks) == opened, f"{page.name}: {opened} python fences, {len(blocks)} read"
    return blocks


@pytest.fixture(scope="module")
def mkdocs_build(tmp_path_factory) -> tuple[subprocess.CompletedProcess, Path]:
    """``mkdocs build --strict`` of the site, once for the tests of this module."""
    site = tmp_path_factory.mktemp("mkdocs") / "site"
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1", MPLBACKEND="Agg")
    proc = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(site)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    return proc, site


def test_mkdocs_build_strict(mkdocs_build) -> None:
    """The site builds with every warning an error (broken links, pages not in the nav...)."""
    proc, site = mkdocs_build
    assert proc.returncode == 0, f"mkdocs build --strict failed:\n{proc.stdout}\n{proc.stderr}"
    assert (site / "index.html").is_file()


def test_site_has_the_pages_and_the_api_reference(mkdocs_build) -> None:
    proc, site = mkdocs_build
    assert proc.returncode == 0, "see test_mkdocs_build_strict"
    pages = ["index.html", "quickstart/index.html", "method/index.html", "design/index.html"]
    pages += ["benchmarks/index.html", "api/index.html"]
    pages += [f"guide/{p}/index.html" if p != "index" else "guide/index.html" for p in GUIDE]
    for page in pages:
        assert (site / page).is_file(), f"{page} missing from the built site"
    # the API reference is generated from the docstrings, examples included
    grid = (site / "api/grid/index.html").read_text(encoding="utf-8")
    assert 'id="covplan.grid.grid_from_boundary"' in grid
    assert "Examples" in grid
    imp = (site / "api/importance/index.html").read_text(encoding="utf-8")
    assert 'id="covplan.importance.importance_from_polygons"' in imp
    # the errors under their public names; no page documents a private module or name
    errors = (site / "api/errors/index.html").read_text(encoding="utf-8")
    assert 'id="covplan.CovplanInputError"' in errors
    for html in (site / "api").rglob("*.html"):
        private = re.findall(r'id="(covplan[\w.]*\._\w*)"', html.read_text(encoding="utf-8"))
        assert private == [], f"{html.parent.name}: private names documented: {private}"
    # the method's equations are typeset markup, not literal dollars
    method = (site / "method/index.html").read_text(encoding="utf-8")
    assert 'class="arithmatex"' in method
    assert "J_{\\text{total}}" in method
    # every figure the pages reference is in the site
    for html in site.rglob("*.html"):
        for src in re.findall(r'<img[^>]+src="([^":]+)"', html.read_text(encoding="utf-8")):
            assert (html.parent / src).resolve().is_file(), f"{html}: missing image {src}"


def _run_blocks(blocks: list[tuple[str, str]], workdir: Path, monkeypatch) -> dict:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    monkeypatch.chdir(workdir)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    ns: dict = {"__name__": "__docs__"}
    try:
        for where, code in blocks:
            try:
                exec(compile(code, where, "exec"), ns)
            except Exception as exc:
                msg = f"{where} failed: {type(exc).__name__}: {exc}\n--- code ---\n{code}"
                raise AssertionError(msg) from exc
    finally:
        plt.close("all")
    return ns


def _workdir(tmp_path: Path) -> Path:
    """A fresh working directory laid out like a clone (the guide reads data/)."""
    work = tmp_path / "work"
    shutil.copytree(ROOT / "data", work / "data")
    if (ROOT / "scenarios").is_dir():
        shutil.copytree(ROOT / "scenarios", work / "scenarios")
    return work


def test_quickstart_code_runs(tmp_path: Path, monkeypatch) -> None:
    page = DOCS / "quickstart.md"
    blocks = [(f"quickstart.md block {i}", b) for i, b in enumerate(python_blocks(page), 1)]
    assert blocks, "the quick start has no python code"
    ns = _run_blocks(blocks, _workdir(tmp_path), monkeypatch)
    plan = ns["plan"]
    assert plan.walk[0] == plan.walk[-1] == ns["base"]
    assert plan.metrics.reward > 0


def test_guide_code_runs(tmp_path: Path, monkeypatch) -> None:
    blocks = []
    for name in GUIDE:
        page = DOCS / "guide" / f"{name}.md"
        blocks += [(f"guide/{name}.md block {i}", b) for i, b in enumerate(python_blocks(page), 1)]
    assert len(blocks) >= 10
    work = _workdir(tmp_path)
    ns = _run_blocks(blocks, work, monkeypatch)
    # the guide really planned on Maui, from Kahului airport
    G, plan = ns["G"], ns["plan"]
    assert G.graph["name"] == "maui"
    assert G.graph["crs"] == "EPSG:32604"
    assert plan.walk[0] == plan.walk[-1] == ns["base"]
    assert plan.metrics.reward > 0
    # and wrote what it says it writes
    for out in GUIDE_OUTPUTS:
        assert (work / out).is_file(), f"the guide says it writes {out}"
    # the no-fly page's flight stays out of the zones; the raster page made classes
    R, plan_nf = ns["R"], ns["plan_nf"]
    assert len(R.graph["no_fly"]) == 2 and set(plan_nf.walk) <= set(R)
    assert {ns["H"].nodes[n]["importance"] for n in ns["H"]} == {1.0, 10.0, 100.0}
    # the planning page's one-way flight lands at Hana, its mission too
    one_way = ns["one_way"]
    assert one_way.walk[0] == ns["base"] and one_way.end == ns["hana"] != ns["base"]
    assert ns["items"][-1]["command"] == 21


def _page_list() -> list[str]:
    import yaml  # mkdocs depends on PyYAML

    class _Loader(yaml.SafeLoader):
        pass

    # mkdocs.yml may hold !!python/name tags; treat any tag as a plain value
    _Loader.add_multi_constructor("", lambda loader, suffix, node: None)
    cfg = yaml.load((ROOT / "mkdocs.yml").read_text(encoding="utf-8"), Loader=_Loader)

    def walk(items):
        for item in items:
            if isinstance(item, str):
                yield item
            elif isinstance(item, dict):
                for value in item.values():
                    yield from walk(value) if isinstance(value, list) else [value]

    return list(walk(cfg["nav"]))


def test_nav_lists_every_page_and_guide_order() -> None:
    nav = _page_list()
    on_disk = {str(p.relative_to(DOCS)) for p in DOCS.rglob("*.md")}
    assert set(nav) == on_disk, f"pages not in the nav: {on_disk - set(nav)}"
    assert [p for p in nav if p.startswith("guide/")] == [f"guide/{g}.md" for g in GUIDE]


@pytest.mark.slow
def test_make_doc_figures_script(tmp_path: Path) -> None:
    out = tmp_path / "img"
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "make_doc_figures.py"), "--out", str(out)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    made = sorted(p.name for p in out.glob("*.png"))
    committed = sorted(p.name for p in (DOCS / "img").glob("guide_*.png"))
    assert made and set(committed) <= set(made)


def test_method_page_states_the_auto_rule_of_the_code() -> None:
    from covplan.planners import auto

    text = (DOCS / "method.md").read_text(encoding="utf-8")
    rule = (
        f"at most {auto.AUTO_MAX_NODES} cells within reach, {auto.AUTO_MAX_EDGES} edges "
        f"among them and {auto.AUTO_MAX_MOVES} moves"
    )
    assert rule in " ".join(text.split())
    assert f"{auto.AUTO_TIME_LIMIT:g} s time limit" in text
