"""The self-contained HTML report of a comparison (inline CSS, JavaScript and base64 PNG; nothing
is fetched from elsewhere).

Sections: totals; a contents list linking every problem's drill-down; a table per problem ×
planner (success rate, statuses, medians of solve time (s), path length (rad in joint space, m
for mobile bases), trajectory duration (s) and cost, validation verdict), sortable by a click on
a column head and filtered by a text box; a status bar chart per planner and a CDF of solve
time over the suite (one panel per problem kind); per problem (anchor ``p-<name>``) the scene,
box plots of solve time and path length by planner (axes from 0, or log when the values span
more than two decades, and then said so in the title), a figure with every planner's
solution and, for anytime planners, their best cost over time; then every run with its status
and message. No host name and no absolute path is
written unless ``reveal_host=True``.

Solution figures come from a kind's plot hook when its module defines one:
``plot_results(loaded, results: list[Result], fig: matplotlib.figure.Figure) -> None`` in the
module that registers the kind (``motionkit.problems.kinds.<module>``). Without a hook (or if
it raises) ``plot_solutions`` draws what the solutions hold (``motionkit.problems.plot.
draw_solutions``: one curve per planner over the obstacles, the C-obstacle or the map).
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import io
import json
import os
import socket
import statistics
from dataclasses import dataclass
from importlib import import_module
from pathlib import Path
from typing import Any

import numpy as np
from motionkit.planners.result import Result
from motionkit.problems.compare import path_length_unit

STATUS_COLORS = {"solved": "#2e7d32", "failed": "#f9a825", "infeasible": "#ef6c00",
                 "timeout": "#6a1b9a", "error": "#c62828"}


def _median(values: list[float | None]) -> float | None:
    vals = [v for v in values if v is not None]
    return statistics.median(vals) if vals else None


def summarize(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Group rows by (problem, planner) in first-seen order.

    Each group: ``problem``, ``kind``, ``planner``, ``n``, ``n_solved``, ``success`` (0..1),
    ``statuses`` (status -> count), ``median_time`` (s, over all runs), ``median_path_length``
    (in ``length_unit``), ``median_cost``, ``median_duration`` (s; these three over solved runs),
    ``n_valid``, ``n_validated``, ``checked_at``.
    """
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for row in rows:
        groups.setdefault((row["problem"], row["planner"]), []).append(row)
    out = []
    for (problem, planner), rs in groups.items():
        solved = [r for r in rs if r["status"] == "solved"]
        statuses: dict[str, int] = {}
        for r in rs:
            statuses[r["status"]] = statuses.get(r["status"], 0) + 1
        validated = [r for r in rs if r.get("valid") is not None]
        out.append({
            "problem": problem, "kind": rs[0].get("kind", ""), "planner": planner, "n": len(rs),
            "n_solved": len(solved), "success": len(solved) / len(rs), "statuses": statuses,
            "median_time": _median([r.get("solve_time_s") for r in rs]),
            "median_path_length": _median([r.get("path_length") for r in solved]),
            "median_cost": _median([r.get("cost") for r in solved]),
            "median_duration": _median([r.get("duration_s") for r in solved]),
            "length_unit": path_length_unit(rs[0].get("kind", "")),
            "n_valid": sum(1 for r in validated if r["valid"]), "n_validated": len(validated),
            "checked_at": sorted({r.get("checked_at") or "" for r in validated} - {""}),
        })
    return out


# ---------------------------------------------------------------------------------------------
# Figures


def _png(fig: Any) -> str:
    import warnings

    buf = io.BytesIO()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # tight_layout's "not compatible" notes on 3-D axes
        fig.tight_layout()
    fig.savefig(buf, format="png", dpi=80)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _figure(width: float, height: float) -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt.figure(figsize=(width, height))


