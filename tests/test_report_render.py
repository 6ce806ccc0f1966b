"""The HTML report: self-contained, right numbers, renders in headless Chromium."""

from __future__ import annotations

import base64
import re
import shutil
import subprocess

import numpy as np
import pytest
import test_compare_probe as probe
from motionkit.planners.cspace.planner import unpack_map_bits
from motionkit.problems.compare import resolve_inputs, run_comparison
from motionkit.problems.report import summarize


@pytest.fixture(scope="module", autouse=True)
def probe_planners():
    probe.register()
    yield
    probe.unregister()


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    folder = tmp_path_factory.mktemp("report")
    p1 = probe.write_problem(folder, "alpha", [{"id": "probe.ok"}, {"id": "probe.raise"}],
                             expected={"status": "solved", "planners": {"probe.raise": {"status": "error"}}})
    p2 = probe.write_problem(folder, "beta", [{"id": "probe.ok", "options": {"points": 12, "jitter": 0.1}},
                                              {"id": "probe.hang"}], time_limit=0.2)
    comparison = run_comparison(resolve_inputs([p1, p2]), folder / "out", repeat=3, workers=2, grace_s=0.1,
                                progress=False)
    return comparison, (folder / "out" / "report.html").read_text()


def test_the_report_is_self_contained(report):
    _, html = report
    assert "<script src" not in html.lower()  # scripts are inline
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", html)  # nothing fetched from elsewhere
    images = re.findall(r'src="data:image/png;base64,([^"]+)"', html)
    # the suite's status bars and CDF, and per problem the box plots and the solution figure
    assert len(images) == 2 + 2 * 2
    for b64 in images:
        assert base64.b64decode(b64)[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_summary_has_the_success_rates_and_statuses(report):
    comparison, html = report
    groups = {(g["problem"], g["planner"]): g for g in summarize(comparison.rows())}
    assert groups[("alpha", "probe.ok")]["n_solved"] == 3 and groups[("alpha", "probe.ok")]["success"] == 1.0
    assert groups[("alpha", "probe.raise")]["statuses"] == {"error": 3}
    assert groups[("beta", "probe.hang")]["statuses"] == {"timeout": 3}
    # the median path length of the report is the median of the runs' own stats
    lengths = sorted(r["stats"]["path_length"] for k, r in comparison.records.items() if k.startswith("beta__probe.ok"))
    assert groups[("beta", "probe.ok")]["median_path_length"] == pytest.approx(lengths[1])
    assert html.count("3/3") >= 2 and "planted failure" in html and "timeout 3" in html
    assert "✔ 3/3 valid" in html
    # the problem file's expected statuses: solved for probe.ok, error for probe.raise, both met
    assert html.count("✔ solved") == 1 and html.count("✔ error") == 1


def test_packed_bit_grids_decode_like_numpy():
    rng = np.random.default_rng(1)
    grid = rng.random((13, 7)) < 0.3
    packed = {"shape": list(grid.shape), "packed_bits_b64": base64.b64encode(np.packbits(grid.ravel())).decode()}
    assert np.array_equal(unpack_map_bits(packed), grid)


@pytest.mark.skipif(shutil.which("chromium") is None, reason="headless Chromium not installed (CI installs it)")
def test_chromium_renders_the_whole_report(report, tmp_path):
    comparison, _ = report
    page = comparison.report.resolve().as_uri()
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
             "--enable-logging=stderr", "--v=0"]
    dom = subprocess.run(["chromium", *flags, "--dump-dom", page], capture_output=True, text=True, timeout=120)
    assert dom.returncode == 0
    assert "</html>" in dom.stdout and dom.stdout.count("<img") == 6
    assert "CONSOLE" not in dom.stderr and "Uncaught" not in dom.stderr
    shot = tmp_path / "report.png"
    subprocess.run(["chromium", *flags, "--hide-scrollbars", "--window-size=1200,2400", f"--screenshot={shot}",
                    page], capture_output=True, timeout=120, check=True)
    import matplotlib.image as mpimg

    pixels = mpimg.imread(shot)
    assert pixels.shape[:2] == (2400, 1200)
    ink = (pixels[..., :3].mean(axis=2) < 0.9).mean()
    assert ink > 0.02  # tables and figures drawn, not a blank page


def test_a_plot_hook_that_crashes_costs_only_its_figures(tmp_path, monkeypatch):
    import ctypes

    from motionkit.problems import report as report_module

    def hook_for(kind):
        def crash(loaded, results, fig):
            if loaded.name == "boom":
                ctypes.string_at(0)  # SIGSEGV in the plotting process
            raise ValueError("no drawing for you")
        return crash

    monkeypatch.setattr(report_module, "plot_hook_for", hook_for)
    paths = [probe.write_problem(tmp_path, name, [{"id": "probe.ok"}]) for name in ("a1", "a2", "boom", "a3", "a4")]
    comparison = run_comparison(resolve_inputs(paths), tmp_path / "out", progress=False)
    html = (tmp_path / "out" / "report.html").read_text()
    assert "drawing the figures crashed the plotting process" in html
    # the hook that raises falls back to the generic figure; every other problem keeps its figures
    assert html.count("plot hook failed (ValueError: no drawing for you); generic figure") == 4
    assert html.count("data:image/png;base64,") == 2 + 4 * 2
    assert len(comparison.records) == 5
