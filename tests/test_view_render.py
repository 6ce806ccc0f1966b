"""The 3-D replay in headless Chromium, with networking disabled: a `--view` page (an arm) and a
comparison report with the viewer embedded. Checked: WebGL draws (pixels in the canvas, and
none with WebGL switched off), the animation advances on its own and frames differ, no error
reaches the console, and the page fetched nothing (the Resource Timing list stays empty)."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from motionkit.problems.cli import main
from motionkit.problems.compare import resolve_inputs, run_comparison

LIBRARY = Path(__file__).resolve().parents[1] / "problems" / "library"
PLANAR = LIBRARY / "arm" / "planar2r_around_disc.yaml"
PANDA = LIBRARY / "arm" / "panda_table_joint_goal.yaml"
MOBILE = LIBRARY / "mobile" / "visibility_two_boxes.yaml"

pytestmark = pytest.mark.skipif(shutil.which("chromium") is None,
                                reason="headless Chromium not installed (CI's .ci/run installs the Debian package)")

OFFLINE = ["--host-resolver-rules=MAP * ~NOTFOUND", "--proxy-server=http://127.0.0.1:9",
           "--proxy-bypass-list=<-loopback>", "--disable-background-networking"]
"""No name resolves and every connection goes to a closed port: nothing can be fetched."""
BACKGROUND = np.array([0xF3, 0xF5, 0xF8]) / 255  # the viewer's clear colour


def chromium(tmp_path: Path, url: str, *extra: str, gl: bool = True, budget_ms: int = 2500):
    """Run headless Chromium once on ``url``; returns the CompletedProcess (text)."""
    profile = tmp_path / f"profile-{len(list(tmp_path.glob('profile-*')))}"
    # WebGL in software (SwiftShader); --use-gl=disabled leaves the page without a WebGL context
    gpu = ["--use-angle=swiftshader", "--enable-unsafe-swiftshader"] if gl else ["--use-gl=disabled"]
    flags = ["--headless", "--no-sandbox", "--disable-gpu", *gpu, f"--user-data-dir={profile}",
             "--enable-logging=stderr", "--v=0", "--hide-scrollbars", f"--virtual-time-budget={budget_ms}", *OFFLINE]
    done = subprocess.run(["chromium", *flags, *extra, url], capture_output=True, text=True, timeout=180)
    shutil.rmtree(profile, ignore_errors=True)
    return done


def dump_dom(tmp_path: Path, url: str, *extra: str, **kw) -> tuple[str, str]:
    done = chromium(tmp_path, url, *extra, "--dump-dom", **kw)
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout, done.stderr


def screenshot(tmp_path: Path, url: str, size: tuple[int, int], **kw) -> np.ndarray:
    import matplotlib.image as mpimg

    out = tmp_path / f"shot-{len(list(tmp_path.glob('shot-*')))}.png"
    done = chromium(tmp_path, url, f"--window-size={size[0]},{size[1]}", f"--screenshot={out}", **kw)
    assert done.returncode == 0 and out.is_file(), done.stderr[-2000:]
    return mpimg.imread(out)[..., :3]


def attribute(dom: str, tag_pattern: str, name: str) -> str | None:
    tag = re.search(tag_pattern, dom)
    assert tag is not None, tag_pattern
    value = re.search(rf'\b{name}="([^"]*)"', tag.group(0))
    return None if value is None else value.group(1)


def console_errors(stderr: str) -> list[str]:
    """Console lines and uncaught errors, minus SwiftShader's performance notes ("GPU stall due
    to ReadPixels", logged by the GL driver when the screenshot reads the canvas back)."""
    lines = [ln for ln in stderr.splitlines() if "CONSOLE" in ln or "Uncaught" in ln]
    return [ln for ln in lines if "GL Driver Message" not in ln]


