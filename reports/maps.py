"""Side-by-side maps: Psi grids as the paper's Fig. 3, images as its Fig. 4.

Top row: the reference and every method on one logarithmic colour scale, from
FLOOR x the reference's 99.5th percentile to the largest 99.5th percentile of
any panel. A linear scale set by the reference's maximum is set by its
fireflies, and the smooth methods then sit near black; the percentiles let a
few fireflies saturate instead. Bottom row: the signed error e = (x - ref) / rms(ref), where
rms(ref) = ||ref|| / sqrt(N); the mean of e^2 over the N elements is then
rel_rms^2 over all elements, so the map shows where the table's RMS comes
from. Under the reference sits its own standard error sqrt(var) / rms(ref) on
the same scale: the noise floor, seen as a map.

Psi grids are drawn with z along the horizontal axis and mirrored about the
axis (r from -r_max to r_max), so the beam looks as in the paper.
"""
from __future__ import annotations

from dataclasses import dataclass

import matplotlib

matplotlib.use("Agg")  # reports never open a window; must precede pyplot
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np
from matplotlib import colors

# Lengths are in the scene's own unit (whatever the user meant by it), so areas are "unit²", not m².
VALUE_UNIT = {"psi": "W / unit² per W of beam power", "image": "W / (unit² sr) per W of beam power"}
VALUE_LABEL = {"psi": f"Ψ, scattered fluence\n[{VALUE_UNIT['psi']}]",
               "image": f"medium radiance\n[{VALUE_UNIT['image']}]"}
UNIT_NOTE = "unit = the scene's length unit"
TOP_PERCENTILE = 99.5  # top of the colour scale: brighter elements (fireflies) saturate
FLOOR = 1e-3           # bottom of the colour scale, relative to the reference's TOP_PERCENTILE


@dataclass
class Panel:
    title: str          # e.g. "proposed (steps=256)"
    values: np.ndarray  # (rows, cols) as stored in the EXR
    std: np.ndarray | None = None  # reference only: sqrt of the ".var" channel
    note: str = ""      # e.g. "rel RMS 0.21"


@dataclass
class Scale:
    log: bool
    vmin: float
    vmax: float
    err_lim: float

    def norm(self):
        if self.log:
            return colors.LogNorm(vmin=self.vmin, vmax=self.vmax, clip=False)
        return colors.Normalize(vmin=self.vmin, vmax=self.vmax)


def choose_scale(ref: np.ndarray, errors: list[np.ndarray], others: list[np.ndarray] = ()) -> Scale:
    """One colour scale for all value panels and one symmetric limit for all error panels.

    The arrays hold only the scored elements (flattened), so an unscored axis spike cannot set the scale.
    Log from FLOOR x the reference's TOP_PERCENTILE to the largest TOP_PERCENTILE of ref and others (the
    methods' values), so a method brighter than the reference is not clipped at the reference's top.
    """
    def top(a):
        pos = a[np.isfinite(a) & (a > 0)]
        return float(np.percentile(pos, TOP_PERCENTILE)) if pos.size else 0.0
    ref_top = top(ref)
    if ref_top > 0:
        vmax = max([ref_top] + [top(o) for o in others])
        log, vmin = True, FLOOR * ref_top
    else:  # no positive reference value: no log scale to anchor
        finite = ref[np.isfinite(ref)]
        log, vmin = False, float(finite.min()) if finite.size else 0.0
        vmax = float(finite.max()) if finite.size and finite.max() > vmin else vmin + 1.0
    mags = [np.abs(e[np.isfinite(e)]) for e in errors]
    mags = np.concatenate(mags) if mags else np.zeros(1)
    lim = float(np.percentile(mags, 99)) if mags.size else 1.0
    if not np.isfinite(lim) or lim <= 0:
        lim = float(mags.max()) if mags.size and mags.max() > 0 else 1.0
    return Scale(log=log, vmin=vmin, vmax=vmax, err_lim=lim)


def rms_of(ref: np.ndarray) -> float:
    """sqrt(mean(ref^2)) over the finite elements; 1 if that is 0 (so maps stay finite)."""
    f = ref[np.isfinite(ref)]
    rms = float(np.sqrt(np.mean(f ** 2))) if f.size else 0.0
    return rms if rms > 0 else 1.0


def signed_error(x: np.ndarray, ref: np.ndarray) -> np.ndarray:
    return (x - ref) / rms_of(ref)


def _psi_view(a: np.ndarray) -> np.ndarray:
    """(nz, nr) grid -> (2 nr, nz) picture: z to the right, r mirrored about the axis."""
    t = a.T
    return np.vstack([t[::-1], t])


def draw(kind: str, panels: list[Panel], path: str, title: str, psi_geom: dict | None = None,
         axis_bins: int = 0) -> Scale:
    """Writes the figure to path (PNG); returns the colour scale used (for the caption)."""
    fig, scale = figure(kind, panels, title, psi_geom, axis_bins)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return scale


