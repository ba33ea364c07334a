"""
The one matplotlib loader of the figures: imported when the first figure is drawn.

matplotlib is an optional dependency (the ``plot`` extra). Every figure is drawn on its own Agg
canvas without ``pyplot``, so nothing global (backend, open figures) changes, and a program
that never draws never imports matplotlib.
"""

from __future__ import annotations

from typing import Any


class PlottingUnavailable(RuntimeError):
    """matplotlib is not installed (or too old)."""


class Matplotlib:
    """
    The few matplotlib pieces the figures use.

    :ivar colormaps: ``matplotlib.colormaps``.
    :ivar colors: ``matplotlib.colors``.
    :ivar patches: ``matplotlib.patches``.
    :ivar ScalarMappable: ``matplotlib.cm.ScalarMappable`` (for colour bars).
    :raises PlottingUnavailable: when matplotlib cannot be imported.
    """

    def __init__(self) -> None:
        try:
            from matplotlib import colormaps, colors, patches
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.cm import ScalarMappable
            from matplotlib.figure import Figure
        except ImportError as exc:  # not installed, or older than colormaps (3.5)
            raise PlottingUnavailable(f'plotting needs matplotlib >= 3.6 ({exc}); install it '
                                      f"with 'pip install matplotlib'") from None
        self.colormaps = colormaps
        self.colors = colors
        self.patches = patches
        self.ScalarMappable = ScalarMappable
        self._canvas = FigureCanvasAgg
        self._figure = Figure

    def figure(self, size: tuple[float, float], layout: str = 'constrained') -> Any:
        """
        Return an empty figure on its own Agg canvas.

        :param size: width and height (inches).
        :param layout: matplotlib's layout engine (``'constrained'`` or ``'compressed'``).
        :return: a ``matplotlib.figure.Figure``.
        """
        figure = self._figure(figsize=size, layout=layout)
        self._canvas(figure)
        return figure


def require_matplotlib() -> Matplotlib:
    """
    Load matplotlib, e.g. to check that a plot can be drawn before spending time on a plan.

    :return: the loaded pieces.
    :raises PlottingUnavailable: when matplotlib cannot be imported.
    """
    return Matplotlib()