@pytest.fixture(scope="module")
def arm_page(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("view") / "planar.html"
    assert main(["solve", str(PLANAR), "--planner", "arm.ompl.rrt_connect", "--view", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def panda_page(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("view") / "panda.html"
    assert main(["show", str(PANDA), "--view", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def report_page(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("report-view")
    comparison = run_comparison(resolve_inputs([str(PLANAR), str(MOBILE)]), folder / "out",
                                planners=["arm.ompl.rrt_connect", "arm.ompl.rrt_star", "mobile.visibility"],
                                workers=1, progress=False)
    assert all(r["status"] == "solved" for r in comparison.rows())
    return comparison.report


def test_the_arm_page_draws_webgl_and_fetches_nothing(arm_page, tmp_path):
    dom, err = dump_dom(tmp_path, arm_page.resolve().as_uri() + "#frame=0")
    body = r"<body[^>]*>"
    assert attribute(dom, body, "data-webgl") == "webgl2"
    assert attribute(dom, body, "data-viewers-ready") == "1"
    assert attribute(dom, body, "data-resources") == "0"  # Resource Timing: no request left the file
    assert attribute(dom, body, "data-errors") is None and console_errors(err) == []
    view = r'<div class="mk-view[^>]*>'
    assert attribute(dom, view, "data-frame") == "0" and attribute(dom, view, "data-playing") == "0"


def test_the_animation_advances_by_itself(arm_page, tmp_path):
    # A frame advances the replay by at most 0.1 s and a slow software-GL frame may take most of the
    # virtual-time budget, and the replay loops back to 0 at its end: so "advanced" is a time past 0
    # and redraws while playing, not a time past some threshold (0.1 s exactly once failed CI).
    dom, err = dump_dom(tmp_path, arm_page.resolve().as_uri(), budget_ms=5000)
    view = r'<div class="mk-view[^>]*>'
    assert attribute(dom, view, "data-playing") == "1"
    assert float(attribute(dom, view, "data-time")) > 0.0
    assert int(attribute(dom, view, "data-renders")) >= 3  # redrawn as it plays (software GL: a few per s)
    assert console_errors(err) == []


def _canvas(pixels: np.ndarray) -> np.ndarray:
    """The middle of the standalone page's canvas (title above, controls below)."""
    h, w = pixels.shape[:2]
    return pixels[80: h - 110, 40: w - 40]


def _ink(region: np.ndarray) -> float:
    """Fraction of pixels that are neither the clear colour nor white."""
    far = np.abs(region - BACKGROUND).max(axis=2) > 0.03
    return float((far & (region.min(axis=2) < 0.97)).mean())


def test_frames_are_drawn_and_differ(arm_page, panda_page, tmp_path):
    url = arm_page.resolve().as_uri()
    first, later = (screenshot(tmp_path, f"{url}#frame={k}", (900, 700)) for k in (0, 60))
    assert _ink(_canvas(first)) > 0.03 and _ink(_canvas(later)) > 0.03
    moved = np.abs(_canvas(first) - _canvas(later)).max(axis=2) > 0.1
    assert moved.mean() > 0.002  # the arm is elsewhere at frame 60
    # the Panda's collision meshes are drawn too
    panda = screenshot(tmp_path, panda_page.resolve().as_uri() + "#frame=0", (900, 700))
    assert _ink(_canvas(panda)) > 0.05


def test_without_webgl_the_canvas_stays_blank(arm_page, tmp_path):
    # the negative control of the pixel check above
    pixels = screenshot(tmp_path, arm_page.resolve().as_uri() + "#frame=0", (900, 700), gl=False)
    assert _ink(_canvas(pixels)) < 0.005
    dom, _ = dump_dom(tmp_path, arm_page.resolve().as_uri(), gl=False)
    assert attribute(dom, r"<body[^>]*>", "data-webgl") == "none"


def test_the_report_embeds_a_viewer_per_problem(report_page, tmp_path):
    html = report_page.read_text()
    assert html.count('class="mk-view"') == 2 and html.count('id="mk-meshes"') == 1
    assert html.count("MKTHREE=") == 1  # three.js inlined once, not per problem
    url = report_page.resolve().as_uri()
    dom, err = dump_dom(tmp_path, url + "#frame=0", "--window-size=1200,4000")
    body = r"<body[^>]*>"
    assert attribute(dom, body, "data-viewers-ready") == "2"
    assert attribute(dom, body, "data-resources") == "0" and attribute(dom, body, "data-errors") is None
    assert console_errors(err) == []
    # one motion per planner, each with its checkbox in the legend
    first = dom[dom.index('id="mk-view-1"'):dom.index('id="mk-view-2"')]
    assert "arm.ompl.rrt_connect" in first and "arm.ompl.rrt_star" in first
    assert first.count('type="checkbox"') == 4  # two planners, the goal, the obstacles
    # the viewers draw and their frames change with the time (the rest of the page does not)
    a, b = (screenshot(tmp_path, f"{url}#frame={k}", (1200, 4000), budget_ms=3500) for k in (0, 50))
    changed = np.abs(a - b).max(axis=2) > 0.1
    rows = np.flatnonzero(changed.any(axis=1))
    assert changed.mean() > 0.001 and len(rows) > 0
