"""Colormaps as pure numpy (shared by the recorder and the page)."""

import numpy as np

# Viridis at 9 evenly spaced stops (matplotlib's table, sampled).
_VIRIDIS = np.array([
    [68, 1, 84], [71, 44, 122], [59, 81, 139], [44, 113, 142], [33, 144, 141],
    [39, 173, 129], [92, 200, 99], [170, 220, 50], [253, 231, 37],
], float) / 255


def viridis(values: np.ndarray, lo: float | None = None, hi: float | None = None) -> np.ndarray:
    """RGB in [0, 1] for each value, linearly over [lo, hi] (default: the data range)."""
    v = np.asarray(values, float)
    lo = np.nanmin(v) if lo is None else lo
    hi = np.nanmax(v) if hi is None else hi
    t = np.clip((v - lo) / (hi - lo if hi > lo else 1.0), 0, 1) * (len(_VIRIDIS) - 1)
    i = np.minimum(t.astype(int), len(_VIRIDIS) - 2)
    f = (t - i)[..., None]
    return _VIRIDIS[i] * (1 - f) + _VIRIDIS[i + 1] * f


def action_colors(actions: np.ndarray) -> np.ndarray:
    """A diverging color per discrete action: blue for the most negative, white at 0, red for the most positive."""
    a = np.asarray(actions, float).ravel()
    scale = np.abs(a).max() or 1.0
    s = a / scale
    blue, white, red = np.array([0.23, 0.30, 0.75]), np.array([0.95, 0.95, 0.95]), np.array([0.71, 0.02, 0.15])
    neg = white + (blue - white) * np.clip(-s, 0, 1)[:, None]
    pos = white + (red - white) * np.clip(s, 0, 1)[:, None]
    return np.where((s < 0)[:, None], neg, pos)


def to_uint8(rgb: np.ndarray) -> np.ndarray:
    """RGB in [0, 1] as 8-bit values (clipped, rounded)."""
    return np.round(np.clip(rgb, 0, 1) * 255).astype(np.uint8)


def image_of(grid_values: np.ndarray) -> np.ndarray:
    """A (n0, n1) array over (state 0, state 1) as an image: state 0 to the right, state 1 up."""
    return np.ascontiguousarray(np.asarray(grid_values).T[::-1])
