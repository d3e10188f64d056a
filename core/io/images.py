"""Reading photos into arrays (OpenCV), with errors that name the file."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import InputError

__all__ = ["read_grey", "read_image", "to_grey"]


_LUMA_BGR = np.array([0.114, 0.587, 0.299], np.float32)  # ITU-R BT.601, as OpenCV's BGR2GRAY
_ROWS = 256  # rows converted at a time: bounds the float temporaries of a colour image


def to_grey(img: np.ndarray) -> np.ndarray:
    """Colour (H, W, 3|4, BGR[A] as OpenCV reads) or grey (H, W) → float32 grey (H, W).

    Values keep their original scale (0–255 for 8-bit, 0–65535 for 16-bit): NCC is scale-free.
    The result is one new float32 array (or ``img`` itself when it is already contiguous
    float32 grey); a colour image is converted a band of rows at a time, without float64
    copies of the whole photo.
    """
    a = np.asarray(img)
    if a.ndim == 3:
        if a.shape[2] == 1:
            a = a[:, :, 0]
        elif a.shape[2] in (3, 4):
            out = np.empty(a.shape[:2], np.float32)
            for r0 in range(0, a.shape[0], _ROWS):
                np.matmul(a[r0:r0 + _ROWS, :, :3], _LUMA_BGR, out=out[r0:r0 + _ROWS],
                          casting="unsafe")
            return out
        else:
            raise InputError(f"image has {a.shape[2]} channels; expected 1, 3 or 4")
    elif a.ndim != 2:
        raise InputError(f"image must be 2-D (grey) or 3-D (colour), got shape {a.shape}")
    return np.ascontiguousarray(a, dtype=np.float32)


def read_grey(path) -> tuple[np.ndarray, float]:
    """Decode an image file once into what the correlation works on.

    Returns
    -------
    grey : ndarray (H, W) uint8 or float32
        An 8-bit grey file as decoded (no copy); anything else :func:`to_grey` of the file's
        pixels (float32, original scale).
    scale : float
        257 for a 16-bit file, else 1: the factor that maps 8-bit grey-level thresholds to the
        file's scale.

    Raises
    ------
    InputError
        If the file is missing or cannot be decoded.
    """
    img = read_image(path, grey=False)
    if img.dtype == np.bool_ or not (np.issubdtype(img.dtype, np.integer)
                                      or np.issubdtype(img.dtype, np.floating)):
        raise InputError(f"{path}: pixels of type {img.dtype}; expected 8/16-bit or float")
    scale = 257.0 if img.dtype == np.uint16 else 1.0
    if img.dtype == np.uint8 and img.ndim == 2:
        return img, scale
    return to_grey(img), scale


def read_image(path, grey: bool = True) -> np.ndarray:
    """Read an 8/16-bit grey or colour image file.

    Parameters
    ----------
    path : str or Path
        Any format OpenCV reads (JPEG, PNG, TIFF…).
    grey : bool
        Return float32 grey (H, W) if True, else the array as stored (BGR order for colour).

    Raises
    ------
    InputError
        If the file is missing or cannot be decoded.
    """
    import cv2

    p = Path(path)
    if not p.is_file():
        raise InputError(f"image not found: {p}")
    data = np.fromfile(str(p), dtype=np.uint8)  # handles non-ASCII paths, unlike cv2.imread
    img = cv2.imdecode(data, cv2.IMREAD_UNCHANGED) if data.size else None
    if img is None:
        raise InputError(f"cannot decode image {p} (corrupt or unsupported format)")
    return to_grey(img) if grey else img
