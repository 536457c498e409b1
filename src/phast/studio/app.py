"""The studio's web application: the HTTP API of docs/design.md §13 and the page.

:func:`create_app` builds it (FastAPI) for a workspace and a token. The contract's routes:

``GET /api/palette``
    :meth:`PALETTE.describe() <phast.palette.registry.Registry.describe>`, the list
    ``phast palette --json`` prints.
``POST /api/check`` ``{"xml", "file"?, "scene"?, "strict"?}``
    :meth:`TreeCheck.to_json() <phast.analysis.check.TreeCheck.to_json>`, one entry of
    ``phast check --json``.
``GET /api/trees``, ``GET /api/trees/{path}``, ``PUT /api/trees/{path}`` ``{"xml"}``
    the workspace's tree files (:class:`~phast.studio.workspace.Workspace`: a path that
    leaves the workspace or is not ``.xml`` is refused with 400 and nothing is written);
``POST /api/runs`` ``{"tree", "sim", "operator", ...}`` → ``{"id"}``, ``WS /api/runs/{id}``
    a run (:mod:`phast.studio.runs`) and its stream (:mod:`phast.studio.stream`); the socket
    takes ``{"type": "input", "axes": [...], "buttons": [...]}``, ``{"type": "stop"}`` and
    also ``pause`` and ``resume``.

And beyond it, for the page: ``POST /api/map`` (the phase map as SVG, drawn as ``phast check
--map`` draws it), ``GET /api/palette/model`` (the ``TreeNodesModel`` files carry),
``GET /api/scenes``, ``GET /api/templates``, ``GET /api/options`` (simulations, operator
presets, baselines), ``GET /api/runs/{id}`` and ``GET /api/runs/{id}/report/{file}``.

Every ``/api`` route and the page need the token, websockets the studio's own Origin
(:mod:`phast.studio.auth`); bodies over 2 MiB are refused (:mod:`phast.studio.limits`).
Checks, maps and file access run in worker threads; the event loop only moves messages.
"""

from __future__ import annotations

import asyncio
import json
import re
import xml.etree.ElementTree as ET
from contextlib import asynccontextmanager
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from fastapi import FastAPI, HTTPException, WebSocket, WebSocketDisconnect
from fastapi.responses import FileResponse, JSONResponse, Response
from fastapi.staticfiles import StaticFiles
from pydantic import BaseModel, Field

from phast.analysis.check import TreeCheck, check_tree, check_tree_text
from phast.baselines.registry import BASELINES
from phast.colours import NO_PHASE, PHASE_CYCLE
from phast.devices.keyboard import KEYS, RAMP_S, RAMP_START
from phast.formats.btcpp import tree_nodes_model
from phast.inputs.browser import LINKS
from phast.inputs.registry import PRESETS
from phast.palette.registry import PALETTE
from phast.robots.registry import simulation_names
from phast.scene import Scene, SceneError, load_scene
from phast.studio.auth import Guard
from phast.studio.limits import BodyLimit
from phast.studio.plotting import phase_map_svg
from phast.studio.runs import BROWSER, Run, RunError, RunManager, RunRequest
from phast.studio.templates import templates
from phast.studio.vendor import VendorError, three_version, vendor_file
from phast.studio.workspace import Workspace, WorkspaceError

DEFAULT_SCENE = "default"
"""How the API names the packaged default scene (workspace scenes are ``.toml`` paths)."""
LINGER_S = 5.0
"""How long a run goes on after its last watcher left (a page reload comes back in time)."""
MAX_AXES = 16
MAX_BUTTONS = 32
REPORT_FILE = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")

STATIC = resources.files("phast.studio") / "static"


@dataclass(frozen=True)
class StudioSettings:
    """What a studio serves: the workspace, the token, and the port and host names it is
    reached at (for the Origin check; ``hosts`` ``None``: any)."""

    workspace: Workspace
    token: str
    port: int
    hosts: frozenset[str] | None
    reports_root: Path


