"""Image correlation (DIC) on an Eulerian grid (paper §2.2 and §3.3).

A regular grid of square patches of the reference image is searched in the deformed image by
zero-normalised cross-correlation (ZNCC), then refined to sub-pixel by inverse-compositional
Gauss–Newton (no pixel locking) or, for comparison, by a 3-point parabola on the NCC peak.
Nodes are never removed: each gets a status (``ok``, ``low_ncc``, ``percentile``, ``masked``,
``edge``, ``no_texture``, ``outlier``).

Pixel convention (DESIGN §3): arrays ``[row, col]``; points ``(x, y) = (col, row)``; centre of the
top-left pixel at (0, 0); ``u`` along +x (right), ``v`` along +y (down), in px.

Example
-------
>>> from diphorm.core.dic import DicParams, match_grid
>>> result = match_grid(ref, dfm, DicParams(patch=40, spacing=40, search=16))  # doctest: +SKIP
>>> result.counts(), result.magnitude_grid().shape                             # doctest: +SKIP
"""

from ._match import apply_filters, grid_layout, match_files, match_grid, median_test
from ._params import REFINE_METHODS, SHAPES, SIMILARITIES, DicParams
from ._result import STATUSES, DicResult, status_codes

__all__ = [
    "REFINE_METHODS",
    "SHAPES",
    "SIMILARITIES",
    "STATUSES",
    "DicParams",
    "DicResult",
    "apply_filters",
    "grid_layout",
    "match_files",
    "match_grid",
    "median_test",
    "status_codes",
]
