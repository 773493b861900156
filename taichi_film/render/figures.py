"""Stills with a colour bar and the tau label, the four-panel figure, the metrics plot.

Everything draws with matplotlib's Agg backend on figures of its own (no pyplot
state), from NumPy images made by :mod:`taichi_film.render.colour`.
"""
from __future__ import annotations

from dataclasses import dataclass

from pathlib import Path
from typing import Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.figure import Figure

__all__ = ["StillRenderer", "panel_figure", "metrics_figure", "stripe_figure", "ensemble_figure", "write_png"]


@dataclass(frozen=True)
class PhysicalScale:
    """Maps in physical units (a film given as a material): ``l0`` metres per lattice
    constant and the periodic ``box`` in l0; axes in micrometres, heights in nanometres."""

    l0: float
    box: tuple

    @property
    def extent(self) -> tuple:
        """(left, right, bottom, top) of the map in micrometres."""
        return (0.0, self.box[0] * self.l0 * 1e6, 0.0, self.box[1] * self.l0 * 1e6)

    def heights(self, z_range) -> tuple:
        """The colour scale's range in nanometres."""
        return (z_range[0] * self.l0 * 1e9, z_range[1] * self.l0 * 1e9)


def _colour_scale(z_range, scale):
    """(range, label) of the colour bar: l0, or nm with a physical scale."""
    return (scale.heights(z_range), "height (nm)") if scale is not None else (z_range, "height (l$_0$)")


def write_png(path: Path, rgb: np.ndarray) -> None:
    """A PNG written fast (zlib level 1: ~3x faster than the default, ~20 % larger)."""
    from PIL import Image

    Image.fromarray(np.ascontiguousarray(rgb)).save(path, compress_level=1)


def _even(rgb: np.ndarray) -> np.ndarray:
    h, w = rgb.shape[:2]
    return rgb[: h - h % 2, : w - w % 2]


class StillRenderer:
    """A frame: the height map, a colour bar of height (l0) and a tau label.

    The colour bar, frame and title are drawn once with matplotlib; each frame then
    pastes the map into that background pixel for pixel and writes the label with
    Pillow (matplotlib's DejaVu Sans), which is ~10x faster than drawing a figure.
    ``render(rgb, tau)`` returns the frame as an RGB array of even size.
    """

    def __init__(self, image_shape: tuple[int, int], z_range, cmap="viridis", title: str = "",
                 dpi: int = 100, scale: PhysicalScale | None = None):
        from matplotlib import font_manager
        from PIL import ImageFont

        h, w = image_shape
        left, bottom = (60, 50) if scale is not None else (40, 30)  # room for the axes in micrometres
        W, H = w + 150 + left, h + 40 + bottom
        W, H = W + W % 2, H + H % 2
        fig = Figure(figsize=(W / dpi, H / dpi), dpi=dpi)
        FigureCanvasAgg(fig)
        self._x0, self._y0 = left, H - bottom - h   # top-left pixel of the map
        ax = fig.add_axes([self._x0 / W, bottom / H, w / W, h / H])
        if scale is None:
            ax.set_xticks([])
            ax.set_yticks([])
        else:
            ax.set_xlim(*scale.extent[:2])
            ax.set_ylim(*scale.extent[2:])
            ax.set_xlabel("x (\u00b5m)", fontsize=9)
            ax.set_ylabel("y (\u00b5m)", fontsize=9)
            ax.tick_params(labelsize=8)
        cax = fig.add_axes([(left + w + 20) / W, bottom / H, 18 / W, h / H])
        colours, label = _colour_scale(z_range, scale)
        fig.colorbar(ScalarMappable(Normalize(*colours), cmap), cax=cax, label=label)
        fig.canvas.draw()
        self._background = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
        self._shape = (h, w)
        self.title = title
        self._font = ImageFont.truetype(font_manager.findfont("DejaVu Sans"), 15)

    def render(self, rgb: np.ndarray, tau: float) -> np.ndarray:
        from PIL import Image, ImageDraw

        if rgb.shape[:2] != self._shape:
            raise ValueError(f"image of shape {rgb.shape[:2]} does not fit this still's {self._shape}")
        frame = self._background.copy()
        h, w = self._shape
        frame[self._y0:self._y0 + h, self._x0:self._x0 + w] = rgb[..., :3]
        image = Image.fromarray(frame)
        label = f"{self.title}   \u03c4 = {tau:,.0f}".strip()
        ImageDraw.Draw(image).text((self._x0, self._y0 - 24), label, fill=(0, 0, 0), font=self._font)
        return np.asarray(image)