class CheckBody(BaseModel):
    xml: str
    file: str = "<editor>"
    scene: str | None = None
    strict: bool = False


class MapBody(BaseModel):
    xml: str
    scene: str | None = None
    features: list[str] | None = None


class SaveBody(BaseModel):
    xml: str


class RunBody(BaseModel):
    tree: str
    sim: str = "kinematic"
    operator: str = "joystick"
    scene: str | None = None
    seed: int = 0
    rate: float = Field(100.0, description="tick rate, Hz")
    duration: float | None = Field(None, description="trial duration, s")
    xml: str | None = None


def create_app(settings: StudioSettings) -> Any:
    """The studio as an ASGI application (FastAPI inside the token guard and body limit)."""
    workspace = settings.workspace
    runs = RunManager(workspace, settings.reports_root)

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> Any:
        yield
        await asyncio.to_thread(runs.stop_all)

    app = FastAPI(title="PHAST Studio", lifespan=lifespan, docs_url=None, redoc_url=None,
                  openapi_url=None)
    app.state.runs = runs
    app.state.settings = settings

    def scene_for(name: str | None) -> tuple[Scene | None, str]:
        if name is None or name == "":
            return None, ""
        if name == DEFAULT_SCENE:
            return load_scene(), "the default scene"
        try:
            return load_scene(workspace.resolve(name, ".toml")), name
        except WorkspaceError as exc:
            raise HTTPException(400, str(exc)) from None
        except SceneError as exc:
            raise HTTPException(400, str(exc)) from None

    def relative_files(data: Any) -> Any:
        root = str(workspace.root) + "/"
        if isinstance(data, dict):
            return {k: (v[len(root):] if k == "file" and isinstance(v, str)
                        and v.startswith(root) else relative_files(v)) for k, v in data.items()}
        if isinstance(data, list):
            return [relative_files(v) for v in data]
        return data

    def check_saved(rel: str, scene: str | None) -> dict[str, Any]:
        the_scene, scene_name = scene_for(scene)
        result: TreeCheck = check_tree(str(workspace.resolve(rel)), the_scene,
                                       scene_name=scene_name)
        out = relative_files(result.to_json())
        out["file"] = rel
        return dict(out)

    # --- the page ------------------------------------------------------------------------
    @app.get("/", include_in_schema=False)
    def index() -> Response:
        return Response((STATIC / "index.html").read_bytes(), media_type="text/html",
                        headers=_page_headers())

    app.mount("/static", StaticFiles(directory=str(STATIC)), name="static")

    @app.get("/vendor/{name}", include_in_schema=False)
    def vendor(name: str) -> Response:
        try:
            data, media = vendor_file(name)
        except VendorError as exc:
            raise HTTPException(404, str(exc)) from None
        return Response(data, media_type=media, headers={"cache-control": "max-age=86400"})

    # --- palette and checks --------------------------------------------------------------
    @app.get("/api/palette")
    def palette() -> list[dict[str, Any]]:
        return PALETTE.describe()

    @app.get("/api/palette/model")
    def palette_model() -> dict[str, str]:
        model = tree_nodes_model()
        ET.indent(model, space="  ", level=1)
        return {"xml": ET.tostring(model, encoding="unicode")}

    @app.post("/api/check")
    def check(body: CheckBody) -> dict[str, Any]:
        the_scene, scene_name = scene_for(body.scene)
        return check_tree_text(body.xml, body.file, the_scene, scene_name=scene_name,
                               strict=body.strict).to_json()

    @app.post("/api/map")
    def phase_map(body: MapBody) -> Response:
        the_scene, scene_name = scene_for(body.scene)
        result = check_tree_text(body.xml, "<editor>", the_scene, scene_name=scene_name)
        if result.coverage is None:
            return JSONResponse({"detail": "the tree is not valid: no phase map",
                                 "check": result.to_json()}, status_code=422)
        try:
            svg = phase_map_svg(result.coverage, body.features)
        except ValueError as exc:
            raise HTTPException(400, str(exc)) from None
        return Response(svg, media_type="image/svg+xml", headers={"cache-control": "no-store"})

    # --- the workspace -------------------------------------------------------------------
    @app.get("/api/trees")
    def trees() -> list[dict[str, str]]:
        return [{"path": p} for p in workspace.trees()]

    @app.get("/api/trees/{path:path}")
    def read_tree(path: str, scene: str | None = None) -> dict[str, Any]:
        try:
            text = workspace.read(path)
        except WorkspaceError as exc:
            raise HTTPException(400, str(exc)) from None
        except FileNotFoundError as exc:
            raise HTTPException(404, str(exc)) from None
        return {"path": path, "xml": text, "check": check_saved(path, scene)}

    @app.put("/api/trees/{path:path}")
    def save_tree(path: str, body: SaveBody, scene: str | None = None) -> dict[str, Any]:
        try:
            workspace.save(path, body.xml)
        except WorkspaceError as exc:
            raise HTTPException(400, str(exc)) from None
        return check_saved(path, scene)

    @app.get("/api/scenes")
    def scenes() -> list[dict[str, Any]]:
        out = [_scene_entry(DEFAULT_SCENE, load_scene())]
        for rel in workspace.files(".toml"):
            try:
                out.append(_scene_entry(rel, load_scene(workspace.resolve(rel, ".toml"))))
            except (SceneError, WorkspaceError) as exc:
                # a broken scene is listed with what is wrong; other TOML files are not scenes
                if "[table]" in workspace.read(rel, ".toml"):
                    out.append({"path": rel, "error": str(exc)})
        return out

    @app.get("/api/templates")
    def template_list(scene: str | None = DEFAULT_SCENE) -> list[dict[str, str]]:
        the_scene, _ = scene_for(scene or DEFAULT_SCENE)
        assert the_scene is not None
        return [{"key": t.key, "title": t.title, "description": t.description, "xml": t.xml}
                for t in templates(the_scene)]

    @app.get("/api/options")
    def options() -> dict[str, Any]:
        presets = [{"name": n, "description": PRESETS.get(n).description}
                   for n in PRESETS.names()]
        return {"sims": simulation_names(), "operators": presets, "browser": BROWSER,
                "baselines": BASELINES.names(), "three": three_version(),
                "keys": [list(row) for row in KEYS],
                "key_ramp": {"start": RAMP_START, "seconds": RAMP_S},
                "phase_colours": list(PHASE_CYCLE), "no_phase_colour": NO_PHASE}

    # --- runs ----------------------------------------------------------------------------
    @app.post("/api/runs")
    async def create_run(body: RunBody) -> dict[str, str]:
        request = RunRequest(tree=body.tree, sim=body.sim, operator=body.operator,
                             scene=None if body.scene in (None, "", DEFAULT_SCENE)
                             else body.scene, seed=body.seed, rate_hz=body.rate,
                             duration_s=body.duration, xml=body.xml)
        try:  # reads a tree and a scene file: quick, and the runs are the event loop's to change
            run = runs.create(request, asyncio.get_running_loop())
        except RunError as exc:
            raise HTTPException(400, str(exc)) from None
        return {"id": run.id}

    @app.get("/api/runs/{run_id}")
    def run_state(run_id: str) -> dict[str, Any]:
        run = runs.get(run_id)
        if run is None:
            raise HTTPException(404, f"no run {run_id}")
        return {"id": run.id, "state": run.state, "t": run.stream.last_t, "frames": run.stream.frames,
                "result": run.result, "error": run.error}

    @app.get("/api/runs/{run_id}/report/{name}")
    def run_report(run_id: str, name: str) -> Response:
        run = runs.get(run_id)
        if run is None or not REPORT_FILE.fullmatch(name):
            raise HTTPException(404, "no such report file")
        path = run.report_dir / name
        if not path.is_file():
            raise HTTPException(404, "no such report file (yet)")
        return FileResponse(path, headers={"cache-control": "no-store"})

    @app.websocket("/api/runs/{run_id}")
    async def run_socket(ws: WebSocket, run_id: str) -> None:
        run = runs.get(run_id)
        await ws.accept()
        if run is None:
            await ws.send_text(json.dumps({"type": "error", "message": f"no run {run_id}"}))
            await ws.close(code=4404)
            return
        watcher = run.watch()
        sender = asyncio.create_task(_send(ws, watcher))
        try:
            while True:
                text = await ws.receive_text()
                reply = _handle(run, text)
                if reply is not None:
                    await ws.send_text(json.dumps({"type": "error", "message": reply}))
        except WebSocketDisconnect:
            pass
        finally:
            sender.cancel()
            run.unwatch(watcher)
            if not run.watchers:
                asyncio.get_running_loop().call_later(LINGER_S, _stop_if_unwatched, run)

    guarded = Guard(BodyLimit(app), settings.token, settings.port, settings.hosts)
    return guarded