def figure(kind: str, panels: list[Panel], title: str, psi_geom: dict | None = None, axis_bins: int = 0):
    """(matplotlib figure, Scale); the caller saves and closes it.

    axis_bins > 0 (Psi only): r bins j < axis_bins are outside the scored region; they do not set the
    colour scales, and dotted lines at r = +-axis_bins * dr mark them on the error maps.
    """
    ref = panels[0]
    errs = [signed_error(p.values, ref.values) for p in panels[1:]]
    ref_noise = ref.std / rms_of(ref.values) if ref.std is not None else None
    scored = np.ones(ref.values.shape, bool)
    if kind == "psi" and axis_bins > 0:
        scored[:, :axis_bins] = False
    scale = choose_scale(ref.values[scored], [a[scored] for a in errs + ([ref_noise] if ref_noise is not None else [])],
                         [p.values[scored] for p in panels[1:]])

    n = len(panels)
    if kind == "psi":
        nz, nr = ref.values.shape
        z_max = float((psi_geom or {}).get("z_max", nz))
        r_max = float((psi_geom or {}).get("r_max", nr))
        extent = [0, z_max, -r_max, r_max]
        excluded_r = axis_bins * r_max / nr if axis_bins > 0 else 0.0
        view = _psi_view
        pw, ph = 3.6, max(1.2, min(3.6, 3.6 * 2 * r_max / z_max)) + 0.6
        xlabel, ylabel = "z along the beam [unit]", "r, mirrored [unit]"
        if not psi_geom:  # no scene.json: bin indices
            xlabel, ylabel = "z bin", "r bin, mirrored"
    else:
        h, w = ref.values.shape
        extent = [0, w, h, 0]
        view = lambda a: a  # noqa: E731
        pw, ph = 3.2, 3.2 * h / w + 0.6
        xlabel, ylabel = "pixel x", "pixel y"

    fig, axes = plt.subplots(2, n, figsize=(pw * n + 1.6, 2 * ph + 0.9), squeeze=False, layout="constrained",
                             sharex=True, sharey=True)
    cmap = plt.get_cmap("inferno").copy()
    cmap.set_under("#000010")
    cmap.set_bad("#404040")
    ecmap = plt.get_cmap("RdBu_r").copy()
    ecmap.set_bad("#404040")
    im_val = im_err = None
    for c, p in enumerate(panels):
        ax = axes[0, c]
        v = view(p.values)
        if scale.log:
            v = np.where(v > 0, v, np.where(np.isnan(v), np.nan, scale.vmin * 0.5))  # <= 0: "under" colour
        im_val = ax.imshow(v, extent=extent, cmap=cmap, norm=scale.norm(), aspect="auto", interpolation="nearest")
        ax.set_title(p.title + (f"\n{p.note}" if p.note else ""), fontsize=9)
        ax.tick_params(labelsize=7)
        if c == 0:
            ax.set_ylabel(ylabel, fontsize=8)
        ax2 = axes[1, c]
        if c == 0:
            if ref_noise is None:
                ax2.text(0.5, 0.5, "reference has no\nvariance channel", ha="center", va="center", fontsize=9,
                         transform=ax2.transAxes)
                ax2.set_xticks([])
                ax2.set_yticks([])
            else:
                im_err = ax2.imshow(view(ref_noise), extent=extent, cmap=ecmap, vmin=-scale.err_lim,
                                    vmax=scale.err_lim, aspect="auto", interpolation="nearest")
            ax2.set_title("reference std. error / rms(ref)\n(noise floor)", fontsize=9)
        else:
            im_err = ax2.imshow(view(errs[c - 1]), extent=extent, cmap=ecmap, vmin=-scale.err_lim,
                                vmax=scale.err_lim, aspect="auto", interpolation="nearest")
            ax2.set_title(f"signed error: {p.title.split(' (')[0]} − ref", fontsize=9)
        if kind == "psi" and axis_bins > 0:
            for y in (-excluded_r, excluded_r):
                ax2.axhline(y, color="#333333", ls=":", lw=0.8)
        ax2.set_xlabel(xlabel, fontsize=8)
        ax2.tick_params(labelsize=7)
        if c == 0:
            ax2.set_ylabel(ylabel, fontsize=8)
    cb = fig.colorbar(im_val, ax=axes[0, :].tolist(), shrink=0.9, pad=0.01, aspect=12, extend="both")
    cb.set_label(VALUE_LABEL[kind] + (", log" if scale.log else "") + f"\n({UNIT_NOTE})", fontsize=8)
    cb.ax.tick_params(labelsize=7)
    if im_err is not None:
        cb2 = fig.colorbar(im_err, ax=axes[1, :].tolist(), shrink=0.9, pad=0.01, aspect=12, extend="both")
        cb2.set_label("(x − ref) / rms(ref)", fontsize=8)
        cb2.ax.tick_params(labelsize=7)
    fig.suptitle(title, fontsize=10)
    return fig, scale
