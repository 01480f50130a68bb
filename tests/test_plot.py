"""covplan.plot: the figures' content, checked on the Agg backend."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.colors as mcolors
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest
from matplotlib.collections import LineCollection
from matplotlib.quiver import Quiver

from covplan import CovplanInputError, plan_coverage
from covplan.datasets import HILO_AIRPORT, hawaii_boundary, hawaii_grid
from covplan.grid import cell_at, grid_from_dims
from covplan.importance import importance_array, importance_from_random, set_importance
from covplan.plan import Candidate, Step, make_plan
from covplan.plot import (
    CLASS_COLORS,
    OUTBOUND_COLOR,
    RETURN_COLOR,
    plot_battery_sweep,
    plot_candidates,
    plot_importance,
    plot_plan,
)


@pytest.fixture(autouse=True)
def _no_show_and_close(monkeypatch):
    def show(*args, **kwargs):
        raise AssertionError("plot functions must never call plt.show()")

    monkeypatch.setattr(plt, "show", show)
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def island():
    G = hawaii_grid(10_000)
    base = cell_at(G, *HILO_AIRPORT, crs="EPSG:4326")
    return G, plan_coverage(G, base, 24, method="paper")


def _xy(G, nodes):
    return np.array([[G.nodes[n]["x"], G.nodes[n]["y"]] for n in nodes], dtype=float)


def _by_gid(artists, gid):
    return [a for a in artists if a.get_gid() == gid]


# --------------------------------------------------------------------------- importance
def test_importance_is_one_raster_with_the_paper_colours(island):
    G, _ = island
    fig, ax = plot_importance(G, boundary=hawaii_boundary())
    assert fig is ax.figure
    (im,) = ax.images
    assert im.get_gid() == "importance"
    arr = importance_array(G)
    data = im.get_array()
    assert data.shape == G.graph["shape"]
    assert np.array_equal(data.mask, np.isnan(arr))
    assert np.array_equal(data.filled(-1), np.where(np.isnan(arr), -1, arr))
    # extent from origin, cell size and shape
    size, (x0, y0), (rows, cols) = G.graph["cell_size"], G.graph["origin"], G.graph["shape"]
    assert im.get_extent() == pytest.approx([x0, x0 + cols * size, y0 - rows * size, y0])
    # the colour each class is drawn with, from the image's own colour map
    for level, colour in CLASS_COLORS.items():
        assert mcolors.to_hex(im.to_rgba(np.array([[level]]))[0, 0]) == colour
    assert mcolors.to_hex(CLASS_COLORS[0.0]) == "#2166ac"  # blue
    assert im.to_rgba(np.ma.masked_invalid([[np.nan]]))[0, 0, 3] == 0  # ocean transparent


def test_class_colours_are_the_paper_hues():
    hues = {v: mcolors.rgb_to_hsv(mcolors.to_rgb(c))[0] * 360 for v, c in CLASS_COLORS.items()}
    assert 190 <= hues[0.0] <= 250  # blue
    assert 90 <= hues[1.0] <= 160  # green
    assert 45 <= hues[10.0] <= 65  # yellow
    assert hues[100.0] <= 10 or hues[100.0] >= 350  # red


def test_island_outline_in_grid_crs(island):
    G, _ = island
    _, ax = plot_importance(G, boundary=hawaii_boundary())
    (lc,) = _by_gid(ax.collections, "boundary")
    assert isinstance(lc, LineCollection)
    pts = np.concatenate(lc.get_segments())
    x0, x1, y0, y1 = ax.images[0].get_extent()
    # the coast, reprojected to UTM, lies within about a cell of the raster's edges
    size = G.graph["cell_size"]
    assert x0 - size <= pts[:, 0].min() and pts[:, 0].max() <= x1 + size
    assert y0 - size <= pts[:, 1].min() and pts[:, 1].max() <= y1 + size
    assert len(pts) > 1000  # the real coastline, not a box


def test_axes_in_km(island):
    G, _ = island
    _, ax = plot_importance(G)
    assert "km" in ax.get_xlabel() and "km" in ax.get_ylabel()
    assert ax.xaxis.get_major_formatter()(250_000.0, 0) == "250"
    assert ax.yaxis.get_major_formatter()(2_150_500.0, 0) == "2150.5"
    # the view is the whole raster, nothing clipped
    x0, x1, y0, y1 = ax.images[0].get_extent()
    assert ax.get_xlim() == pytest.approx((x0, x1)) and ax.get_ylim() == pytest.approx((y0, y1))


def test_continuous_map_for_non_class_values():
    G = set_importance(grid_from_dims(3, 4), lambda x, y: x * 0.3 + y)
    _, ax = plot_importance(G, colorbar=True)
    im = ax.images[0]
    assert im.cmap.name.startswith("viridis")
    assert im.norm.vmin == 0 and im.norm.vmax == pytest.approx(importance_array(G).max())
    assert ax.get_xlabel() == "x (grid units)"


def test_large_grid_is_a_single_image_not_patches():
    G = importance_from_random(grid_from_dims(400, 500), seed=3)
    _, ax = plot_importance(G, colorbar=False)
    assert len(ax.images) == 1 and ax.images[0].get_array().shape == (400, 500)
    assert len(ax.patches) == 0 and len(ax.collections) == 0


def test_existing_axes_are_used(island):
    G, _ = island
    fig, (a1, a2) = plt.subplots(1, 2)
    out_fig, out_ax = plot_importance(G, ax=a2, colorbar=False)
    assert out_fig is fig and out_ax is a2 and len(a1.images) == 0
    with pytest.raises(CovplanInputError, match="ax must be a matplotlib Axes"):
        plot_importance(G, ax="left")


# --------------------------------------------------------------------------- plans
def _quiver_moves(q: Quiver) -> np.ndarray:
    """Unit directions of a quiver's arrows."""
    uv = np.column_stack([q.U, q.V])
    return uv / np.linalg.norm(uv, axis=1, keepdims=True)


