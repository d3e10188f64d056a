"""The result of a grid correlation: one row per node, statuses instead of removed rows."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ._params import DicParams

__all__ = ["STATUSES", "DicResult", "status_codes"]

#: Node statuses, in code order (``DicResult.status_code`` indexes this tuple):
#:
#: * ``ok`` — measured, NCC ≥ ``ncc_min``, modulus within the percentile;
#: * ``low_ncc`` — measured (u, v kept) but NCC < ``ncc_min`` (or IC-GN did not converge:
#:   then u, v are the parabola estimate of the exhaustive search);
#: * ``percentile`` — ok but the modulus is above the ``percentile`` of the ok moduli;
#: * ``masked`` — the node centre is outside the mask (u, v, ncc, sigma NaN);
#: * ``edge`` — the matched patch leaves the deformed image (by more than half a pixel), or a
#:   poor match whose search range was cut by the image border (NaN);
#: * ``no_texture`` — the reference patch's standard deviation is below ``texture_min`` (NaN);
#: * ``outlier`` — ok but it fails the normalised median test against its grid neighbours
#:   (Westerweel & Scarano 2005; ``DicParams.median_threshold``), u, v kept.
STATUSES = ("ok", "low_ncc", "percentile", "masked", "edge", "no_texture", "outlier")
OK, LOW_NCC, PERCENTILE, MASKED, EDGE, NO_TEXTURE, OUTLIER = range(len(STATUSES))


def status_codes(names) -> np.ndarray:
    """Status names → int8 codes; unknown names raise ``ValueError`` naming them."""
    lookup = {s: i for i, s in enumerate(STATUSES)}
    names = np.asarray(names, dtype=str)
    unknown = sorted(set(names.tolist()) - set(lookup))
    if unknown:
        raise ValueError(f"unknown node status {unknown}; expected one of {STATUSES}")
    return np.array([lookup[s] for s in names.tolist()], dtype=np.int8)


@dataclass
class DicResult:
    """Displacement of every node of an Eulerian grid between two images.

    All arrays are (N,), nodes in row-major grid order (``shape = (rows, cols)``).
    Pixel convention: ``(x, y) = (col, row)``, centre of the top-left pixel at (0, 0).

    Attributes
    ----------
    x, y : ndarray float64
        Node centre in the reference image, px.
    u, v : ndarray float64
        Displacement along +x (right) and +y (down), px. NaN where not measured
        (``masked``, ``edge``, ``no_texture``).
    ncc : ndarray float64
        Zero-normalised cross-correlation of the matched patch (NaN where not measured).
    sigma : ndarray float64
        Estimated 1σ error of the displacement (RMS of the u and v components), px: the
        Gauss–Newton propagation ``s² H⁻¹`` of the grey-level residual, inflated for the
        residual correlation of the pre-smoothing (see :mod:`._icgn`). On DIC Challenge
        Sample 5 it is 1.3× the observed scatter. For the parabola refinement the same
        estimate is evaluated at the parabola's result (it does not include its bias).
    status_code : ndarray int8
        Index into :data:`STATUSES`; :attr:`status` gives the names.
    shape : tuple of int
        Grid ``(rows, cols)``; ``rows * cols == N``.
    params : DicParams or None
        Parameters of the run (None when read back from a file).
    seconds : float
        Wall-clock time of the correlation.
    """

    x: np.ndarray
    y: np.ndarray
    u: np.ndarray
    v: np.ndarray
    ncc: np.ndarray
    sigma: np.ndarray
    status_code: np.ndarray
    shape: tuple
    params: DicParams | None = None
    seconds: float = 0.0
    extra: dict = field(default_factory=dict)

    @property
    def status(self) -> np.ndarray:
        """Status names (N,) as a numpy string array."""
        return np.asarray(STATUSES)[self.status_code]

    @property
    def ok(self) -> np.ndarray:
        """Boolean (N,): status is ``ok``."""
        return self.status_code == OK

    def __len__(self) -> int:
        return int(self.x.size)

    def counts(self) -> dict:
        """Number of nodes per status, every status present (zeros included)."""
        c = np.bincount(self.status_code, minlength=len(STATUSES))
        return {s: int(c[i]) for i, s in enumerate(STATUSES)}

    def median_ncc(self) -> float:
        """Median NCC of the ``ok`` nodes (NaN if there are none)."""
        sel = self.ok & np.isfinite(self.ncc)
        if not sel.any():
            return float("nan")
        v = np.sort(self.ncc[sel])  # (np.median would import numpy.ma: 20 ms for the CLI)
        return float(0.5 * (v[(v.size - 1) // 2] + v[v.size // 2]))

    def summary(self) -> dict:
        """``{"nodes", "ok", "median_ncc", "counts", "seconds"}`` (JSON-able except NaN)."""
        return {
            "nodes": len(self),
            "ok": int(self.ok.sum()),
            "median_ncc": self.median_ncc(),
            "counts": self.counts(),
            "seconds": round(float(self.seconds), 3),
        }

    def magnitude(self) -> np.ndarray:
        """Displacement modulus ``hypot(u, v)`` (N,), px."""
        return np.hypot(self.u, self.v)

    def grid(self, values) -> np.ndarray:
        """Reshape a per-node array (N,) to the grid ``(rows, cols)``."""
        return np.asarray(values).reshape(self.shape)

    def magnitude_grid(self, fill: float = np.nan) -> np.ndarray:
        """Modulus on the grid ``(rows, cols)``, float64, ``fill`` where the status is not ok.

        Cell ``[i, j]`` is the node at ``(x, y) = (x0 + j·spacing, y0 + i·spacing)`` with
        ``(x0, y0) = (x.min(), y.min())``.
        """
        mag = np.where(self.ok, self.magnitude(), fill)
        return mag.reshape(self.shape)

    def to_records(self) -> list:
        """List of dicts with keys ``x, y, u, v, ncc, sigma, status`` (NaN → None)."""
        def val(a):
            return None if not np.isfinite(a) else float(a)

        st = self.status
        return [
            {"x": float(self.x[i]), "y": float(self.y[i]), "u": val(self.u[i]),
             "v": val(self.v[i]), "ncc": val(self.ncc[i]), "sigma": val(self.sigma[i]),
             "status": str(st[i])}
            for i in range(len(self))
        ]
