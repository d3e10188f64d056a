"""Known-truth scenes for the stabilisation tests: an analytic texture seen by a turning camera.

The texture is a sum of random plane waves (band-limited, 1/f amplitudes), evaluated exactly at
any real position, so the "later" photo of a camera turned by ``R`` is rendered without
interpolation error: later pixel ``p'`` shows the texture at ``H⁻¹ p'`` with ``H = K R K⁻¹``
(as the site renderer's shake, core/synthetic/_render.py ``Scene._shake``: a pixel of the
turned camera sees the ray ``Rᵀ q`` of the steady one).
"""

from __future__ import annotations

import numpy as np

W, H = 480, 320
F_PX = 800.0
K = np.array([[F_PX, 0.0, 241.3], [0.0, F_PX, 158.7], [0.0, 0.0, 1.0]])


def rotation(rx_deg, ry_deg, rz_deg) -> np.ndarray:
    import cv2

    return cv2.Rodrigues(np.radians([rx_deg, ry_deg, rz_deg]))[0]


class Texture:
    """``value(x, y)``: grey levels 0–255 of a smooth random texture (float64)."""

    def __init__(self, seed: int = 0, waves: int = 160):
        rng = np.random.default_rng(seed)
        f = rng.uniform(0.012, 0.16, waves)  # cycles/px: well below Nyquist
        ang = rng.uniform(0, 2 * np.pi, waves)
        self.fx, self.fy = f * np.cos(ang), f * np.sin(ang)
        self.phase = rng.uniform(0, 2 * np.pi, waves)
        amp = 1.0 / f
        self.amp = amp * (55.0 / np.sqrt(0.5 * np.sum(amp ** 2)))

    def value(self, x, y, block: int = 4096) -> np.ndarray:
        x = np.asarray(x, np.float64).ravel()
        y = np.asarray(y, np.float64).ravel()
        out = np.empty(x.size)
        for i in range(0, x.size, block):
            xs, ys = x[i:i + block, None], y[i:i + block, None]
            arg = 2 * np.pi * (xs * self.fx + ys * self.fy) + self.phase
            out[i:i + block] = 128.0 + np.cos(arg) @ self.amp
        return out


def render(texture: Texture, Hm: np.ndarray | None = None, ground=None,
           shape=(H, W)) -> np.ndarray:
    """uint8 photo of the texture: pixel ``p`` shows the texture at ``H⁻¹ p`` (identity
    when ``Hm`` is None); ``ground(x, y) -> (dx, dy)`` moves the ground itself (px of the
    reference) before the camera turns."""
    h, w = shape
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float64)
    x, y = xx.ravel(), yy.ravel()
    if Hm is not None:
        Hi = np.linalg.inv(Hm)
        wq = Hi[2, 0] * x + Hi[2, 1] * y + Hi[2, 2]
        x, y = ((Hi[0, 0] * x + Hi[0, 1] * y + Hi[0, 2]) / wq,
                (Hi[1, 0] * x + Hi[1, 1] * y + Hi[1, 2]) / wq)
    if ground is not None:  # the material now at x came from x − d (d small and smooth)
        dx, dy = ground(x, y)
        x, y = x - dx, y - dy
    img = texture.value(x, y).reshape(h, w)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)