def plot_time_cdf(rows: list[dict[str, Any]]) -> str | None:
    """CDF of solve time over the suite: per kind a panel, per planner the fraction of its runs
    solved within t (x: solve time, s, log scale). Returns base64 PNG, or None with no runs."""
    by_kind: dict[str, dict[str, list[dict[str, Any]]]] = {}
    for r in rows:
        by_kind.setdefault(r.get("kind") or "?", {}).setdefault(r["planner_id"] or r["planner"], []).append(r)
    if not by_kind:
        return None
    n = len(by_kind)
    cols = min(3, n)
    nrows = (n + cols - 1) // cols
    fig = _figure(4.2 * cols, 3.0 * nrows)
    for i, (kind, planners) in enumerate(sorted(by_kind.items())):
        ax = fig.add_subplot(nrows, cols, i + 1)
        for planner, rs in sorted(planners.items()):
            times = np.sort([max(r["solve_time_s"] or 0.0, 1e-6) for r in rs if r["status"] == "solved"])
            if times.size == 0:
                ax.plot([], [], label=f"{planner} (0/{len(rs)})")
                continue
            frac = np.arange(1, times.size + 1) / len(rs)
            ax.step(np.concatenate([[times[0]], times]), np.concatenate([[0.0], frac]), where="post",
                    label=f"{planner} ({times.size}/{len(rs)})")
        ax.set_xscale("log")
        from matplotlib.ticker import NullFormatter

        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_ylim(0, 1.02)
        ax.set_xlabel("solve time (s)")
        ax.set_ylabel("fraction solved")
        ax.set_title(kind, fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6, loc="lower right")
    fig.tight_layout()
    return _png(fig)


def plot_status_bars(rows: list[dict[str, Any]]) -> str | None:
    """Stacked horizontal bars: per planner, its runs over the suite by status (x: runs).
    Returns base64 PNG, or None with no runs."""
    planners = list(dict.fromkeys(r["planner"] for r in rows))
    if not planners:
        return None
    fig = _figure(7.0, 0.9 + 0.32 * len(planners))
    ax = fig.add_subplot(1, 1, 1)
    left = np.zeros(len(planners))
    for status, color in STATUS_COLORS.items():
        counts = np.array([sum(1 for r in rows if r["planner"] == p and r["status"] == status) for p in planners])
        if counts.any():
            ax.barh(range(len(planners)), counts, left=left, color=color, label=status, height=0.7)
            left += counts
    ax.set_yticks(range(len(planners)))
    ax.set_yticklabels(planners, fontsize=7)
    ax.invert_yaxis()
    ax.set_xlabel("runs (count)")
    ax.set_xlim(0, max(1.0, float(left.max())) * 1.02)
    ax.xaxis.get_major_locator().set_params(integer=True)
    ax.legend(fontsize=7, ncol=5, loc="lower center", bbox_to_anchor=(0.5, 1.0), frameon=False)
    ax.grid(alpha=0.3, axis="x")
    return _png(fig)


def second_panel(rows: list[dict[str, Any]]) -> tuple[str, str]:
    """(title with unit, row key) of the second box plot: the path length when a solved run has
    one (rad or m by the problem's kind), else the duration (s), the cost or the IK solutions."""
    solved = [r for r in rows if r["status"] == "solved"]
    unit = path_length_unit(rows[0].get("kind", "")) if rows else ""
    panels = ((f"path length ({unit or 'unitless'})", "path_length"), ("trajectory duration (s)", "duration_s"),
              ("cost (planner's objective)", "cost"), ("IK solutions (count)", "n_solutions"))
    return next((p for p in panels if any(r.get(p[1]) is not None for r in solved)), panels[0])


def _box_axis(ax, values: list[float], label: str) -> str:
    """Sensible x limits for box plots: from 0 (a difference reads as a share of the whole), or
    a log axis when the values span more than two decades; returns the label saying which."""
    finite = [v for v in values if v is not None and np.isfinite(v)]
    positive = [v for v in finite if v > 0]
    if positive and min(finite) > 0 and max(positive) / min(positive) > 100.0:
        ax.set_xscale("log")
        return f"{label}, log axis"
    hi = max(finite) if finite else 1.0
    ax.set_xlim(min(0.0, min(finite, default=0.0)), (hi if hi > 0 else 1.0) * 1.08)
    return f"{label}, axis from 0"


