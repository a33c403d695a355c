"""Image-plane line fitting shared by the detectors' corner refinements.

Both detectors locate a quadrilateral's corners as the intersections of lines fitted to the
boundary points of its four sides (ArUco: sub-pixel edge crossings; HSV: mask contour pixels).
"""

from __future__ import annotations

import numpy as np


def fit_lines(
    points: np.ndarray,
    group: np.ndarray,
    n: int,
    min_points: int = 4,
    outlier_px: float = 0.75,
    passes: int = 1,
) -> tuple[np.ndarray, np.ndarray] | None:
    """Total-least-squares lines of ``n`` point groups at once: (means (n, 2), unit directions (n, 2)).

    ``group[i]`` says which line point ``i`` belongs to. Each of ``passes`` rounds of outlier
    rejection drops the points farther than max(``outlier_px``, 3 RMS) from their line, then refits.
    None when a group has fewer than ``min_points`` points.
    """
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    g = np.asarray(group, dtype=np.intp)
    x, y = pts[:, 0], pts[:, 1]
    w = np.ones(len(pts))
    for _ in range(passes + 1):
        W = np.bincount(g, w, n)
        if (W < min_points).any():
            return None
        mx, my = np.bincount(g, w * x, n) / W, np.bincount(g, w * y, n) / W
        dx, dy = x - mx[g], y - my[g]
        sxx = np.bincount(g, w * dx * dx, n)
        syy = np.bincount(g, w * dy * dy, n)
        sxy = np.bincount(g, w * dx * dy, n)
        theta = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)  # principal axis of each group
        cos, sin = np.cos(theta), np.sin(theta)
        resid = np.abs(dy * cos[g] - dx * sin[g])
        rms = np.sqrt(np.bincount(g, w * resid * resid, n) / W)
        keep = (resid <= np.maximum(outlier_px, 3.0 * rms)[g]).astype(np.float64)
        if np.array_equal(keep, w):
            break
        w = keep
    return np.stack([mx, my], axis=1), np.stack([cos, sin], axis=1)


def intersect_consecutive(points: np.ndarray, directions: np.ndarray) -> np.ndarray | None:
    """Corner k of a polygon = line k-1 x line k, for n lines (point, direction); None if parallel."""
    p = np.asarray(points, dtype=np.float64)
    d = np.asarray(directions, dtype=np.float64)
    p_prev, d_prev = np.roll(p, 1, axis=0), np.roll(d, 1, axis=0)
    # solve p_prev + s d_prev = p + t d for s
    det = d_prev[:, 0] * (-d[:, 1]) - (-d[:, 0]) * d_prev[:, 1]
    if np.any(np.abs(det) < 1e-6):
        return None
    rhs = p - p_prev
    s = (rhs[:, 0] * (-d[:, 1]) - (-d[:, 0]) * rhs[:, 1]) / det
    return p_prev + s[:, None] * d_prev
