"""Reading beamshaft EXRs (core/util/image.h layout) with the OpenEXR 3.2 bindings.

Layout (docs/compare-output.md, core/util/image.h): float32 channels, row-major,
row 0 at the top. Psi grids: width = nr (column j = r bin), height = nz
(row i = z bin). Metadata are string attributes "beamshaft:<key>".
Multi-part files (core/util/image_exr.h): InputFile reads part 0 "image", which
holds every channel and the metadata but the resume state ("pt.state.*",
"pc.state.*" in part 1, which reports never need), and "Y", the writer's copy
of "medium" for viewers, marked by the attribute LUMINANCE_MARK and dropped
here as in the C++ reader.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from .errors import ReportError

META_PREFIX = "beamshaft:"
LUMINANCE_MARK = "beamshaftLuminanceOf"


@dataclass
class ExrData:
    path: str
    channels: dict[str, np.ndarray]          # name -> (height, width) float64
    meta: dict[str, str] = field(default_factory=dict)  # "beamshaft:" prefix removed
    shape: tuple[int, int] = (0, 0)                      # (height, width)

    def channel(self, name: str) -> np.ndarray:
        if name not in self.channels:
            raise ReportError(f"{self.path}: no channel '{name}' (has: {', '.join(sorted(self.channels)) or 'none'})")
        return self.channels[name]

    def variance(self, name: str) -> np.ndarray | None:
        """The '<name>.var' channel (per-element variance of the mean), or None."""
        return self.channels.get(name + ".var")


def _attr_text(value) -> str:
    if isinstance(value, bytes):
        return value.decode("utf-8", errors="replace")
    return str(value)


def read_exr(path: str) -> ExrData:
    """Reads every channel and the beamshaft metadata; ReportError on a missing or corrupt file."""
    import Imath
    import OpenEXR

    if not os.path.isfile(path):
        raise ReportError(f"{path}: EXR file is missing")
    try:
        if not OpenEXR.isOpenExrFile(path):
            raise ReportError(f"{path}: not an OpenEXR file (corrupt or wrong format)")
        f = OpenEXR.InputFile(path)
        try:
            header = f.header()
            if not f.isComplete():
                raise ReportError(f"{path}: EXR file is incomplete (truncated write?)")
            dw = header["dataWindow"]
            width, height = dw.max.x - dw.min.x + 1, dw.max.y - dw.min.y + 1
            if width <= 0 or height <= 0:
                raise ReportError(f"{path}: EXR has an empty data window")
            ft = Imath.PixelType(Imath.PixelType.FLOAT)
            channels = {}
            for name in header["channels"]:
                if name == "Y" and LUMINANCE_MARK in header:
                    continue
                raw = f.channel(name, ft)
                a = np.frombuffer(raw, dtype=np.float32)
                if a.size != width * height:
                    raise ReportError(f"{path}: channel '{name}' has {a.size} values, expected {width}x{height}")
                channels[name] = a.reshape(height, width).astype(np.float64)
        finally:
            f.close()
    except ReportError:
        raise
    except Exception as e:  # the bindings raise OSError/TypeError with terse texts
        raise ReportError(f"{path}: cannot read EXR (corrupt file?): {e}") from None
    meta = {k[len(META_PREFIX):]: _attr_text(v) for k, v in header.items() if k.startswith(META_PREFIX)}
    return ExrData(path=path, channels=channels, meta=meta, shape=(height, width))


def write_exr(path: str, channels: dict[str, np.ndarray], meta: dict[str, str] | None = None) -> None:
    """Writes float32 channels + beamshaft metadata (used by tests to build fixtures)."""
    import Imath
    import OpenEXR

    shapes = {a.shape for a in channels.values()}
    if len(shapes) != 1:
        raise ValueError("all channels must have the same shape")
    height, width = shapes.pop()
    header = OpenEXR.Header(width, height)
    ft = Imath.PixelType(Imath.PixelType.FLOAT)
    header["channels"] = {name: Imath.Channel(ft) for name in channels}
    header["compression"] = Imath.Compression(Imath.Compression.ZIP_COMPRESSION)
    for k, v in (meta or {}).items():
        header[META_PREFIX + k] = str(v).encode("utf-8")
    out = OpenEXR.OutputFile(path, header)
    try:
        out.writePixels({name: np.ascontiguousarray(a, dtype=np.float32).tobytes() for name, a in channels.items()})
    finally:
        out.close()
