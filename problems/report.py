"""The self-contained HTML report of a comparison (inline CSS and base64 PNG, no JavaScript).

Sections: totals; a table per problem × planner (success rate, median solve time, path length,
cost, validation verdict); a CDF of solve time over the suite (one panel per problem kind,
one line per planner); per problem the box plots of solve time and path length by planner
and a figure of the solutions; then every run with its status and message.

Solution figures come from a kind's plot hook when its module defines one:
``plot_results(loaded, results: list[Result], fig: matplotlib.figure.Figure) -> None`` in the
module that registers the kind (``motionkit.problems.kinds.<module>``). Without a hook (or if
it raises) ``plot_solutions`` draws what the solutions hold: a C-space grid, x-y or joint
paths, joint trajectories over time, or the set of IK solutions.
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import io
import os
import socket
import statistics
from importlib import import_module
from pathlib import Path
from typing import Any

import numpy as np
from motionkit.planners.result import Result

STATUS_COLORS = {"solved": "#2e7d32", "failed": "#f9a825", "infeasible": "#ef6c00",
                 "timeout": "#6a1b9a", "error": "#c62828"}


def _median(values: list[float | None]) -> float | None:
    vals = [v for v in values if v is not None]
    return statistics.median(vals) if vals else None


def summarize(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Group rows by (problem, planner) in first-seen order.

    Each group: ``problem``, ``kind``, ``planner``, ``n``, ``n_solved``, ``success`` (0..1),
    ``statuses`` (status -> count), ``median_time`` (s, over all runs), ``median_path_length``,
    ``median_cost`` (over solved runs), ``n_valid``, ``n_validated``, ``checked_at``.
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


SECOND_PANEL = (("path length", "path_length"), ("duration (s)", "duration_s"), ("cost", "cost"),
                ("IK solutions", "n_solutions"))


def plot_problem_stats(rows: list[dict[str, Any]]) -> str | None:
    """Box plots by planner: solve time (all runs) and, over solved runs, the path length (or,
    when no run has one, the trajectory duration, the cost or the number of IK solutions).
    Returns base64 PNG."""
    planners = list(dict.fromkeys(r["planner"] for r in rows))
    if not planners:
        return None
    fig = _figure(8.0, 2.6 + 0.05 * len(planners))
    solved = [r for r in rows if r["status"] == "solved"]
    second = next((p for p in SECOND_PANEL if any(r.get(p[1]) is not None for r in solved)), SECOND_PANEL[0])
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
        ax.set_title(title, fontsize=9)
        ax.tick_params(axis="x", labelsize=7)
        ax.grid(alpha=0.3, axis="x")
        if not positions:
            ax.text(0.5, 0.5, "no values", transform=ax.transAxes, ha="center", va="center", color="gray")
    fig.tight_layout()
    return _png(fig)


def _array(value: Any) -> np.ndarray | None:
    if not isinstance(value, list) or not value:
        return None
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return None
    return arr


def _grid(value: Any) -> np.ndarray | None:
    """A 2-D occupancy grid: a nested list, or ``{"shape", "packed_bits_b64"}`` (numpy packbits)."""
    if isinstance(value, dict) and "packed_bits_b64" in value and "shape" in value:
        try:
            shape = tuple(int(n) for n in value["shape"])
            bits = np.unpackbits(np.frombuffer(base64.b64decode(value["packed_bits_b64"]), np.uint8))
            return bits[: int(np.prod(shape))].reshape(shape).astype(bool)
        except (ValueError, TypeError):
            return None
    grid = _array(value)
    return grid if grid is not None and grid.ndim == 2 else None


def _times(solution: dict[str, Any]) -> np.ndarray | None:
    for key in ("t", "times", "time"):
        t = _array(solution.get(key))
        if t is not None and t.ndim == 1:
            return t
    return None


def plot_solutions(loaded: Any, results: list[Result], fig: Any) -> bool:
    """Generic figure of solutions (the fallback of kinds without a plot hook).

    Draws from the first kind of content found: ``solution["colliding"]`` (2-D C-space grid,
    a nested list or numpy-packed bits, with ``axes`` [[first, last, n], ...] and ``path`` on
    top), ``path`` (x-y for 2-column paths, else joint value against waypoint index),
    ``t``/``times`` + ``q`` (joint positions over time), ``solutions`` (each IK solution as a
    line over the joint index). Returns False when nothing could be drawn.
    """
    solved = [r for r in results if r.solved and r.solution] or [r for r in results if r.solution]
    if not solved:
        return False
    ax = fig.add_subplot(1, 1, 1)
    first = solved[0].solution
    grid = _grid(first.get("colliding"))
    colors = [f"C{i}" for i in range(10)]
    if grid is not None:
        axes = _array(first.get("axes"))
        extent = None
        if axes is not None and axes.shape == (2, 3):
            extent = (axes[0, 0], axes[0, 1], axes[1, 0], axes[1, 1])
        ax.imshow(grid.T, origin="lower", cmap="Greys", extent=extent, aspect="auto", interpolation="nearest")
        for i, r in enumerate(solved[:6]):
            path = _array(r.solution.get("path"))
            if path is not None and path.ndim == 2 and path.shape[1] >= 2:
                ax.plot(path[:, 0], path[:, 1], color=colors[i % 10], lw=1.5, label=r.planner)
        joints = _array(first.get("joints"))
        names = [f"q{int(j) + 1}" for j in joints] if joints is not None and joints.size == 2 else ["q1", "q2"]
        ax.set_xlabel(f"{names[0]} (rad)")
        ax.set_ylabel(f"{names[1]} (rad)")
        ax.set_title("C-space (black: colliding)", fontsize=9)
    elif any(_array(r.solution.get("path")) is not None for r in solved):
        planar = getattr(loaded, "kind", "") == "mobile_plan"
        for i, r in enumerate(solved[:6]):
            path = _array(r.solution.get("path"))
            if path is None or path.ndim != 2:
                continue
            if planar or path.shape[1] == 2:
                ax.plot(path[:, 0], path[:, 1], color=colors[i % 10], lw=1.5, label=r.planner)
                ax.plot(path[[0, -1], 0], path[[0, -1], 1], "o", color=colors[i % 10], ms=4)
                ax.set_aspect("equal", adjustable="datalim")
                ax.set_xlabel("x" if planar else "q1")
                ax.set_ylabel("y" if planar else "q2")
            else:
                s = np.linspace(0.0, 1.0, len(path))
                for j in range(path.shape[1]):
                    ax.plot(s, path[:, j], color=colors[i % 10], lw=1.0, alpha=0.8,
                            label=r.planner if j == 0 else None)
                ax.set_xlabel("waypoint (normalised index)")
                ax.set_ylabel("joint value")
        ax.set_title("paths", fontsize=9)
    elif any(_times(r.solution) is not None and _array(r.solution.get("q")) is not None for r in solved):
        for i, r in enumerate(solved[:6]):
            t, q = _times(r.solution), _array(r.solution.get("q"))
            if t is None or q is None:
                continue
            q = q.reshape(len(t), -1) if q.size % max(len(t), 1) == 0 else q
            for j in range(q.shape[1] if q.ndim == 2 else 1):
                ax.plot(t, q[:, j] if q.ndim == 2 else q, color=colors[i % 10], lw=1.0,
                        label=r.planner if j == 0 else None)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("joint position")
        ax.set_title("trajectories", fontsize=9)
    elif any(_array(r.solution.get("solutions", r.solution.get("configurations"))) is not None for r in solved):
        for i, r in enumerate(solved[:6]):
            sols = _array(r.solution.get("solutions", r.solution.get("configurations")))
            if sols is None or sols.ndim != 2:
                continue
            for k, q in enumerate(sols):
                ax.plot(np.arange(1, q.size + 1), q, "-o", ms=3, color=colors[i % 10], alpha=0.7,
                        label=f"{r.planner} ({len(sols)})" if k == 0 else None)
        ax.set_xlabel("joint")
        ax.set_ylabel("value")
        ax.set_title("IK solutions", fontsize=9)
    else:
        return False
    ax.grid(alpha=0.3)
    handles, _ = ax.get_legend_handles_labels()
    if handles:
        ax.legend(fontsize=6)
    return True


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


def plot_problem_solutions(loaded: Any, records: list[dict[str, Any]]) -> tuple[str | None, str]:
    """(base64 PNG or None, a note on where the figure came from)."""
    results = []
    for rec in records:
        try:
            results.append(Result.from_dict(rec))
        except (KeyError, ValueError, TypeError):
            continue
    hook = plot_hook_for(getattr(loaded, "kind", "")) if loaded is not None else None
    note = ""
    if hook is not None:
        fig = _figure(6.0, 3.6)
        try:
            hook(loaded, results, fig)
            return _png(fig), f"{loaded.kind} plot hook"
        except Exception as exc:  # noqa: BLE001 - a broken hook must not lose the report
            import matplotlib.pyplot as plt

            plt.close(fig)
            note = f"plot hook failed ({type(exc).__name__}: {exc}); generic figure. "
    fig = _figure(6.0, 3.6)
    if plot_solutions(loaded, results, fig):
        return _png(fig), note + "generic figure"
    import matplotlib.pyplot as plt

    plt.close(fig)
    return None, note + "no solution to draw"


def plot_problem_scene(loaded: Any) -> str | None:
    """The robot and scene of a problem (``motionkit.problems.plot.plot_problem``), base64 PNG;
    None when the problem has neither a robot nor obstacles or the drawing fails."""
    if loaded is None or (getattr(loaded, "robot", None) is None and not getattr(loaded, "obstacles", None)):
        return None
    import tempfile

    try:
        from motionkit.problems.plot import plot_problem
    except ImportError:
        return None
    with tempfile.TemporaryDirectory(prefix="motionkit-report-") as tmp:
        out = Path(tmp) / "scene.png"
        try:
            plot_problem(loaded, out)
        except Exception:  # noqa: BLE001 - a problem the scene plot cannot draw keeps its other figures
            import matplotlib.pyplot as plt

            plt.close("all")
            return None
        return base64.b64encode(out.read_bytes()).decode("ascii")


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


def _summary_table(groups: list[dict[str, Any]]) -> str:
    head = ("<tr><th>problem</th><th>kind</th><th>planner</th><th>success</th><th>statuses</th><th>expected</th>"
            "<th>median time (s)</th><th>median path length</th><th>median cost</th><th>validation</th></tr>")
    body = []
    for g in groups:
        width = int(round(60 * g["success"]))
        bar = (f'<span class="bar" style="width:{width}px"></span>'
               f'<span class="bar0" style="width:{60 - width}px"></span> {g["n_solved"]}/{g["n"]}')
        statuses = "".join(_badge(s, c) for s, c in sorted(g["statuses"].items()))
        body.append(
            f"<tr><td><a href='#p-{_anchor(g['problem'])}'>{html.escape(g['problem'])}</a></td>"
            f"<td>{html.escape(g['kind'])}</td><td>{html.escape(g['planner'])}</td><td class='nw'>{bar}</td>"
            f"<td>{statuses}</td><td>{_expected(g)}</td><td class='num'>{_fmt(g['median_time'])}</td>"
            f"<td class='num'>{_fmt(g['median_path_length'])}</td>"
            f"<td class='num'>{_fmt(g['median_cost'])}</td>"
            f"<td>{_verdict(g)}</td></tr>")
    return f"<table>{head}{''.join(body)}</table>"


def _runs_table(rows: list[dict[str, Any]]) -> str:
    head = ("<tr><th>planner</th><th>seed</th><th>status</th><th>solve time (s)</th><th>wall (s)</th>"
            "<th>path length</th><th>cost</th><th>duration (s)</th><th>IK sols</th><th>valid</th>"
            "<th>clearance (m)</th><th>message</th></tr>")
    body = []
    for r in rows:
        valid = "–" if r.get("valid") is None else ("✔" if r["valid"] else "✘")
        body.append(
            f"<tr><td>{html.escape(str(r['planner']))}</td><td class='num'>{_fmt(r['seed'])}</td>"
            f"<td>{_badge(r['status'])}</td><td class='num'>{_fmt(r['solve_time_s'])}</td>"
            f"<td class='num'>{_fmt(r['wall_time_s'])}</td><td class='num'>{_fmt(r['path_length'])}</td>"
            f"<td class='num'>{_fmt(r['cost'])}</td><td class='num'>{_fmt(r['duration_s'])}</td>"
            f"<td class='num'>{_fmt(r['n_solutions'])}</td><td>{valid}</td>"
            f"<td class='num'>{_fmt(r['min_clearance_m'])}</td>"
            f"<td class='msg'>{html.escape(r['message'] or '')}</td></tr>")
    return f"<table>{head}{''.join(body)}</table>"


def _anchor(name: str) -> str:
    return "".join(c if c.isalnum() else "-" for c in name)


def _img(b64: str | None, alt: str, cls: str = "") -> str:
    if not b64:
        return f'<p class="note">{html.escape(alt)}: no figure</p>'
    klass = f' class="{cls}"' if cls else ""
    return f'<img{klass} alt="{html.escape(alt)}" src="data:image/png;base64,{b64}">'


_FIGURE_JOB: tuple[Any, list[dict[str, Any]]] | None = None


def _figures_for(problem: str) -> tuple[str | None, str | None, str | None, str]:
    """(scene, stats, solutions PNG as base64, note) of one problem of ``_FIGURE_JOB``."""
    comparison, rows = _FIGURE_JOB
    loaded = next((p for p in comparison.plan.problems.values() if p.name == problem), None)
    prow = [r for r in rows if r["problem"] == problem]
    records = [comparison.records[r["key"]] for r in prow if r["key"] in comparison.records]
    solutions, note = plot_problem_solutions(loaded, records)
    return plot_problem_scene(loaded), plot_problem_stats(prow), solutions, note


def _quiet_crashes() -> None:
    """In a plotting process: no fatal-error traceback on the caller's stderr (the report says it)."""
    import faulthandler

    faulthandler.disable()


