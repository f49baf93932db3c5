"""Image grids of imagined goals, as in the papers: per plan step, the current camera image and
the goal images the sampler imagined for the chosen option and the alternatives, with values."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .fileio import write_with

COLORS = {"chosen": "tab:green", "attempted": "tab:orange", "feasible": "tab:blue", "infeasible": "tab:red",
          "untried": "0.5"}
TILE_PX = 160  # each image is drawn this many pixels wide, upscaled nearest-neighbour from the camera's 64
DPI = 100
GAP_PX = 12  # between tiles
LABEL_PX = 40  # the band above each row's tiles that holds its labels (two lines)
HEADER_PX = 36  # the figure's title band


def upscale(image: np.ndarray, size: int = TILE_PX) -> np.ndarray:
    """The image resized to size x size by nearest neighbour (every camera pixel stays a sharp square)."""
    image = np.asarray(image)
    rows = np.arange(size) * image.shape[0] // size
    cols = np.arange(size) * image.shape[1] // size
    return image[rows][:, cols]


def imagination_grid(world, rows: list[dict], path: str | Path, per_row: int = 8, title: str = "") -> Path:
    """Write a PNG: one row per plan step, the current image, the actual image where the chosen option's
    first sub-action ended (when the row has one), then up to `per_row` imagined goals; each row's labels
    sit in a band above its own tiles. `title` (e.g. a failed search's) heads the legend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not rows:
        raise ValueError("nothing to draw: the search made no proposals")
    cols = 2 + per_row
    row_px = LABEL_PX + TILE_PX + GAP_PX
    width_px = GAP_PX + cols * (TILE_PX + GAP_PX)
    height_px = HEADER_PX + len(rows) * row_px
    fig = plt.figure(figsize=(width_px / DPI, height_px / DPI), dpi=DPI)

    def tile(r: int, c: int, image: np.ndarray, label: str, color: str = "black"):
        left = GAP_PX + c * (TILE_PX + GAP_PX)
        top = HEADER_PX + r * row_px + LABEL_PX  # from the figure's top
        ax = fig.add_axes((left / width_px, 1 - (top + TILE_PX) / height_px, TILE_PX / width_px, TILE_PX / height_px))
        ax.imshow(upscale(image), interpolation="nearest")
        ax.set_xticks([])
        ax.set_yticks([])
        fig.text((left + TILE_PX / 2) / width_px, 1 - (top - 4) / height_px, label, ha="center", va="bottom",
                 fontsize=8, color=color, linespacing=1.1)
        return ax

    for r, row in enumerate(rows):
        tile(r, 0, world.render(row["state"]), f"step {r}\nnow")
        if row.get("actual") is not None:  # what the chosen goal really looked like, beside what was imagined
            status = "attempted" if any(e["status"] == "attempted" for e in row["entries"]) else "chosen"
            tile(r, 1, world.render(row["actual"]), f"step {r}\nactual at the goal", COLORS[status])
        entries = sorted(row["entries"], key=lambda e: (e["status"] not in ("chosen", "attempted"),
                                                        e["status"] == "untried", -e["score"]))[:per_row]
        for c, e in enumerate(entries, start=2):
            img = e["image"] if e["image"] is not None else np.full((64, 64, 3), 200, np.uint8)
            ax = tile(r, c, img, f"{e['action']}\nV={e['score']:.2f} {e['status']}", COLORS[e["status"]])
            for s in ax.spines.values():
                s.set_linewidth(2.5)
                s.set_color(COLORS[e["status"]])
    legend = ("imagined goals (green: chosen, orange: attempted, red: failed verification, blue: feasible, "
              "grey: untried)")
    fig.text(0.5, 1 - 6 / height_px, f"{title}\n{legend}" if title else legend, ha="center", va="top", fontsize=9)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    kind = path.suffix.lstrip(".") or "png"
    write_with(path, lambda f: fig.savefig(f, format=kind, dpi=DPI))  # atomic: a failed write keeps the old grid
    plt.close(fig)
    return path