def plot_problem_stats(rows: list[dict[str, Any]]) -> str | None:
    """Box plots by planner: solve time (s, all runs) and, over solved runs, the path length
    with its unit (or, when no run has one, the trajectory duration, the cost or the number of
    IK solutions). Axes start at 0 unless the values span > 2 decades (then log, and said so).
    Returns base64 PNG."""
    planners = list(dict.fromkeys(r["planner"] for r in rows))
    if not planners:
        return None
    fig = _figure(8.0, 2.6 + 0.05 * len(planners))
    second = second_panel(rows)
    panels = (("solve time (s)", "solve_time_s", False), (second[0], second[1], True))
    for i, (title, key, solved_only) in enumerate(panels):
        ax = fig.add_subplot(1, 2, i + 1)
        data = []
        for p in planners:
            vals = [r[key] for r in rows if r["planner"] == p and r.get(key) is not None
                    and (not solved_only or r["status"] == "solved")]
            data.append(vals)
        positions = [j for j, d in enumerate(data) if d]
        if positions:
            ax.boxplot([data[j] for j in positions], positions=positions, vert=False, widths=0.6)
        ax.set_yticks(range(len(planners)))
        ax.set_yticklabels(planners if i == 0 else [""] * len(planners), fontsize=7)
        ax.set_ylim(-0.6, len(planners) - 0.4)
        ax.set_title(_box_axis(ax, [v for d in data for v in d], title), fontsize=9)
        ax.tick_params(axis="x", labelsize=7)
        ax.grid(alpha=0.3, axis="x")
        if not positions:
            ax.text(0.5, 0.5, "no values", transform=ax.transAxes, ha="center", va="center", color="gray")
    fig.tight_layout()
    return _png(fig)


def plot_solutions(loaded: Any, results: list[Result], fig: Any, labels: list[str] | None = None) -> bool:
    """Generic figure of solutions (the fallback of kinds without a plot hook): every planner's
    first solved run, one colour and one legend entry per planner label (``labels``, one per
    result; default the planner ids), over the obstacles (``motionkit.problems.plot.
    draw_solutions``). Returns False when nothing could be drawn."""
    from motionkit.problems.plot import draw_solutions

    return draw_solutions(fig, loaded, results, labels) is not None


def plot_hook_for(kind: str) -> Any:
    """The kind's ``plot_results`` hook, or None."""
    from motionkit.problems.kinds import KIND_MODULES

    module = KIND_MODULES.get(kind)
    if module is None:
        return None
    try:
        mod = import_module(f"motionkit.problems.kinds.{module}")
    except ImportError:
        return None
    return getattr(mod, "plot_results", None)


@dataclass(frozen=True)
class SolutionFigure:
    """A problem's solutions figure: base64 PNG (None when nothing was drawn), where it came
    from, and its legend entries (the planner labels drawn, in order)."""

    png: str | None
    note: str
    legend: tuple[str, ...] = ()


def _legend(fig: Any) -> tuple[str, ...]:
    return tuple(text for ax in fig.axes for text in ax.get_legend_handles_labels()[1])


def plot_problem_solutions(loaded: Any, records: list[dict[str, Any]]) -> SolutionFigure:
    """The solutions figure of one problem's run records: the kind's plot hook, else the
    generic ``plot_solutions`` (one curve per planner label)."""
    results, labels = [], []
    for rec in records:
        try:
            results.append(Result.from_dict(rec))
        except (KeyError, ValueError, TypeError):
            continue
        labels.append((rec.get("run") or {}).get("planner_label") or rec.get("planner", ""))
    hook = plot_hook_for(getattr(loaded, "kind", "")) if loaded is not None else None
    note = ""
    if hook is not None:
        fig = _figure(6.0, 3.6)
        try:
            hook(loaded, results, fig)
            legend = _legend(fig)
            return SolutionFigure(_png(fig), f"{loaded.kind} plot hook", legend)
        except Exception as exc:  # noqa: BLE001 - a broken hook must not lose the report
            import matplotlib.pyplot as plt

            plt.close(fig)
            note = f"plot hook failed ({type(exc).__name__}: {exc}); generic figure. "
    fig = _figure(6.0, 4.2)
    if plot_solutions(loaded, results, fig, labels):
        legend = _legend(fig)
        return SolutionFigure(_png(fig), note + "generic figure", legend)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return SolutionFigure(None, note + "no solution to draw")