def _page_headers() -> dict[str, str]:
    return {"cache-control": "no-store", "x-content-type-options": "nosniff",
            "content-security-policy": "default-src 'self'; img-src 'self' blob: data:; "
            "style-src 'self'; script-src 'self'; connect-src 'self'; frame-src 'self'; "
            "frame-ancestors 'none'; base-uri 'none'; form-action 'none'"}


def _scene_entry(path: str, scene: Scene) -> dict[str, Any]:
    world = scene.build_world()
    return {"path": path, "name": scene.name, "task": scene.task, "grasped": scene.grasped,
            "goals": list(scene.goals), "paths": [p.name for p in scene.paths],
            "obstacles": [o.name for o in scene.obstacles()],
            "objects": [{"name": n, "keypoints": sorted(world.get(n).keypoints),
                         "position": list(world.get(n).pose.position)}
                        for n in world.names()]}


async def _send(ws: WebSocket, watcher: Any) -> None:
    try:
        while True:
            for message in await watcher.next_batch():
                await ws.send_text(message)
    except (WebSocketDisconnect, RuntimeError, asyncio.CancelledError):
        return


def _handle(run: Run, text: str) -> str | None:
    """Act on one message of the page; what was wrong with it, or ``None``."""
    try:
        message = json.loads(text)
    except ValueError:
        return "not JSON"
    if not isinstance(message, dict):
        return "a message is a JSON object with a type"
    kind = message.get("type")
    if kind == "input":
        if run.request.operator != BROWSER:
            return (f"this run's operator is {run.request.operator}; input is taken only from "
                    f"runs whose operator is {BROWSER!r}")
        link = LINKS.get(run.id)
        if link is None:  # the run is over: nothing reads input any more
            return None
        axes = message.get("axes")
        buttons = message.get("buttons", [])
        if not isinstance(axes, list) or not 0 < len(axes) <= MAX_AXES:
            return f"input needs 'axes', a list of at most {MAX_AXES} numbers"
        if not isinstance(buttons, list) or len(buttons) > MAX_BUTTONS:
            return f"'buttons' is a list of at most {MAX_BUTTONS} names"
        link.push(axes, buttons)
        if "stop" in buttons:
            run.stop()
        return None
    if kind == "stop":
        run.stop()
    elif kind == "pause":
        run.pause()
    elif kind == "resume":
        run.resume()
    else:
        return f"unknown message type {kind!r} (input, stop, pause, resume)"
    return None


def _stop_if_unwatched(run: Run) -> None:
    if not run.watchers and run.active:
        run.stop()


__all__ = ["DEFAULT_SCENE", "StudioSettings", "create_app"]
