"""The drawing's colours (the planners' traces, the seed, the scene) and their conversions."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

RKHS_COLOR = 0xFF7F0E  # orange, as in the paper's figure
CHOMP_COLOR = 0x1F77B4  # blue
SEED_COLOR = 0x8C8C8C  # grey
SCENE_COLOR = 0xC8B89A
SCENE_OPACITY = 0.6
MARKER_SHADE = 0.55  # the support markers: the plan's trace colour, darkened

Color = int | str | Sequence[float]


def color_int(color: Color) -> int:
    """0xRRGGBB from an int, a '#rrggbb' string or an (r, g, b) triple in [0, 1]."""
    if isinstance(color, (int, np.integer)):
        return int(color) & 0xFFFFFF
    if isinstance(color, str):
        return int(color.lstrip("#"), 16) & 0xFFFFFF
    r, g, b = (int(round(255 * float(np.clip(c, 0.0, 1.0)))) for c in list(color)[:3])
    return (r << 16) | (g << 8) | b


def color_hex(color: Color) -> str:
    """'#rrggbb' of a colour (as `color_int` reads it), for HTML and the page's info."""
    return f"#{color_int(color):06x}"


def shade(color: int, factor: float) -> int:
    """A darker (factor < 1) or lighter (factor > 1, towards white) version of a colour."""
    rgb = np.array([(color >> 16) & 255, (color >> 8) & 255, color & 255], dtype=float)
    rgb = rgb * factor if factor <= 1 else rgb + (255 - rgb) * (factor - 1)
    r, g, b = np.clip(np.round(rgb), 0, 255).astype(int)
    return int((r << 16) | (g << 8) | b)


def marker_color(trace_color: int) -> int:
    """The colour of the kernel support markers on a trace of `trace_color`."""
    return shade(trace_color, MARKER_SHADE)
