"""The comparison report on real library problems: units, duration, every planner in its
solutions figure, sensible box-plot axes, no host name or absolute path."""

from __future__ import annotations

import csv
import html as html_lib
import json
import re
import shutil
import socket
import subprocess

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402
from motionkit.problems.compare import resolve_inputs, run_comparison  # noqa: E402
from motionkit.problems.executor import library_root  # noqa: E402
from motionkit.problems.report import _box_axis  # noqa: E402

PROBLEMS = ["arm/planar2r_around_disc.yaml", "mobile/visibility_two_boxes.yaml"]


@pytest.fixture(scope="module")
def comparison(tmp_path_factory):
    out = tmp_path_factory.mktemp("report") / "out"
    suite = resolve_inputs([str(library_root() / p) for p in PROBLEMS])
    # the arm problem without its slowest planner (RRT* improves for 0.2 s per run)
    return run_comparison(suite, out, planners=["arm.rrt_connect", "arm.ompl.rrt_connect", "mobile.visibility"],
                          repeat=3, workers=2, progress=False)


def _summary_rows(text: str) -> list[list[str]]:
    table = re.search(r"<table class='sortable' id='summary'>(.*?)</table>", text, re.S).group(1)
    rows = re.findall(r"<tr>(.*?)</tr>", table, re.S)
    cells = [re.findall(r"<t[hd][^>]*>(.*?)</t[hd]>", r, re.S) for r in rows]
    return [[html_lib.unescape(re.sub(r"<[^>]+>", "", c)).strip() for c in row] for row in cells]


def test_every_planner_appears_once_in_its_problems_solutions_figure(comparison):
    text = comparison.report.read_text()
    legends = [[e for e in json.loads(html_lib.unescape(m)) if e != "C-obstacle boundary"]
               for m in re.findall(r'data-legend="([^"]*)"', text)]
    labels = {}
    for task in comparison.plan.tasks:
        labels.setdefault(task.problem_name, []).append(task.planner_label)
    expected = [list(dict.fromkeys(v)) for v in labels.values()]
    assert legends == expected  # 3 seeds each, one legend entry per planner, in the file's order
    assert expected == [["arm.rrt_connect", "arm.ompl.rrt_connect"], ["mobile.visibility"]]


def test_tables_carry_units_and_the_duration(comparison):
    rows = _summary_rows(comparison.report.read_text())
    head, body = rows[0], rows[1:]
    col = {name: i for i, name in enumerate(head)}
    assert {"median solve time", "median path length", "median duration"} <= set(col)
    by_kind = {}
    for r in body:
        by_kind.setdefault(r[col["kind"]], []).append(r)
    for r in by_kind["arm_plan"]:
        assert r[col["median path length"]].endswith(" rad") and r[col["median solve time"]].endswith(" s")
        assert r[col["median duration"]].endswith(" s")  # the arm paths are time-parameterized
    for r in by_kind["mobile_plan"]:
        assert r[col["median path length"]].endswith(" m")
    # the duration is the median of the runs' own durations
    arm = [r for r in comparison.rows() if r["planner"] == "arm.rrt_connect"]
    median = sorted(r["duration_s"] for r in arm)[1]
    cell = next(r for r in by_kind["arm_plan"] if r[col["planner"]] == "arm.rrt_connect")[col["median duration"]]
    assert float(cell.split()[0]) == pytest.approx(median, rel=1e-2)
    with open(comparison.out_dir / "results.csv") as f:
        units = {(r["kind"], r["path_length_unit"]) for r in csv.DictReader(f)}
    assert units == {("arm_plan", "rad"), ("mobile_plan", "m")}


def test_no_host_name_or_absolute_path_in_the_report(comparison):
    text = re.sub(r"data:image/png;base64,[^\"]+", "", comparison.report.read_text())
    # Scripts (the vendored three.js bundle, minified) are code, not report text: a short host
    # name such as "vm" is a variable name there.
    text = re.sub(r"<script[^>]*>.*?</script>", "", text, flags=re.S)
    assert not re.search(rf"\b{re.escape(socket.gethostname())}\b", text)
    assert str(library_root()) not in text
    assert "3 runs per problem and planner" in text


@pytest.mark.parametrize(("values", "scale", "left"), [
    ([0.1235, 0.1250, 0.1265], "linear", 0.0),  # a 2 % spread is not blown up to the full width
    ([0.001, 0.02, 0.9], "log", None),          # three decades: log, and the title says so
])
def test_box_plot_axes_start_at_zero_or_go_log(values, scale, left):
    fig, ax = plt.subplots()
    ax.boxplot([values], vert=False)
    title = _box_axis(ax, values, "solve time (s)")
    assert ax.get_xscale() == scale
    if left is not None:
        assert ax.get_xlim()[0] == left and ax.get_xlim()[1] >= max(values)
        assert title == "solve time (s), axis from 0"
    else:
        assert title == "solve time (s), log axis"
    plt.close(fig)


@pytest.mark.skipif(shutil.which("chromium") is None, reason="headless Chromium not installed (CI installs it)")
def test_the_summary_sorts_by_a_clicked_column_and_filters_by_typed_words(comparison, tmp_path):
    clicks = ("<script>var th = document.querySelectorAll('#summary thead th');"
              "th[6].click();"  # median solve time, ascending
              "var f = document.querySelector(\"input[data-table='summary']\");"
              "f.value = 'mobile'; f.dispatchEvent(new Event('input'));</script></body>")
    page = tmp_path / "clicked.html"
    page.write_text(comparison.report.read_text().replace("</body>", clicks))
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking"]
    dom = subprocess.run(["chromium", *flags, "--dump-dom", page.as_uri()], capture_output=True, text=True,
                         timeout=120).stdout
    body = re.search(r"<table class=\"sortable\" id=\"summary\">.*?<tbody>(.*?)</tbody>", dom, re.S).group(1)
    rows = re.findall(r"<tr( style=\"display: none;\")?>(.*?)</tr>", body, re.S)
    times = [float(re.findall(r"data-v=\"([^\"]*)\"", r)[1]) for _, r in rows]
    assert times == sorted(times) and len(times) == 3
    shown = [("mobile_plan" in r) for hidden, r in rows if not hidden]
    assert shown == [True] and sum(1 for hidden, _ in rows if hidden) == 2
