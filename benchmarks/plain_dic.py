"""The peer of the whole-command benchmark: a plain per-node image correlation script.

What a user would write with OpenCV alone: read both photos (grey), then for every node of a
40 px grid a ``cv2.matchTemplate(TM_CCOEFF_NORMED)`` of the 40 px patch on the ±16 px window
and a 3-point parabola through the peak, and write ``x, y, u, v, ncc`` with ``numpy.savetxt``.
``bench_dic.py`` times the same per-node function inside one process (method
``matchtemplate``); ``bench_dic_cli.py`` runs this file as a whole process.

    python benchmarks/plain_dic.py REF DEF OUT.csv
"""

import sys

import cv2
import numpy as np

P, S, R = 40, 40, 16


def match_node(ref, dfm, r0, c0, patch=P, search=R):
    """(u, v, ncc) of the patch with top-left pixel (r0, c0): integer peak + parabola."""
    h, w = dfm.shape
    tpl = ref[r0:r0 + patch, c0:c0 + patch]
    y0, x0 = max(r0 - search, 0), max(c0 - search, 0)
    win = dfm[y0:min(r0 + patch + search, h), x0:min(c0 + patch + search, w)]
    cc = cv2.matchTemplate(win, tpl, cv2.TM_CCOEFF_NORMED)
    _, best, _, (x, y) = cv2.minMaxLoc(cc)
    dx = dy = 0.0
    if 0 < x < cc.shape[1] - 1:
        a, b, c = cc[y, x - 1], cc[y, x], cc[y, x + 1]
        dx = 0.5 * (a - c) / (a - 2 * b + c) if a - 2 * b + c < 0 else 0.0
    if 0 < y < cc.shape[0] - 1:
        a, b, c = cc[y - 1, x], cc[y, x], cc[y + 1, x]
        dy = 0.5 * (a - c) / (a - 2 * b + c) if a - 2 * b + c < 0 else 0.0
    return x0 + x + dx - c0, y0 + y + dy - r0, best


def main(argv):
    ref = cv2.imread(argv[0], cv2.IMREAD_GRAYSCALE)
    dfm = cv2.imread(argv[1], cv2.IMREAD_GRAYSCALE)
    h, w = ref.shape
    rows = []
    for r0 in range((h - P) % S // 2, h - P + 1, S):
        for c0 in range((w - P) % S // 2, w - P + 1, S):
            u, v, ncc = match_node(ref, dfm, r0, c0)
            rows.append((c0 + (P - 1) / 2, r0 + (P - 1) / 2, u, v, ncc))
    np.savetxt(argv[2], np.array(rows), delimiter=",", fmt="%.5f", header="x,y,u,v,ncc",
               comments="")


if __name__ == "__main__":
    main(sys.argv[1:])
