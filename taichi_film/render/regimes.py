"""The regime map, its thumbnails and the window of f_max, drawn from the numbers that
taichi_film.studies.regimes lays out (``map_data``, ``thumbnail_data``, ``window_data``):
this module only draws."""
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Rectangle

__all__ = ["CLASS_COLOURS", "SHORT", "map_figure", "thumbnail_figure", "window_figure"]

#: a colour per class, in the order of taichi_film.analysis.morphology.MORPHOLOGIES
CLASS_COLOURS = {"no_growth": "#bdbdbd", "halted_blister": "#d9b26f", "growing_blister": "#f7e08a",
                 "single_cord": "#d7301f",
                 "branching_network": "#fd8d3c", "polygonal_network": "#41ab5d", "almost_complete": "#2b8cbe"}
SHORT = {"no_growth": "none", "halted_blister": "halt", "growing_blister": "grow", "single_cord": "cord",
         "branching_network": "branch", "polygonal_network": "poly", "almost_complete": "full"}


def _legend_handles(data) -> list:
    handles = [Patch(color=CLASS_COLOURS[c], label=c.replace("_", " ")) for c in data["present"]]
    if data["threshold"]:  # the paper's cases and boundaries are its law's
        handles.append(Line2D([], [], marker="*", ls="", mfc="w", mec="k", ms=12,
                                  label="paper's case (fill: paper's class)"))
    handles.append(Line2D([], [], color="k", lw=2, label="measured boundary" + (
        " (most seeds' class; a cell's colours: its seeds' classes)" if data["several_seeds"] else "")))
    if data["threshold"]:
        handles.append(Line2D([], [], color="k", lw=1.2, ls="--", label="paper's boundary"))
    return handles


def map_figure(data: dict, path, title: str = "") -> None:
    """The regime map of ``map_data``: a row per line (k_h, end time, Gamma), a cell per
    point coloured by its seeds' classes, black lines at the boundaries, the paper's cases
    as stars coloured by the class the paper reports, its boundaries dashed."""
    eps, step, labels = data["eps"], data["step"], data["labels"]
    fig = Figure(figsize=(11, 1.3 + (1.1 if data["all_threshold"] else 0.75) * len(labels)))
    ax = fig.subplots()
    for e, y, shares, label, seeds in data["cells"]:  # a cell: its classes side by side, as wide as their shares
        left = e - step / 2
        for cls, share in shares.items():
            ax.add_patch(Rectangle((left, y - 0.45), step * share, 0.9, color=CLASS_COLOURS[cls], lw=0))
            left += step * share
        ax.text(e, y - 0.3, label, ha="center", va="center", fontsize=6 if seeds == 1 else 5)
    for e, y in data["boundaries"]:
        ax.plot([e] * 2, [y - 0.47, y + 0.47], color="k", lw=2)
    for name, e, y, cls in data["stars"]:
        ax.scatter([e], [y + 0.18], marker="*", s=260, c=CLASS_COLOURS[cls], edgecolors="k", linewidths=1.0, zorder=4)
        ax.annotate(name, (e, y + 0.18), xytext=(0, 9), textcoords="offset points", ha="center", fontsize=7)
    for e, y in data["paper_boundaries"]:
        ax.plot([e] * 2, [y - 0.47, y + 0.47], color="k", lw=1.2, ls="--")
    ax.set_xlim(eps[0] - step / 2, eps[-1] + step / 2)
    ax.set_ylim(-0.5, len(labels) - 0.5)
    ax.set_yticks(range(len(labels)), labels)
    ax.set_xlabel(r"mismatch strain $\varepsilon$")
    ax.set_ylabel(r"substrate spring $k_h$ (end time $\tau$)")
    ax.legend(handles=_legend_handles(data), fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5), frameon=False)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def thumbnail_figure(data: dict, path, title: str = "") -> None:
    """Final states of ``thumbnail_data``: a row per line, a column per eps, each image
    labelled with its class."""
    rows, eps = data["rows"], data["eps"]
    fig = Figure(figsize=(1.25 * len(eps), 1.35 * len(rows) + 0.4))
    axes = fig.subplots(len(rows), len(eps), squeeze=False)
    for i, (label, cells) in enumerate(rows):
        for j, e in enumerate(eps):
            ax = axes[i, j]
            ax.set_xticks([])
            ax.set_yticks([])
            if cells[j] is not None:
                image, cls = cells[j]
                ax.imshow(image, interpolation="nearest")
                ax.set_xlabel(SHORT.get(cls, cls), fontsize=7, color=CLASS_COLOURS.get(cls, "k"), labelpad=1)
            else:
                ax.axis("off")
            if i == 0:
                ax.set_title(f"$\\varepsilon$={e:g}", fontsize=7)
            if j == 0:
                ax.set_ylabel(label, fontsize=7)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def window_figure(data: dict, path, title: str = "") -> None:
    """The window of ``window_data``: a row per statement, a cell per factor c coloured by
    the classes found, a tick where the statement holds and a cross where it fails; the
    window boxed."""
    ticks, labels = data["ticks"], data["labels"]
    fig = Figure(figsize=(1.6 + 0.95 * len(ticks), 1.0 + 0.55 * len(labels)))
    ax = fig.subplots()
    for x, y, shares, held, members, fraction in data["cells"]:
        left = x - 0.46
        for cls, share in shares.items():
            ax.add_patch(Rectangle((left, y - 0.42), 0.92 * share, 0.84, color=CLASS_COLOURS[cls], lw=0))
            left += 0.92 * share
        mark = ("\u2713" if held == members else "\u2717") + ("" if members == 1 else f" {held}/{members}")
        ax.text(x, y + 0.12, mark, ha="center", va="center", fontsize=12 if members == 1 else 9,
                color="k" if held == members else "#b00000")
        ax.text(x, y - 0.22, f"{fraction:.3f}", ha="center", va="center", fontsize=6)
    if data["window"] is not None:
        lo, hi = data["window"]
        ax.add_patch(Rectangle((lo - 0.5, -0.5), hi - lo + 1, len(labels), fill=False, lw=2.5, ec="k"))
    ax.set_xlim(-0.5, len(ticks) - 0.5)
    ax.set_ylim(-0.5, len(labels) - 0.5)
    ax.set_xticks(range(len(ticks)), ticks, fontsize=7)
    ax.set_yticks(range(len(labels)), labels[::-1], fontsize=7)
    ax.set_xlabel("factor c (second line: f_max = c x 0.03)")
    ax.legend(handles=[Patch(color=CLASS_COLOURS[c], label=c.replace("_", " ")) for c in data["present"]], fontsize=7,
              loc="center left", bbox_to_anchor=(1.01, 0.5), frameon=False)
    ax.set_title(title + data["window_note"], fontsize=8, wrap=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