def panel_figure(images: Sequence[np.ndarray], taus: Sequence[float], z_range, cmap, path: Path,
                 title: str = "", scale: PhysicalScale | None = None) -> None:
    """The paper's figure layout: four height maps (a)-(d) at the snapshot times, in a
    2 x 2 grid with one colour bar (with ``scale``: axes in micrometres, heights in nm)."""
    n = len(images)
    cols = 2 if n > 1 else 1
    rows = -(-n // cols)
    h, w = images[0].shape[:2]
    inch = 4.0 / w  # inches per pixel
    fig = Figure(figsize=(cols * w * inch + 1.3, rows * h * inch + 0.6), dpi=110)
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(rows, cols, left=0.02 if scale is None else 0.1, right=0.86,
                            bottom=0.02 if scale is None else 0.08, top=0.92 if title else 0.97,
                            wspace=0.04, hspace=0.12)
    for k, (rgb, tau) in enumerate(zip(images, taus)):
        ax = fig.add_subplot(grid[k // cols, k % cols])
        if scale is None:
            ax.imshow(rgb, interpolation="nearest")
            ax.set_xticks([])
            ax.set_yticks([])
        else:
            ax.imshow(rgb, interpolation="nearest", extent=scale.extent)
            last_row, first_col = k // cols == rows - 1, k % cols == 0
            ax.tick_params(labelsize=7, labelbottom=last_row, labelleft=first_col)
            if last_row:
                ax.set_xlabel("x (\u00b5m)", fontsize=8)
            if first_col:
                ax.set_ylabel("y (\u00b5m)", fontsize=8)
        ax.set_title(f"({chr(97 + k)})  $\\tau$ = {tau:,.0f}", fontsize=10, loc="left")
    cax = fig.add_axes([0.89, 0.1, 0.025, 0.75])
    colours, label = _colour_scale(z_range, scale)
    fig.colorbar(ScalarMappable(Normalize(*colours), cmap), cax=cax, label=label)
    if title:
        fig.suptitle(title, fontsize=11)
    fig.savefig(path)


def metrics_figure(rows: Sequence[dict], path: Path, title: str = "") -> None:
    """Delaminated fraction (and the share of rows updated, where the rows give it),
    clusters and islands, and energy against tau."""
    tau = np.array([r["tau"] for r in rows])
    fig = Figure(figsize=(7, 6.5), dpi=100)
    FigureCanvasAgg(fig)
    axes = fig.subplots(3, 1, sharex=True)
    axes[0].plot(tau, [r["delaminated_fraction"] for r in rows], label="delaminated fraction")
    axes[0].plot(tau, [r["largest_cluster_fraction"] for r in rows], "--", label="largest detached cluster")
    axes[0].set_ylabel("fraction of nodes")
    axes[0].legend(fontsize=8, loc="upper left")
    if rows and "active_fraction" in rows[0]:  # on its own scale: it is ~1 where the fraction is ~0.01
        share = axes[0].twinx()
        share.plot(tau, [r["active_fraction"] for r in rows], ":", color="0.5", lw=1)
        share.set_ylim(0, 1.05)
        share.set_ylabel("rows updated (not at rest)", color="0.4", fontsize=8)
        share.tick_params(axis="y", colors="0.4", labelsize=8)
    axes[1].plot(tau, [r["detached_clusters"] for r in rows], label="detached clusters")
    axes[1].plot(tau, [r["attached_islands"] for r in rows], label="attached islands")
    axes[1].set_ylabel("count")
    axes[1].legend(fontsize=8)
    axes[2].plot(tau, [r["energy"] for r in rows])
    axes[2].set_ylabel("energy H")
    axes[2].set_xlabel(r"$\tau$")
    for ax in axes:
        ax.grid(alpha=0.3)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path)


def stripe_figure(images: Sequence[np.ndarray], labels: Sequence[str], z_range, cmap, path: Path,
                  title: str = "") -> None:
    """Stripe height maps stacked top to bottom, (a) to (e), with one colour bar."""
    h, w = images[0].shape[:2]
    width = 9.0
    panel = width * 0.85 * h / w
    fig = Figure(figsize=(width, len(images) * (panel + 0.35) + 0.5), dpi=110)
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(len(images), 1, left=0.02, right=0.87, bottom=0.02, top=0.93, hspace=0.45)
    for k, (rgb, label) in enumerate(zip(images, labels)):
        ax = fig.add_subplot(grid[k, 0])
        ax.imshow(rgb, interpolation="nearest")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(label, fontsize=9, loc="left")
    cax = fig.add_axes([0.9, 0.1, 0.02, 0.75])
    fig.colorbar(ScalarMappable(Normalize(*z_range), cmap), cax=cax, label="height (l$_0$)")
    if title:
        fig.suptitle(title, fontsize=11)
    fig.savefig(path)


def ensemble_figure(rows: Sequence[dict], summary: Sequence[dict], measures: Sequence[str], path: Path,
                    title: str = "") -> None:
    """An ensemble over seeds: per measure the value of each seed (dots), the mean (line)
    and its 95 % interval (band), from ``summary`` (rows with measure, n, mean, lo, hi);
    the last panel the share of each class."""
    by_name = {s["measure"]: s for s in summary}
    shown = [m for m in measures if by_name.get(m, {}).get("n")]
    cols = 4
    nrows = (len(shown) + 1 + cols - 1) // cols
    fig = Figure(figsize=(3.0 * cols, 2.2 * nrows + 0.5), dpi=100)
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, cols, squeeze=False).ravel()
    seeds = np.array([r["random_seed"] for r in rows])
    for ax, name in zip(axes, shown):
        s = by_name[name]
        values = np.array([float(r.get(name, np.nan)) for r in rows])
        ax.plot(seeds, values, "o", ms=4, color="C0")
        ax.axhline(s["mean"], color="k", lw=1)
        if np.isfinite(s.get("lo", np.nan)):
            ax.axhspan(s["lo"], s["hi"], color="C0", alpha=0.2, lw=0)
        ax.set_title(f"{name.replace('_', ' ')} (n = {s['n']})", fontsize=8)
        ax.tick_params(labelsize=7)
        if seeds.size <= 12:  # the seeds themselves, not fractions between them
            ax.set_xticks(seeds)
        ax.set_xlabel("random seed", fontsize=7)
    classes = [s for s in summary if str(s["measure"]).startswith("class: ")]
    ax = axes[len(shown)]
    ax.barh([c["measure"][7:].replace("_", " ") for c in classes], [c["mean"] for c in classes], color="C1")
    ax.set_xlim(0, 1)
    ax.set_title("share of seeds per class", fontsize=8)
    ax.tick_params(labelsize=7)
    for ax in axes[len(shown) + 1:]:
        ax.axis("off")
    if title:
        fig.suptitle(title + " (line: mean; band: 95 % interval of the mean)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
