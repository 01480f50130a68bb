"""Matplotlib helpers shared by covplan's figure modules (:mod:`covplan.plot` and its sweeps)."""

from __future__ import annotations

import matplotlib.pyplot as plt
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from covplan._errors import CovplanInputError
from covplan._validate import check_numbers

__all__ = ["new_ax"]


def new_ax(ax: Axes | None, figsize: tuple[float, float]) -> tuple[Figure, Axes]:
    """``(fig, ax)``: the given Axes and its figure, or a new constrained-layout figure."""
    if ax is None:
        w, h = check_numbers(figsize, "figsize", 2, minimum=0.5)
        fig, ax = plt.subplots(figsize=(w, h), layout="constrained")
        return fig, ax
    if not isinstance(ax, Axes):
        msg = f"ax must be a matplotlib Axes or None, got {type(ax).__name__}"
        raise CovplanInputError(msg)
    return ax.figure, ax  # type: ignore[return-value]