def _walk_moves(xy: np.ndarray) -> np.ndarray:
    d = np.diff(xy, axis=0)
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def test_plan_arrows_match_the_walk(island):
    G, plan = island
    _, ax = plot_plan(G, plan, boundary=hawaii_boundary())
    (out,) = _by_gid(ax.collections, "outbound")
    (ret,) = _by_gid(ax.collections, "return")
    n_out, n_ret = out.N, ret.N
    assert n_out == len(plan.outbound) - 1 and n_ret == len(plan.return_leg) - 1
    assert n_out + n_ret == plan.metrics.moves
    assert mcolors.to_hex(out.get_facecolor()[0]) == mcolors.to_hex(OUTBOUND_COLOR)
    assert mcolors.to_hex(ret.get_facecolor()[0]) == mcolors.to_hex(RETURN_COLOR)
    # each arrow points along its move, and starts within a cell of the move's start
    for q, leg in ((out, plan.outbound), (ret, plan.return_leg)):
        xy = _xy(G, leg)
        assert np.allclose(_quiver_moves(q), _walk_moves(xy))
        assert np.abs(q.get_offsets() - xy[:-1]).max() < G.graph["cell_size"] / 2


def test_base_and_target_markers(island):
    G, plan = island
    _, ax = plot_plan(G, plan)
    (base,) = _by_gid(ax.lines, "base")
    assert base.get_marker() == "s" and mcolors.to_hex(base.get_markerfacecolor()) == "#ffffff"
    assert np.column_stack(base.get_data()).tolist() == _xy(G, [plan.base]).tolist()
    (targets,) = _by_gid(ax.lines, "targets")
    assert targets.get_marker() == "o"
    assert mcolors.to_hex(targets.get_markerfacecolor()) == "#ffffff"
    assert np.column_stack(targets.get_data()).tolist() == _xy(G, plan.targets).tolist()
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels[0].startswith("outbound") and labels[1].startswith("return")
    assert "base" in labels and f"targets ({len(plan.targets)})" in labels
    m = plan.metrics
    title = ax.get_title()
    assert f"battery {plan.battery:g}" in title
    assert f"unspent J2 = {m.unspent:g}" in title and f"reward {m.reward:g}" in title


def test_hand_made_plan_back_and_forth():
    G = set_importance(grid_from_dims(1, 4), [[0, 1, 10, 100]])
    walk = [(0, 0), (0, 1), (0, 2), (0, 3), (0, 2), (0, 1), (0, 0)]
    plan = make_plan(G, walk, battery=6, method="manual", targets=[(0, 3)])
    _, ax = plot_plan(G, plan)
    (out,) = _by_gid(ax.collections, "outbound")
    (ret,) = _by_gid(ax.collections, "return")
    assert (out.N, ret.N) == (3, 3)
    assert (out.U > 0).all() and (ret.U < 0).all()
    # a move and its reverse are drawn side by side, not on top of each other
    assert (out.get_offsets()[:, 1] < 0.5).all() and (ret.get_offsets()[:, 1] > 0.5).all()