def plot_problem_scene(loaded: Any) -> str | None:
    """The problem as ``motionkit.problems.plot.plot_problem`` draws it (robot, obstacles or map,
    start, goal, targets), base64 PNG; None when the drawing fails."""
    from motionkit.problems.plot import can_plot_problem, plot_problem

    if loaded is None or not can_plot_problem(loaded):
        return None
    import tempfile

    with tempfile.TemporaryDirectory(prefix="motionkit-report-") as tmp:
        out = Path(tmp) / "scene.png"
        try:
            plot_problem(loaded, out)
        except Exception:  # noqa: BLE001 - a problem the scene plot cannot draw keeps its other figures
            import matplotlib.pyplot as plt

            plt.close("all")
            return None
        return base64.b64encode(out.read_bytes()).decode("ascii")


def plot_progress(records: list[dict[str, Any]], unit: str) -> str | None:
    """Anytime planners' best cost against time since the search started (``stats.progress``),
    one thin line per run and one colour and legend entry per planner. Returns base64 PNG, or
    None when no run recorded progress."""
    series: dict[str, list[np.ndarray]] = {}
    for rec in records:
        samples = (rec.get("stats") or {}).get("progress")
        if not isinstance(samples, list) or not samples:
            continue
        try:
            arr = np.array([[float(t), float(c)] for t, c in samples])
        except (TypeError, ValueError):
            continue
        arr = arr[np.isfinite(arr[:, 1])]
        if len(arr):
            label = (rec.get("run") or {}).get("planner_label") or rec.get("planner", "")
            series.setdefault(label, []).append(arr)
    if not series:
        return None
    fig = _figure(6.0, 3.2)
    ax = fig.add_subplot(1, 1, 1)
    for i, (label, runs) in enumerate(series.items()):
        for k, arr in enumerate(runs):
            ax.step(arr[:, 0], arr[:, 1], where="post", color=f"C{i % 10}", lw=1.0, alpha=0.8,
                    label=f"{label} ({len(runs)} runs)" if k == 0 else None)
    ax.set_xlim(left=0.0)
    ax.set_xlabel("time since the search started (s)")
    ax.set_ylabel(f"best cost: path length ({unit or 'unitless'})")
    ax.set_title("anytime planners: best cost over time", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return _png(fig)


# ---------------------------------------------------------------------------------------------
# HTML

CSS = """
body{font-family:-apple-system,'Segoe UI',Helvetica,Arial,sans-serif;margin:24px;color:#222;max-width:1200px}
h1{font-size:22px;margin-bottom:4px}
h2{font-size:18px;border-bottom:1px solid #ddd;padding-bottom:4px;margin-top:28px}
h3{font-size:15px;margin:18px 0 6px} .meta{color:#666;font-size:13px}
table{border-collapse:collapse;font-size:12px;margin:6px 0}
th,td{border:1px solid #ddd;padding:3px 7px;text-align:left}
th{background:#f3f3f3} td.num{text-align:right;font-variant-numeric:tabular-nums}
.badge{display:inline-block;white-space:nowrap;padding:1px 6px;border-radius:8px;color:#fff;
  font-size:11px;margin-right:2px}
.bar{display:inline-block;height:9px;background:#2e7d32;vertical-align:middle;margin-right:4px}
.bar0{display:inline-block;height:9px;background:#e0e0e0;vertical-align:middle}
.totals span{margin-right:14px;font-size:14px} img{max-width:100%;border:1px solid #eee;margin:4px 0}
details{margin:6px 0} summary{cursor:pointer;font-weight:600} .note{color:#777;font-size:11px}
.problem{border:1px solid #e4e4e4;border-radius:6px;padding:6px 12px;margin:10px 0}
.msg{max-width:480px;overflow-wrap:anywhere} img.scene{max-width:360px} td.nw{white-space:nowrap}
.figs{display:flex;flex-wrap:wrap;gap:8px;align-items:flex-start} .figs p{margin:0}
th{cursor:pointer;user-select:none} th[data-dir=asc]::after{content:" ▲"} th[data-dir=desc]::after{content:" ▼"}
input.filter{font-size:12px;margin:6px 0 2px;padding:2px 6px;width:260px} ol.toc{columns:3;font-size:12px}
"""


def _fmt(v: Any, digits: int = 3) -> str:
    if v is None:
        return "–"
    if isinstance(v, float):
        return f"{v:.{digits}g}" if abs(v) < 1e4 else f"{v:.3e}"
    return html.escape(str(v))


def _badge(status: str, count: int | None = None) -> str:
    color = STATUS_COLORS.get(status, "#555")
    text = status if count is None else f"{status} {count}"
    return f'<span class="badge" style="background:{color}">{html.escape(text)}</span>'


def _verdict(g: dict[str, Any]) -> str:
    if not g["n_validated"]:
        return '<span class="note">not validated</span>'
    how = ", ".join(html.escape(c) for c in g["checked_at"])
    ok = g["n_valid"] == g["n_validated"]
    mark = "✔" if ok else "✘"
    color = "#2e7d32" if ok else "#c62828"
    return (f'<span style="color:{color}">{mark} {g["n_valid"]}/{g["n_validated"]} valid</span>'
            f' <span class="note">{how}</span>')


def _expected(g: dict[str, Any]) -> str:
    want = g.get("expected_status")
    if not want:
        return '<span class="note">–</span>'
    ok = set(g["statuses"]) == {want}
    color = "#2e7d32" if ok else "#c62828"
    return f'<span style="color:{color}">{"✔" if ok else "✘"} {html.escape(want)}</span>'


def _num(v: Any, unit: str = "", digits: int = 3) -> str:
    """A numeric cell: the value with its unit shown, the bare number in ``data-v`` for sorting."""
    if v is None:
        return "<td class='num' data-v=''>–</td>"
    text = _fmt(v, digits) + (f" {html.escape(unit)}" if unit else "")
    return f"<td class='num' data-v='{float(v)!r}'>{text}</td>"


def _table(head: list[str], body: list[str], table_id: str) -> str:
    """A table the report's script makes sortable (click a column head) and filterable."""
    ths = "".join(f"<th>{h}</th>" for h in head)
    return (f"<input class='filter' type='search' placeholder='filter rows…' data-table='{table_id}'>"
            f"<table class='sortable' id='{table_id}'><thead><tr>{ths}</tr></thead>"
            f"<tbody>{''.join(body)}</tbody></table>")


def _summary_table(groups: list[dict[str, Any]]) -> str:
    head = ["problem", "kind", "planner", "success", "statuses", "expected", "median solve time",
            "median path length", "median duration", "median cost", "validation"]
    body = []
    for g in groups:
        width = int(round(60 * g["success"]))
        bar = (f'<span class="bar" style="width:{width}px"></span>'
               f'<span class="bar0" style="width:{60 - width}px"></span> {g["n_solved"]}/{g["n"]}')
        statuses = "".join(_badge(s, c) for s, c in sorted(g["statuses"].items()))
        body.append(
            f"<tr><td><a href='#p-{_anchor(g['problem'])}'>{html.escape(g['problem'])}</a></td>"
            f"<td>{html.escape(g['kind'])}</td><td>{html.escape(g['planner'])}</td>"
            f"<td class='nw' data-v='{g['success']!r}'>{bar}</td>"
            f"<td>{statuses}</td><td>{_expected(g)}</td>{_num(g['median_time'], 's')}"
            f"{_num(g['median_path_length'], g['length_unit'])}{_num(g['median_duration'], 's')}"
            f"{_num(g['median_cost'])}<td>{_verdict(g)}</td></tr>")
    return _table(head, body, "summary")


def _runs_table(rows: list[dict[str, Any]], table_id: str) -> str:
    head = ["planner", "seed", "status", "solve time", "wall time", "path length", "cost", "duration",
            "IK sols", "valid", "clearance", "message"]
    body = []
    for r in rows:
        valid = "–" if r.get("valid") is None else ("✔" if r["valid"] else "✘")
        unit = path_length_unit(r.get("kind", ""))
        body.append(
            f"<tr><td>{html.escape(str(r['planner']))}</td>{_num(r['seed'])}"
            f"<td>{_badge(r['status'])}</td>{_num(r['solve_time_s'], 's')}{_num(r['wall_time_s'], 's')}"
            f"{_num(r['path_length'], unit)}{_num(r['cost'])}{_num(r['duration_s'], 's')}"
            f"{_num(r['n_solutions'])}<td>{valid}</td>{_num(r['min_clearance_m'], 'm')}"
            f"<td class='msg'>{html.escape(r['message'] or '')}</td></tr>")
    return _table(head, body, table_id)


def _anchor(name: str) -> str:
    return "".join(c if c.isalnum() else "-" for c in name)


def _img(b64: str | None, alt: str, cls: str = "", data: str = "") -> str:
    """An inline PNG; ``data``: extra attributes (already escaped), e.g. ``data-legend``."""
    if not b64:
        return f'<p class="note">{html.escape(alt)}: no figure</p>'
    klass = f' class="{cls}"' if cls else ""
    return f'<img{klass}{data} alt="{html.escape(alt)}" src="data:image/png;base64,{b64}">'


_FIGURE_JOB: tuple[Any, list[dict[str, Any]]] | None = None


@dataclass(frozen=True)
class ProblemFigures:
    """One problem's figures as base64 PNG (None when not drawn) and a note on the solutions figure."""

    scene: str | None
    stats: str | None
    solutions: SolutionFigure
    progress: str | None = None


def _failed_figures(note: str) -> ProblemFigures:
    return ProblemFigures(None, None, SolutionFigure(None, note))


def _figures_for(problem: str) -> ProblemFigures:
    """The figures of one problem of ``_FIGURE_JOB``."""
    comparison, rows = _FIGURE_JOB
    loaded = next((p for p in comparison.plan.problems.values() if p.name == problem), None)
    prow = [r for r in rows if r["problem"] == problem]
    records = [comparison.records[r["key"]] for r in prow if r["key"] in comparison.records]
    solutions = plot_problem_solutions(loaded, records)
    unit = path_length_unit(getattr(loaded, "kind", "") if loaded is not None else "")
    return ProblemFigures(plot_problem_scene(loaded), plot_problem_stats(prow), solutions,
                          plot_progress(records, unit))


def _quiet_crashes() -> None:
    """In a plotting process: no fatal-error traceback on the caller's stderr (the report says it)."""
    import faulthandler

    faulthandler.disable()


def render_figures(comparison: Any, rows: list[dict[str, Any]], problems: list[str],
                   workers: int = 2) -> dict[str, ProblemFigures]:
    """Every problem's figures, drawn in ``workers`` forked processes: matplotlib is the slow
    part of the report, and a plot hook that crashes must not take the report down with it
    (that problem gets no figures and a note)."""
    global _FIGURE_JOB
    if not hasattr(os, "fork"):
        _FIGURE_JOB = (comparison, rows)
        try:
            return {p: _figures_for(p) for p in problems}
        finally:
            _FIGURE_JOB = None
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    ctx = multiprocessing.get_context("fork")
    out: dict[str, ProblemFigures] = {}

    def run(names: list[str], n: int) -> None:
        with ProcessPoolExecutor(max_workers=n, mp_context=ctx, initializer=_quiet_crashes) as pool:
            futures = {pool.submit(_figures_for, name): name for name in names}
            for fut in as_completed(futures):
                try:
                    out[futures[fut]] = fut.result()
                except BrokenProcessPool:
                    raise
                except Exception as exc:  # noqa: BLE001 - one problem's figures, not the report
                    out[futures[fut]] = _failed_figures(f"drawing failed: {type(exc).__name__}: {exc}")

    _FIGURE_JOB = (comparison, rows)
    try:
        try:
            run(problems, max(1, workers))
        except BrokenProcessPool:
            # find the culprit: the rest one at a time, each in its own process
            for name in [p for p in problems if p not in out]:
                try:
                    run([name], 1)
                except BrokenProcessPool:
                    out[name] = _failed_figures("drawing the figures crashed the plotting process")
        return {p: out[p] for p in problems}
    finally:
        _FIGURE_JOB = None


SCRIPT = """
document.querySelectorAll('table.sortable').forEach(function (table) {
  table.querySelectorAll('thead th').forEach(function (th, col) {
    th.title = 'click to sort';
    th.addEventListener('click', function () {
      var body = table.tBodies[0], rows = Array.prototype.slice.call(body.rows);
      var dir = th.dataset.dir === 'asc' ? -1 : 1;
      table.querySelectorAll('thead th').forEach(function (h) { delete h.dataset.dir; });
      th.dataset.dir = dir === 1 ? 'asc' : 'desc';
      function key(row) {
        var cell = row.cells[col], v = cell.dataset.v;
        if (v !== undefined) { return v === '' ? Infinity : parseFloat(v); }
        return cell.textContent.trim().toLowerCase();
      }
      rows.sort(function (a, b) {
        var x = key(a), y = key(b);
        if (typeof x === 'number' && typeof y === 'number') { return dir * (x - y); }
        return dir * String(x).localeCompare(String(y));
      });
      rows.forEach(function (r) { body.appendChild(r); });
    });
  });
});
document.querySelectorAll('input.filter').forEach(function (input) {
  input.addEventListener('input', function () {
    var words = input.value.toLowerCase().split(/\\s+/).filter(Boolean);
    var table = document.getElementById(input.dataset.table);
    Array.prototype.forEach.call(table.tBodies[0].rows, function (row) {
      var text = row.textContent.toLowerCase();
      row.style.display = words.every(function (w) { return text.indexOf(w) >= 0; }) ? '' : 'none';
    });
  });
});
"""
"""Sorting (click a column head; numbers by their ``data-v``) and filtering (every word typed
must occur in the row) of the report's tables; inline, no library."""


def _repeat_note(rows: list[dict[str, Any]]) -> str:
    per_cell: dict[tuple[str, str], int] = {}
    for r in rows:
        per_cell[(r["problem"], r["planner"])] = per_cell.get((r["problem"], r["planner"]), 0) + 1
    n = max(per_cell.values(), default=0)
    return (f"{n} run{'s' if n != 1 else ''} per problem and planner, with seeds S…S+{max(n - 1, 0)}: "
            "repeats show the spread of solve times on a machine whose timings vary, and of the "
            "answers of randomized planners (a deterministic planner repeats its answer)")


def _problem_section(problem: str, prow: list[dict[str, Any]], loaded: Any, drawn: dict[str, Any] | None,
                     reveal_host: bool) -> str:
    """One problem's drill-down: header, description, figures and its runs."""
    desc = html.escape(getattr(loaded, "description", "") or "") if loaded is not None else ""
    where = Path(str(getattr(loaded, "path", "") or "")) if loaded is not None else Path()
    path = html.escape(str(where) if reveal_host else where.name)
    parts = [f"<div class='problem' id='p-{_anchor(problem)}'><h3>{html.escape(problem)} "
             f"<span class='note'>{html.escape(prow[0].get('kind', ''))} · {path} · "
             f"<a href='#contents'>contents</a></span></h3><p class='meta'>{desc}</p>"]
    if drawn is not None:
        figs = drawn[problem]
        parts.append("<div class='figs'>")
        if figs.scene:
            parts.append(_img(figs.scene, f"{problem}: robot and scene", "scene"))
        parts.append(_img(figs.stats, f"{problem}: solve time and path length"))
        sol = figs.solutions
        legend = html.escape(json.dumps(list(sol.legend)), quote=True)
        parts.append(_img(sol.png, f"{problem}: solutions of {', '.join(sol.legend) or 'no planner'}",
                          data=f" data-legend=\"{legend}\""))
        if figs.progress:
            parts.append(_img(figs.progress, f"{problem}: best cost over time"))
        parts.append("</div>")
        parts.append(f"<p class='note'>solution figure: {html.escape(sol.note)}</p>")
    parts.append(f"<details><summary>runs ({len(prow)})</summary>"
                 f"{_runs_table(prow, 'runs-' + _anchor(problem))}</details></div>")
    return "".join(parts)


def render_report(comparison: Any, figures: bool = True, reveal_host: bool = False) -> str:
    """The report's HTML text. ``reveal_host``: also write the host name and absolute paths."""
    rows = comparison.rows()
    groups = summarize(rows)
    counts = comparison.counts()
    suite = comparison.suite
    when = _dt.datetime.now().strftime("%Y-%m-%d %H:%M")
    host = f" on {html.escape(socket.gethostname())}" if reveal_host else ""
    parts = ["<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
             f"<title>motionkit comparison: {html.escape(suite.name)}</title>",
             f"<style>{CSS}</style></head><body>",
             f"<h1>motionkit comparison: {html.escape(suite.name)}</h1>",
             f"<p class='meta'>{html.escape(suite.description)}</p>",
             f"<p class='meta'>{when}{host} · executor "
             f"{html.escape(comparison.executor)} × {comparison.workers} · wall time "
             f"{comparison.wall_time_s:.1f} s · {comparison.computed} runs computed, "
             f"{comparison.reused} resumed</p>",
             f"<p class='meta'>{html.escape(_repeat_note(rows))}</p>",
             "<p class='totals'>" + f"<span><b>{len(rows)}</b> runs</span>"
             + f"<span><b>{len({r['problem'] for r in rows})}</b> problems</span>"
             + "".join(_badge(s, c) for s, c in sorted(counts.items())) + "</p>"]
    if comparison.plan.load_failures:
        items = "".join(f"<li><code>{html.escape(f.path if reveal_host else Path(f.path).name)}</code>: "
                        f"{html.escape(f.message)}</li>" for f in comparison.plan.load_failures)
        parts.append(f"<h2>Problems that failed to load</h2><ul>{items}</ul>")
    if comparison.plan.skipped:
        items = "".join(f"<li>{html.escape(s)}</li>" for s in comparison.plan.skipped)
        parts.append(f"<details><summary>Skipped problems ({len(comparison.plan.skipped)})</summary>"
                     f"<ul>{items}</ul></details>")
    loaded_by_name = {p.name: p for p in comparison.plan.problems.values()}
    ids = {(r["problem"], r["planner"]): r["planner_id"] for r in rows}
    for g in groups:
        loaded = loaded_by_name.get(g["problem"])
        expected = getattr(loaded, "expected", None) if loaded is not None else None
        if expected is not None and hasattr(expected, "for_planner"):
            g["expected_status"] = expected.for_planner(ids[(g["problem"], g["planner"])]).status
    problems = list(dict.fromkeys(r["problem"] for r in rows))
    parts.append("<h2 id='contents'>Problems</h2><ol class='toc'>" + "".join(
        f"<li><a href='#p-{_anchor(p)}'>{html.escape(p)}</a></li>" for p in problems) + "</ol>")
    parts.append("<h2>Success rate per problem and planner</h2>")
    parts.append(_summary_table(groups))
    if figures:
        parts.append("<h2>Runs by status per planner</h2>")
        parts.append(_img(plot_status_bars(rows), "runs by status per planner"))
        parts.append("<h2>Solve time over the suite (CDF)</h2>")
        parts.append(_img(plot_time_cdf(rows), "CDF of solve time"))
    parts.append("<h2>Problem by problem</h2>")
    drawn = render_figures(comparison, rows, problems, workers=min(2, os.cpu_count() or 1)) if figures else None
    from .view_report import ReportViews

    views = ReportViews() if figures else None  # one 3-D replay per problem, one motion per planner
    for problem in problems:
        prow = [r for r in rows if r["problem"] == problem]
        parts.append(_problem_section(problem, prow, loaded_by_name.get(problem), drawn, reveal_host))
        if views is not None:
            parts.append(views.block(loaded_by_name.get(problem), prow, comparison.records))
    parts.append("<p class='note'>Generated by motionkit compare. Per-run JSON in runs/, all rows in "
                 "results.csv, OMPL benchmark logs and a Planner Arena database in benchmark/.</p>")
    if views is not None:
        parts.append(views.assets())
    parts.append(f"<script>{SCRIPT}</script></body></html>")
    return "\n".join(parts)


def write_report(comparison: Any, path: Path, figures: bool = True, reveal_host: bool = False) -> Path:
    """Write the HTML report to ``path`` (atomically) and return the path."""
    path = Path(path)
    text = render_report(comparison, figures=figures, reveal_host=reveal_host)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)
    return path
