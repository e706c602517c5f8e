"""Plane polygons as (n, 2) arrays of vertices [m]: area and moments, rotation, point tests, distances and the
clip at a water level. Pure numpy; the leaf of the scene package."""

from __future__ import annotations

import math

import numpy as np


def polygon_area(poly: np.ndarray) -> float:
    """Signed area (positive anticlockwise)."""
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def polygon_moments(poly: np.ndarray) -> tuple[float, np.ndarray, float]:
    """Area, centroid and polar second moment of area about the centroid, of a simple polygon."""
    x, y = poly[:, 0], poly[:, 1]
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    cross = x * y1 - x1 * y
    area = 0.5 * cross.sum()
    cx = ((x + x1) * cross).sum() / (6 * area)
    cy = ((y + y1) * cross).sum() / (6 * area)
    ixx = ((y * y + y * y1 + y1 * y1) * cross).sum() / 12  # about the origin
    iyy = ((x * x + x * x1 + x1 * x1) * cross).sum() / 12
    polar = ixx + iyy - area * (cx * cx + cy * cy)
    if area < 0:
        area, polar = -area, -polar
    return float(area), np.array([cx, cy]), float(polar)


def rotate(points: np.ndarray, angle: float) -> np.ndarray:
    """Points (n, 2) turned by `angle` [rad] about the origin, anticlockwise."""
    c, s = math.cos(angle), math.sin(angle)
    return np.stack([c * points[:, 0] - s * points[:, 1], s * points[:, 0] + c * points[:, 1]], axis=1)


def inside_polygon(px: np.ndarray, py: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Even-odd rule for points (px, py) against a closed polygon."""
    inside = np.zeros(px.shape, dtype=bool)
    n = len(polygon)
    for k in range(n):
        (x1, y1), (x2, y2) = polygon[k], polygon[(k + 1) % n]
        crosses = (y1 > py) != (y2 > py)
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = x1 + (py - y1) * (x2 - x1) / (y2 - y1)
        inside ^= crosses & (px < xc)
    return inside


def distance_to_outline(px: np.ndarray, py: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Distance of points to the polygon's edges."""
    d = np.full(px.shape, np.inf)
    for k in range(len(poly)):
        a, b = poly[k], poly[(k + 1) % len(poly)]
        ab = b - a
        t = np.clip(((px - a[0]) * ab[0] + (py - a[1]) * ab[1]) / max(ab @ ab, 1e-300), 0.0, 1.0)
        d = np.minimum(d, np.hypot(px - a[0] - t * ab[0], py - a[1] - t * ab[1]))
    return d


def clip_below(poly: np.ndarray, level: float) -> np.ndarray:
    """The part of a polygon below y = level (Sutherland-Hodgman against one half-plane)."""
    out = []
    n = len(poly)
    for k in range(n):
        a, b = poly[k], poly[(k + 1) % n]
        a_in, b_in = a[1] <= level, b[1] <= level
        if a_in:
            out.append(a)
        if a_in != b_in:
            t = (level - a[1]) / (b[1] - a[1])
            out.append(a + t * (b - a))
    return np.array(out)