def test_plan_without_moves():
    G = grid_from_dims(2, 2)
    plan = make_plan(G, [(0, 0)], battery=0, method="manual")
    _, ax = plot_plan(G, plan)
    assert _by_gid(ax.collections, "outbound") == [] and _by_gid(ax.collections, "return") == []
    assert len(_by_gid(ax.lines, "base")) == 1 and _by_gid(ax.lines, "targets") == []


# --------------------------------------------------------------------------- candidates
def test_candidates_of_a_paper_step(island):
    G, plan = island
    step = plan.steps[0]
    assert len(step.candidates) >= 5
    _, ax = plot_candidates(G, plan, step=0, n_candidates=5, boundary=hawaii_boundary())
    for k, cand in enumerate(step.candidates[:5], start=1):
        (o,) = _by_gid(ax.lines, f"candidate-{k}-outbound")
        (r,) = _by_gid(ax.lines, f"candidate-{k}-return")
        assert len(o.get_xdata()) == len(cand.outbound)
        assert len(r.get_xdata()) == len(cand.return_path)
        assert mcolors.to_hex(o.get_color()) == mcolors.to_hex(OUTBOUND_COLOR)
        assert mcolors.to_hex(r.get_color()) == mcolors.to_hex(RETURN_COLOR)
        # paths are drawn a fraction of a cell beside the cell centres
        off = np.column_stack(o.get_data()) - _xy(G, cand.outbound)
        assert np.abs(off).max() < G.graph["cell_size"] / 2
    assert _by_gid(ax.lines, "candidate-6-outbound") == []
    (targets,) = _by_gid(ax.lines, "candidates")
    assert (
        np.column_stack(targets.get_data()).tolist()
        == _xy(G, [c.target for c in step.candidates[:5]]).tolist()
    )
    (pos,) = _by_gid(ax.lines, "position")
    assert np.column_stack(pos.get_data()).tolist() == _xy(G, [step.position]).tolist()
    assert f"battery left {step.battery_left:g}" in ax.get_title()


def test_candidates_later_step_and_n(island):
    G, plan = island
    k = len(plan.steps) - 1
    _, ax = plot_candidates(G, plan, step=-1, n_candidates=2, zoom=False)
    assert len([line for line in ax.lines if line.get_gid().startswith("candidate-")]) == 2 * min(
        2, len(plan.steps[k].candidates)
    )
    (flown,) = _by_gid(ax.lines, "flown")
    # the walk flown before the last step: every earlier step's outbound path
    expected = list(plan.steps[0].outbound)
    for s in plan.steps[1:k]:
        expected += list(s.outbound[1:])
    assert np.column_stack(flown.get_data()).tolist() == _xy(G, expected).tolist()
    assert ax.get_title().startswith(f"step {k}:")


def test_candidates_errors(island):
    G, plan = island
    manual = make_plan(G, plan.walk, battery=plan.battery, method="manual")
    with pytest.raises(CovplanInputError, match=r"method='manual'\) has no per-step records"):
        plot_candidates(G, manual)
    with pytest.raises(CovplanInputError, match=r"step=99 is out of range; this plan has"):
        plot_candidates(G, plan, step=99)
    with pytest.raises(
        CovplanInputError, match=r"plot_candidates: n_candidates=0 must be a whole number >= 1"
    ):
        plot_candidates(G, plan, n_candidates=0)


def test_step_without_candidates_draws_its_own_target():
    G = grid_from_dims(1, 3)
    out, back = ((0, 0), (0, 1), (0, 2)), ((0, 2), (0, 1), (0, 0))
    s = Step((0, 0), 4.0, (0, 2), out, back, ())
    plan = make_plan(G, out + back[1:], battery=4, method="manual", targets=[(0, 2)], steps=[s])
    _, ax = plot_candidates(G, plan)
    assert len(_by_gid(ax.lines, "candidate-1-outbound")) == 1
    assert Candidate  # the fallback builds one from the step


