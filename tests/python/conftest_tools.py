"""Shared helpers for the command-line tests: where the built tools are, and need()."""
import os
import pathlib

REPO = pathlib.Path(__file__).resolve().parents[2]
BUILD = pathlib.Path(os.environ.get("BS_BUILD_DIR", REPO / "build"))

TOOLS = {
    "bs_scene": BUILD / "core" / "bs_scene",
    "pathtracer": BUILD / "pathtracer" / "pathtracer",
    "photon_count": BUILD / "photon_count" / "photon_count",
    "narrowbeam": BUILD / "narrowbeam" / "narrowbeam",
    "compare": BUILD / "compare" / "compare",
}


def need(tool):
    """The path of a built tool; skips the test when BS_BUILD_DIR lacks it."""
    import pytest

    exe = TOOLS[tool]
    if not exe.is_file():
        pytest.skip(f"{tool} not built in BS_BUILD_DIR")
    return str(exe)
