"""The legend drawn into the scene (meshcat has no screen overlay): a PNG of the traces'
swatches and labels under the plan's status, on a plane facing the camera."""

from __future__ import annotations

import io
from collections.abc import Sequence

import numpy as np

from ..problem import Problem
from ..result import PlanResult
from .camera import CAMERA_FOV
from .geometry import PlaneGeometry, facing, homogeneous
from .meshcat_imports import meshcat, mg

LEGEND_FONT = 28  # px in the legend picture


def plan_status(result: PlanResult) -> str:
    """'success' or 'failed: <status>', the iterations and the planning time."""
    status = "success" if result.success else f"failed: {result.status}"
    return f"{status}, {result.nit} iterations, {result.planning_time * 1e3:.0f} ms"


def status_line(problem: Problem, result: PlanResult | None) -> str:
    """The legend's title: the problem's name and, given a result, its `plan_status`."""
    if result is None:
        return problem.name or "plan"
    return f"{problem.name or 'plan'}: {plan_status(result)}"


def legend_image(entries: Sequence[tuple[str, int, str]], title: str = "") -> bytes:
    """A PNG legend: per entry (label, colour, 'line' or 'dot') a swatch and the label."""
    from PIL import Image, ImageDraw, ImageFont

    font = ImageFont.load_default(size=LEGEND_FONT)
    bold = font
    row, pad, swatch = int(LEGEND_FONT * 1.5), LEGEND_FONT // 2, 2 * LEGEND_FONT
    lines = ([title] if title else []) + [label for label, _, _ in entries]
    text_w = max(int(font.getlength(line)) for line in lines) if lines else 0
    width = pad * 3 + swatch + text_w
    height = pad * 2 + row * len(lines)
    image = Image.new("RGBA", (width, height), (0, 0, 0, 0))
    draw = ImageDraw.Draw(image)
    draw.rounded_rectangle([0, 0, width - 1, height - 1], radius=pad, fill=(255, 255, 255, 215))
    y = pad
    if title:
        draw.text((pad, y + row // 2), title, font=bold, fill=(20, 20, 20, 255), anchor="lm")
        y += row
    for label, color, kind in entries:
        rgb = ((color >> 16) & 255, (color >> 8) & 255, color & 255, 255)
        cy = y + row // 2
        if kind == "dot":
            r = LEGEND_FONT // 3
            cx = pad + swatch // 2
            draw.ellipse([cx - r, cy - r, cx + r, cy + r], fill=rgb)
        else:
            h = max(2, LEGEND_FONT // 4)
            draw.rounded_rectangle([pad, cy - h, pad + swatch, cy + h], radius=h, fill=rgb)
        draw.text((2 * pad + swatch, cy), label, font=font, fill=(20, 20, 20, 255), anchor="lm")
        y += row
    out = io.BytesIO()
    image.save(out, format="PNG")
    return out.getvalue()


def draw_legend(
    vis: meshcat.Visualizer,
    entries: Sequence[tuple[str, int, str]],
    target: np.ndarray,
    eye: np.ndarray,
    title: str = "",
    fov: float = CAMERA_FOV,
    aspect: float = 1.5,
) -> None:
    """The legend as a picture in the scene, at the top left of the initial view, in the
    plane through the target that faces the camera (meshcat has no screen overlay)."""
    png = legend_image(entries, title)
    from PIL import Image

    w_px, h_px = Image.open(io.BytesIO(png)).size
    R = facing(eye - target)
    right, up = R[:, 0], R[:, 1]
    half_h = np.linalg.norm(eye - target) * np.tan(np.radians(fov) / 2)
    height = 0.07 * half_h * (h_px / (LEGEND_FONT * 1.5))  # a row is 7 % of the half height
    width = height * w_px / h_px
    corner = target - 0.95 * aspect * half_h * right + 0.95 * half_h * up
    centre = corner + 0.5 * width * right - 0.5 * height * up
    material = mg.MeshBasicMaterial(map=mg.ImageTexture(mg.PngImage(png)), transparent=True, side=2)
    vis.set_object(PlaneGeometry(width, height), material)
    vis.set_transform(homogeneous(R, centre))
