"""The 3-D replay inside the comparison report: one viewer per problem, one motion per planner.

``ReportViews`` collects the viewers of one report: ``block`` (per problem) returns the viewer
element and its scene, ``assets`` (once, at the end of the page) the shared mesh table, three.js
and the viewer script. Viewers are created only while on screen (browsers cap WebGL contexts).
"""

from __future__ import annotations

import html
from typing import Any

from motionkit.planners.result import Result

from .view import MeshTable
from .view_page import mesh_table_block, viewer_assets, viewer_block
from .view_problem import ViewError, problem_view


def representative_runs(records: list[dict[str, Any]], labels: list[str]) -> tuple[list[str], list[Result]]:
    """Per planner label (first-seen order), the run to replay: its first solved run, else its
    first run holding a solution, else its first run. ``records[i]`` is a run of ``labels[i]``."""
    best: dict[str, tuple[int, Result]] = {}
    for label, rec in zip(labels, records, strict=True):
        try:
            r = Result.from_dict(rec)
        except (KeyError, ValueError, TypeError):
            continue
        rank = 0 if r.solved else 1 if r.solution else 2
        if label not in best or rank < best[label][0]:
            best[label] = (rank, r)
    return list(best), [r for _, r in best.values()]


class ReportViews:
    """The viewers of one report, sharing one mesh table."""

    def __init__(self) -> None:
        self.meshes = MeshTable()
        self.count = 0

    def block(self, loaded: Any, rows: list[dict[str, Any]], records: dict[str, dict[str, Any]]) -> str:
        """The replay of one problem: ``rows`` its report rows (``planner``, ``key``), ``records``
        the run records by key. A note instead when the problem has nothing to show in 3-D."""
        if loaded is None:
            return ""
        runs = [r for r in rows if r.get("key") in records]
        names, runs = representative_runs([records[r["key"]] for r in runs], [r["planner"] for r in runs])
        try:
            scene = problem_view(loaded, runs, labels=names, title=f"{loaded.name}: one run per planner")
        except ViewError:
            return "<p class='note'>3-D replay: no robot or map to show</p>"
        except Exception as exc:  # noqa: BLE001 - a problem the viewer cannot draw keeps the rest of the report
            return f"<p class='note'>3-D replay failed: {html.escape(type(exc).__name__)}: {html.escape(str(exc))}</p>"
        self.count += 1
        return ("<p class='note'>3-D replay (drag to orbit, scroll to zoom; per planner its first solved run)</p>"
                + viewer_block(scene, f"mk-view-{self.count}", self.meshes, height_px=380))

    def assets(self) -> str:
        """The mesh table, three.js and the viewer script, once; empty when no viewer was added."""
        if not self.count:
            return ""
        return mesh_table_block(self.meshes) + "\n" + viewer_assets()
