"""Piecewise developable approximation of the garment panels (paper Sec. 4.1-4.3).

``Approximation`` precomputes what the iterations share and runs them (``approximate`` and
``approximate_with_history`` are its one-call forms); the steps are public for tests and
tools:
``local_fit`` (Sec. 4.1, Eq. 1), ``transform_triangles`` (Sec. 4.2, Eq. 2) and
``Glue`` / ``glue`` (Sec. 4.3, Eq. 3); ``plot_tradeoff`` draws the developability /
deviation trade-off of ``approximate_with_history`` (needs matplotlib).
"""

from usdgarment.develop.approximate import Approximation, approximate, approximate_with_history
from usdgarment.develop.glue import Glue, glue
from usdgarment.develop.local_fit import LocalFit, local_fit
from usdgarment.develop.tradeoff_plot import plot_tradeoff
from usdgarment.develop.transform import Transformed, transform_triangles

__all__ = [
    "Approximation",
    "Glue",
    "LocalFit",
    "Transformed",
    "approximate",
    "approximate_with_history",
    "glue",
    "local_fit",
    "plot_tradeoff",
    "transform_triangles",
]
