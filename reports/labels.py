"""Budget labels at plotted points that overlap neither each other nor a marker.

Hand-written collision avoidance (no new dependency): the figure is drawn once
so the constrained layout fixes every axes' position, then each label tries a
few offsets around its point and takes the first whose box is free; a label
with no free place is left out (the table has every budget). Markers and
drawn lines are obstacles too; error bars are not (a label beside a bar
still reads). Labels are kept
out of the layout, so the second draw (savefig) puts the axes where the
first one did.
"""
from __future__ import annotations

import numpy as np

# (dx, dy) in points with the alignment that keeps the box on that side: right of the point first (error bars
# are vertical, so beside the point is usually free), then the diagonals, then above and below.
OFFSETS = ((6, 0, "left", "center"), (-6, 0, "right", "center"), (5, 5, "left", "bottom"), (5, -5, "left", "top"),
           (-5, 5, "right", "bottom"), (-5, -5, "right", "top"), (0, 6, "center", "bottom"),
           (0, -6, "center", "top"))
PAD = 1.0   # pixels kept free around every box
STEP = 3.0  # pixels between the samples of a line that labels keep clear of


def _obstacles(ax, fig) -> list[tuple]:
    """Boxes (x0, y0, x1, y1) in display pixels of every marker and every stretch of drawn line in ax (curves,
    the noise floor), so a label sits on neither."""
    boxes = []
    px = fig.dpi / 72.0
    for ln in ax.get_lines():
        xy = np.asarray(ln.get_xydata(), float)
        if not ln.get_visible() or not len(xy):
            continue
        d = ln.get_transform().transform(xy)
        d = d[np.all(np.isfinite(d), axis=1)]
        if ln.get_marker() not in (None, "None", "", " "):
            r = ln.get_markersize() * px / 2 + PAD
            boxes += [(x - r, y - r, x + r, y + r) for x, y in d]
        if ln.get_linestyle() not in ("None", "", " ") and len(d) > 1:
            r = ln.get_linewidth() * px / 2 + PAD
            for (x0, y0), (x1, y1) in zip(d[:-1], d[1:]):
                n = max(2, int(np.hypot(x1 - x0, y1 - y0) / STEP) + 1)
                for t in np.linspace(0.0, 1.0, n):
                    x, y = x0 + t * (x1 - x0), y0 + t * (y1 - y0)
                    boxes.append((x - r, y - r, x + r, y + r))
    return boxes


def _free(box, taken: list[tuple]) -> bool:
    if not taken:
        return True
    a = np.asarray(taken)
    hit = (a[:, 0] < box.x1) & (a[:, 2] > box.x0) & (a[:, 1] < box.y1) & (a[:, 3] > box.y0)
    return not hit.any()


def place(fig, items, fontsize: float = 6) -> list:
    """items: [(ax, x, y, text, color)] in priority order. Returns the Text artists placed."""
    if not items:
        return []
    fig.canvas.draw()  # layout and limits final before any box is measured
    renderer = fig.canvas.get_renderer()
    taken: dict = {}  # ax -> boxes of markers and placed labels
    placed = []
    for ax, x, y, text, color in items:
        if ax not in taken:
            taken[ax] = _obstacles(ax, fig)
        frame = ax.get_window_extent(renderer)
        t = ax.annotate(text, (x, y), xytext=OFFSETS[0][:2], textcoords="offset points", fontsize=fontsize,
                        color=color, annotation_clip=False)
        t.set_in_layout(False)
        for dx, dy, ha, va in OFFSETS:
            t.xyann = (dx, dy)
            t.set_ha(ha)
            t.set_va(va)
            box = t.get_window_extent(renderer).padded(PAD)
            inside = (box.x0 >= frame.x0 and box.x1 <= frame.x1 and box.y0 >= frame.y0 and box.y1 <= frame.y1)
            if inside and _free(box, taken[ax]):
                taken[ax].append((box.x0, box.y0, box.x1, box.y1))
                placed.append(t)
                break
        else:
            t.remove()
    return placed
