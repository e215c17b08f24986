# %% [markdown]
# # beamshaft from Python: render, score, plot
#
# A notebook-style script (cells start with `# %%`; VS Code, Jupytext and
# Spyder run them as cells, `python examples/python_quickstart.py` runs it
# whole). It loads scenes/paper_like.json at a small size, renders the
# proposed narrow-beam method and a short path-tracer reference, scores the
# one against the other with compare's metrics, and plots image, reference
# and error. Install first: `pip install .[report]` (README, "Python").
# Set BEAMSHAFT_EXAMPLE_OUT to a folder to save the figure there instead of
# showing it.

# %%
import os
import pathlib

import matplotlib
import numpy as np

import beamshaft as bs

here = pathlib.Path(__file__).resolve().parent if "__file__" in globals() else pathlib.Path.cwd()
out_dir = os.environ.get("BEAMSHAFT_EXAMPLE_OUT")
if out_dir:
    matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

# %% The scene, at 80 x 60 pixels (a --set-style override, checked by the C++ parser)
scene = bs.load_scene(here.parent / "scenes" / "paper_like.json", set=["camera.width=80", "camera.height=60"])
print(scene.derived["B"], "rad^2: the phase function's B")
print("methods:", bs.methods())

# %% The proposed method (deterministic: no variance channel)
img = bs.run(scene, "proposed", kind="image")
print(f"proposed: {img.run_seconds:.3f} s render + {img.preprocess_seconds:.3f} s pre-process")

# %% A short path-tracer reference (16 paths per pixel; Ctrl-C stops it with what is done)
try:
    ref = bs.run(scene, "pathtracer", samples=16, seed=1)
except bs.Interrupted as stop:
    ref = stop.result
print(f"path tracer: {ref.samples} paths per pixel in {ref.run_seconds:.1f} s")

# %% Score: the metrics of a compare result row, with the reference's noise taken out
row, maps = bs.score(img, ref, maps=True)
print(f"error {row['error']:.3f} (95% interval {row['error_lo']:.3f} .. {row['error_hi'] or float('inf'):.3f}), "
      f"rel_rms {row['rel_rms']:.3f}, noise floor {row['noise_floor']:.3f}, relMSE {row['rel_mse']:.4f}")

# %% Plot image, reference and error on one colour scale
top = float(np.percentile(ref["medium"], 99.5))
err = maps["error"]
lim = float(np.percentile(np.abs(err), 99.5)) or 1.0
fig, axes = plt.subplots(1, 3, figsize=(13, 3.4), constrained_layout=True)
for ax, data, title in ((axes[0], img["medium"], "proposed"), (axes[1], ref["medium"], f"path tracer, {ref.samples} spp")):
    im = ax.imshow(data, vmin=0, vmax=top, cmap="inferno")
    ax.set_title(title)
fig.colorbar(im, ax=axes[:2], shrink=0.8, label="radiance (W / (m^2 sr) per W)")
im = axes[2].imshow(err, vmin=-lim, vmax=lim, cmap="RdBu_r")
axes[2].set_title("proposed - reference")
fig.colorbar(im, ax=axes[2], shrink=0.8)
for ax in axes:
    ax.set_xticks([])
    ax.set_yticks([])
if out_dir:
    bs.write_exr(pathlib.Path(out_dir) / "proposed.exr", img)  # an EXR the tools and compare score read
    fig.savefig(pathlib.Path(out_dir) / "python_quickstart.png", dpi=100)
    print("wrote", out_dir)
else:
    plt.show()
