"""Headless-browser checks of exported pages (Debian's ``chromium``).

Used by the real-browser test and by ``tactile-grasp run --export-html`` users who want
a screenshot. Chromium is started headless with software WebGL (SwiftShader), a fresh
profile, and background networking off (no connections leave the machine).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from dataclasses import dataclass

import numpy as np

from ..exceptions import OptionalDependencyError, TactileGraspError

__all__ = ["find_chromium", "render_page", "PageRender", "canvas_stats"]

_CANDIDATES = ("chromium", "chromium-browser", "google-chrome", "chrome")
_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--enable-unsafe-swiftshader",
    "--use-angle=swiftshader",
)


def find_chromium() -> str | None:
    """Path of a chromium executable, or None."""
    env = os.environ.get("TACTILE_GRASP_CHROMIUM")
    if env and os.path.exists(env):
        return env
    for name in _CANDIDATES:
        path = shutil.which(name)
        if path:
            return path
    return None


@dataclass(frozen=True)
class PageRender:
    """What the browser made of a page: a screenshot (H, W, 3 uint8) and the final DOM."""

    screenshot: np.ndarray
    dom: str
    screenshot_path: str


def _run(cmd: list[str], timeout: float) -> subprocess.CompletedProcess:
    try:
        return subprocess.run(cmd, capture_output=True, timeout=timeout, check=False)
    except subprocess.TimeoutExpired as exc:
        raise TactileGraspError(f"chromium did not finish within {timeout} s: {cmd[0]}") from exc


def render_page(
    html_path: str,
    screenshot_path: str | None = None,
    *,
    width: int = 1024,
    height: int = 768,
    budget_ms: int = 6000,
    timeout: float = 120.0,
) -> PageRender:
    """Load ``html_path`` headless, take a screenshot and dump the DOM.

    Args:
        html_path: a local HTML file.
        screenshot_path: where to write the PNG (default: a temp file).
        width, height: window size [px].
        budget_ms: virtual time the page gets to load and render [ms].
    """
    exe = find_chromium()
    if exe is None:
        raise OptionalDependencyError("the browser test", "chromium (Debian package)")
    url = "file://" + os.path.abspath(html_path)
    shot = screenshot_path or tempfile.mktemp(suffix=".png")
    common = [*_FLAGS, f"--virtual-time-budget={budget_ms}", f"--window-size={width},{height}"]
    with tempfile.TemporaryDirectory() as prof1, tempfile.TemporaryDirectory() as prof2:
        r1 = _run([exe, *common, f"--user-data-dir={prof1}", f"--screenshot={shot}", url], timeout)
        if not os.path.exists(shot):
            raise TactileGraspError(
                f"chromium wrote no screenshot (exit {r1.returncode}): {r1.stderr.decode()[-500:]}"
            )
        r2 = _run([exe, *common, f"--user-data-dir={prof2}", "--dump-dom", url], timeout)
    import matplotlib.image as mpimg

    img = mpimg.imread(shot)
    if img.dtype != np.uint8:
        img = (np.clip(img, 0, 1) * 255).astype(np.uint8)
    return PageRender(img[..., :3], r2.stdout.decode("utf-8", "replace"), shot)


def canvas_stats(img: np.ndarray) -> dict:
    """How much a screenshot varies: distinct colours and pixel std per channel."""
    flat = img.reshape(-1, img.shape[-1]).astype(np.int32)
    packed = (flat[:, 0] << 16) | (flat[:, 1] << 8) | flat[:, 2]
    return {"distinct_colours": int(np.unique(packed).size), "std": float(flat.std())}