# --------------------------------------------------------------------------- sweeps
def _sweep_table() -> pd.DataFrame:
    rows = []
    for m in ("paper-gaussian", "paper-hawaii"):
        for b in ("[7, 6]", "[13, 8]"):
            for battery in (60, 20, 40, 30, 50):  # unsorted on purpose
                score = battery * (2 if m == "paper-hawaii" else 1) + (5 if b == "[7, 6]" else 0)
                rows.append({"map": m, "base": b, "battery": battery, "paper_score": score})
    return pd.DataFrame(rows)


def test_battery_sweep_one_line_per_map_and_base():
    results = _sweep_table()
    _, ax = plot_battery_sweep(results)
    lines = _by_gid(ax.lines, "sweep")
    assert len(lines) == 4
    assert sorted(line.get_label() for line in lines) == sorted(
        f"{m}, {b}" for m in ("paper-gaussian", "paper-hawaii") for b in ("[7, 6]", "[13, 8]")
    )
    for line in lines:
        m, b = line.get_label().split(", ", 1)
        sub = results[(results["map"] == m) & (results["base"] == b)].sort_values("battery")
        assert list(line.get_xdata()) == sub["battery"].astype(float).tolist()
        assert list(line.get_ydata()) == sub["paper_score"].astype(float).tolist()
    assert ax.get_xlabel() == "starting battery" and ax.get_ylabel() == "total score"
    assert len(ax.get_legend().get_texts()) == 4


def test_battery_sweep_status_method_and_errors():
    results = _sweep_table()
    results["status"] = "ok"
    results.loc[0, ["status", "paper_score"]] = ["error", np.nan]
    results["method"] = "paper"
    _, ax = plot_battery_sweep(results)
    lines = _by_gid(ax.lines, "sweep")
    assert len(lines) == 4 and sum(len(line.get_xdata()) for line in lines) == len(results) - 1
    two = pd.concat([results, results.assign(method="lookahead")], ignore_index=True)
    _, ax = plot_battery_sweep(two)
    assert len(_by_gid(ax.lines, "sweep")) == 8
    with pytest.raises(CovplanInputError, match=r"lacks column\(s\) \['base'\]"):
        plot_battery_sweep(results.drop(columns="base"))
    with pytest.raises(CovplanInputError, match=r"no rows with a numeric battery"):
        plot_battery_sweep(results.iloc[:0])


def test_plan_zoom_shows_the_whole_walk(island):
    G, plan = island
    _, ax = plot_plan(G, plan, zoom=True)
    xy = _xy(G, plan.walk)
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    assert x0 < xy[:, 0].min() and xy[:, 0].max() < x1
    assert y0 < xy[:, 1].min() and xy[:, 1].max() < y1
    full = ax.images[0].get_extent()
    assert (x1 - x0) * (y1 - y0) <= (full[1] - full[0]) * (full[3] - full[2])


def test_fine_grid_legs_are_one_segment_per_move():
    G = grid_from_dims(300, 300)
    out = [(150, c) for c in range(150, 260)]
    back = [(151, c) for c in range(259, 149, -1)]
    walk = [*out, (151, 259), *back[1:], (150, 150)]
    plan = make_plan(G, walk, battery=len(walk), method="manual", targets=[(150, 259)])
    _, ax = plot_plan(G, plan)  # a cell is 1/300 of the view: lines, not arrows
    (o,) = _by_gid(ax.collections, "outbound")
    (r,) = _by_gid(ax.collections, "return")
    assert isinstance(o, LineCollection) and not isinstance(o, Quiver)
    assert len(o.get_segments()) == len(plan.outbound) - 1
    assert len(r.get_segments()) == len(plan.return_leg) - 1
    # consecutive segments join, and each follows its move within a fraction of a cell
    segs = np.array(o.get_segments())
    assert np.allclose(segs[1:, 0], segs[:-1, 1])
    xy = _xy(G, plan.outbound)
    assert np.abs(segs[:, 0] - xy[:-1]).max() < 1.5
    heads = [t for t in ax.texts if t.get_gid() == "outbound-head"]
    assert len(heads) in range(1, 14)
    _, ax = plot_plan(G, plan, arrows="each")
    (q,) = _by_gid(ax.collections, "outbound")
    n_arrows = q.N
    assert isinstance(q, Quiver) and n_arrows == len(plan.outbound) - 1
    with pytest.raises(CovplanInputError, match=r"arrows='dots' must be 'auto', 'each' or 'line'"):
        plot_plan(G, plan, arrows="dots")
