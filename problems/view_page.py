"""The self-contained HTML of the 3-D replay: vendored three.js, the viewer script, the scene JSON.

Nothing is fetched: the three.js bundle (``static/three_bundle.min.js``, see ``static/README.md``)
and ``static/viewer.js`` are inlined, meshes travel inside the scene JSON. ``view_page`` is a
whole page for one scene (``motionkit solve/show --view``); a page with several viewers (the
comparison report) puts ``viewer_assets()`` once and ``viewer_block()`` per scene, sharing one
``MeshTable`` through ``mesh_table_block()``.
"""

from __future__ import annotations

import html
import json
from functools import cache
from pathlib import Path

from .view import MeshTable, ViewScene, scene_payload

STATIC = Path(__file__).resolve().parent / "static"
"""The vendored three.js bundle and the viewer script (package data)."""

VIEWER_CSS = """
.mk-view{font:12px -apple-system,'Segoe UI',Helvetica,Arial,sans-serif;color:#223;margin:6px 0}
.mk-view:empty{height:var(--mk-height,420px);background:#f3f5f8;border:1px solid #dde2e8;border-radius:4px}
.mk-view .mk-canvas{width:100%;height:var(--mk-height,420px);border:1px solid #dde2e8;border-radius:4px;
  overflow:hidden;background:#f3f5f8}
.mk-view .mk-bar{display:flex;align-items:center;gap:8px;margin:4px 0}
.mk-view .mk-slider{flex:1} .mk-view .mk-time{min-width:150px;font-variant-numeric:tabular-nums}
.mk-view .mk-play{min-width:56px}
.mk-view .mk-legend{display:flex;flex-wrap:wrap;gap:4px 14px}
.mk-view .mk-item{display:inline-flex;align-items:center;gap:4px;cursor:pointer}
.mk-view .mk-swatch{display:inline-block;width:12px;height:12px;border-radius:2px}
.mk-view .mk-item-note,.mk-view .mk-note{color:#777}
"""

ERROR_HOOK = """
(function(){var n=0;function bump(m){n++;document.documentElement.setAttribute('data-errors',String(n));
var b=document.body;if(b){b.setAttribute('data-errors',String(n));b.setAttribute('data-last-error',String(m));}}
window.addEventListener('error',function(e){bump(e.message||'error');});
window.addEventListener('unhandledrejection',function(e){bump(String(e.reason));});
var ce=console.error;console.error=function(){bump(Array.prototype.join.call(arguments,' '));
return ce.apply(console,arguments);};})();
"""
"""Counts uncaught errors, rejections and console.error calls into ``data-errors`` (read by tests)."""


@cache
def _static(name: str) -> str:
    path = STATIC / name
    try:
        return path.read_text(encoding="utf-8")
    except OSError as exc:
        raise FileNotFoundError(f"the 3-D viewer's {name} is missing from {STATIC} (a broken install?)") from exc


def _script_json(value: object) -> str:
    """JSON safe inside a <script> element (no ``</``, no ``<!--``)."""
    return json.dumps(value, separators=(",", ":")).replace("</", "<\\/").replace("<!--", "<\\!--")


def viewer_assets() -> str:
    """The style, the error hook, three.js and the viewer script: once per page, before ``</body>``
    and after every ``viewer_block`` (the viewer mounts them when the document is parsed)."""
    return (f"<style>{VIEWER_CSS}</style>\n<script>{ERROR_HOOK}</script>\n"
            f"<script>{_static('three_bundle.min.js')}</script>\n<script>{_static('viewer.js')}</script>")


def viewer_block(scene: ViewScene, element_id: str, meshes: MeshTable | None = None, height_px: int = 420) -> str:
    """A viewer element and its scene JSON. With ``meshes``, the scene's meshes go into that
    shared table (write it with ``mesh_table_block``); without, they are embedded in the scene."""
    data_id = f"{element_id}-data"
    payload = scene_payload(scene, meshes)
    return (f'<div class="mk-view" id="{html.escape(element_id)}" data-scene="{html.escape(data_id)}" '
            f'style="--mk-height:{int(height_px)}px"></div>\n'
            f'<script type="application/json" id="{html.escape(data_id)}">{_script_json(payload)}</script>')


def mesh_table_block(meshes: MeshTable) -> str:
    """The shared mesh table of a page with several viewers."""
    return f'<script type="application/json" id="mk-meshes">{_script_json(meshes.entries)}</script>'


PAGE_CSS = """
html,body{margin:0;height:100%;background:#fff}
body{display:flex;flex-direction:column;padding:8px 12px;box-sizing:border-box}
h1{font:600 15px -apple-system,'Segoe UI',Helvetica,Arial,sans-serif;margin:0 0 4px}
.mk-view{flex:1;display:flex;flex-direction:column} .mk-view .mk-canvas{flex:1;height:auto;min-height:240px}
"""


def view_page(scene: ViewScene) -> str:
    """A whole HTML page replaying ``scene``; it opens from file:// with no network."""
    return ("<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
            f"<title>{html.escape(scene.title)} · motionkit 3-D replay</title>"
            f"<style>{PAGE_CSS}</style></head><body>\n<h1>{html.escape(scene.title)}</h1>\n"
            f"{viewer_block(scene, 'mk-view-0')}\n{viewer_assets()}\n</body></html>\n")


def write_view(scene: ViewScene, path: str | Path) -> Path:
    """Write ``view_page(scene)`` to ``path`` (atomically) and return the path."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(view_page(scene), encoding="utf-8")
    tmp.replace(path)
    return path