def render_figures(comparison: Any, rows: list[dict[str, Any]], problems: list[str],
                   workers: int = 2) -> dict[str, tuple[str | None, str | None, str | None, str]]:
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
    out: dict[str, tuple[str | None, str | None, str | None, str]] = {}

    def run(names: list[str], n: int) -> None:
        with ProcessPoolExecutor(max_workers=n, mp_context=ctx, initializer=_quiet_crashes) as pool:
            futures = {pool.submit(_figures_for, name): name for name in names}
            for fut in as_completed(futures):
                try:
                    out[futures[fut]] = fut.result()
                except BrokenProcessPool:
                    raise
                except Exception as exc:  # noqa: BLE001 - one problem's figures, not the report
                    out[futures[fut]] = (None, None, None, f"drawing failed: {type(exc).__name__}: {exc}")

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
                    out[name] = (None, None, None, "drawing the figures crashed the plotting process")
        return {p: out[p] for p in problems}
    finally:
        _FIGURE_JOB = None


def render_report(comparison: Any, figures: bool = True) -> str:
    """The report's HTML text."""
    rows = comparison.rows()
    groups = summarize(rows)
    counts = comparison.counts()
    suite = comparison.suite
    when = _dt.datetime.now().strftime("%Y-%m-%d %H:%M")
    parts = ["<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
             f"<title>motionkit comparison: {html.escape(suite.name)}</title>",
             f"<style>{CSS}</style></head><body>",
             f"<h1>motionkit comparison: {html.escape(suite.name)}</h1>",
             f"<p class='meta'>{html.escape(suite.description)}</p>",
             f"<p class='meta'>{when} on {html.escape(socket.gethostname())} · executor "
             f"{html.escape(comparison.executor)} × {comparison.workers} · wall time "
             f"{comparison.wall_time_s:.1f} s · {comparison.computed} runs computed, "
             f"{comparison.reused} resumed</p>",
             "<p class='totals'>" + f"<span><b>{len(rows)}</b> runs</span>"
             + f"<span><b>{len({r['problem'] for r in rows})}</b> problems</span>"
             + "".join(_badge(s, c) for s, c in sorted(counts.items())) + "</p>"]
    if comparison.plan.load_failures:
        items = "".join(f"<li><code>{html.escape(f.path)}</code>: {html.escape(f.message)}</li>"
                        for f in comparison.plan.load_failures)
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
    parts.append("<h2>Success rate per problem and planner</h2>")
    parts.append(_summary_table(groups))
    if figures:
        parts.append("<h2>Solve time over the suite (CDF)</h2>")
        parts.append(_img(plot_time_cdf(rows), "CDF of solve time"))
    parts.append("<h2>Problems</h2>")
    problems = list(dict.fromkeys(r["problem"] for r in rows))
    drawn = render_figures(comparison, rows, problems, workers=min(2, os.cpu_count() or 1)) if figures else {}
    from .view_report import ReportViews

    views = ReportViews() if figures else None
    for problem in problems:
        prow = [r for r in rows if r["problem"] == problem]
        loaded = loaded_by_name.get(problem)
        desc = html.escape(getattr(loaded, "description", "") or "") if loaded is not None else ""
        path = html.escape(str(getattr(loaded, "path", ""))) if loaded is not None else ""
        parts.append(f"<div class='problem' id='p-{_anchor(problem)}'><h3>{html.escape(problem)} "
                     f"<span class='note'>{html.escape(prow[0].get('kind', ''))} · {path}</span></h3>"
                     f"<p class='meta'>{desc}</p>")
        if figures:
            scene, stats, solutions, note = drawn[problem]
            parts.append("<div class='figs'>")
            if scene:
                parts.append(_img(scene, f"{problem}: robot and scene", "scene"))
            parts.append(_img(stats, f"{problem}: solve time and path length"))
            parts.append(_img(solutions, f"{problem}: solutions") + "</div>")
            parts.append(f"<p class='note'>solution figure: {html.escape(note)}</p>")
        if views is not None:
            parts.append(views.block(loaded, prow, comparison.records))
        parts.append(f"<details><summary>runs ({len(prow)})</summary>{_runs_table(prow)}</details></div>")
    parts.append("<p class='note'>Generated by motionkit compare. Per-run JSON in runs/, all rows in "
                 "results.csv, OMPL benchmark logs and a Planner Arena database in benchmark/.</p>")
    if views is not None:
        parts.append(views.assets())
    parts.append("</body></html>")
    return "\n".join(parts)


def write_report(comparison: Any, path: Path, figures: bool = True) -> Path:
    """Write the HTML report to ``path`` (atomically) and return the path."""
    path = Path(path)
    text = render_report(comparison, figures=figures)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)
    return path
