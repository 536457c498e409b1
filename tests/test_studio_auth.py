"""Who may talk to the studio (phast.studio.auth, phast.studio.limits; docs/design.md §13):
the token (header, query, cookie), the Origin of websockets, the body limit, and the
workspace rule seen through the HTTP API — against the application and a served studio."""

from __future__ import annotations

import contextlib
import http.client
import json
import shutil
import socket
from pathlib import Path

import pytest
from starlette.testclient import TestClient, WebSocketDenialResponse

from phast.studio.app import StudioSettings, create_app
from phast.studio.auth import COOKIE
from phast.studio.workspace import Workspace
from studio_live import live_studio

ROOT = Path(__file__).resolve().parents[1]
TOKEN = "t0ken-for-tests"
BEARER = {"Authorization": f"Bearer {TOKEN}", "Content-Type": "application/json"}
MiB = 1024 * 1024


@pytest.fixture
def workspace(tmp_path: Path) -> Path:
    ws = tmp_path / "ws"
    ws.mkdir()
    shutil.copy(ROOT / "activities" / "pour.xml", ws / "pour.xml")
    return ws


@pytest.fixture
def client(workspace: Path, tmp_path: Path):
    app = create_app(StudioSettings(Workspace(workspace), TOKEN, 80, frozenset({"testserver"}),
                                    tmp_path / "reports"))
    with TestClient(app) as c:
        yield c


ROUTES = [("GET", "/api/palette"), ("GET", "/api/trees"), ("GET", "/api/trees/pour.xml"),
          ("PUT", "/api/trees/pour.xml"), ("POST", "/api/check"), ("POST", "/api/runs"),
          ("GET", "/api/options"), ("GET", "/api/no-such-route"), ("GET", "/")]


@pytest.mark.parametrize("method, path", ROUTES)
def test_without_the_token_every_api_route_and_the_page_are_401(client, method, path):
    for headers in ({}, {"Authorization": "Bearer wrong"}, {"Authorization": f"Basic {TOKEN}"}):
        res = client.request(method, path, headers=headers, json={"xml": "<root/>"})
        assert res.status_code == 401, (headers, res.text)
    res = client.request(method, path, params={"token": "wrong"}, json={"xml": "<root/>"})
    assert res.status_code == 401


def test_the_token_opens_the_api_as_header_query_or_cookie(client):
    assert client.get("/api/palette", headers=BEARER).status_code == 200
    assert client.get("/api/palette", params={"token": TOKEN}).status_code == 200
    opened = client.get("/", params={"token": TOKEN}, follow_redirects=False)
    assert opened.status_code == 303 and opened.headers["location"] == "/"
    cookie = opened.headers["set-cookie"]
    assert f"{COOKIE}={TOKEN}" in cookie and "HttpOnly" in cookie and "SameSite=Strict" in cookie
    client.cookies.set(COOKIE, TOKEN)
    page = client.get("/")
    assert page.status_code == 200 and "PHAST Studio" in page.text
    assert "default-src 'self'" in page.headers["content-security-policy"]
    assert client.get("/api/trees").json() == [{"path": "pour.xml"}]


def test_the_page_s_files_and_three_js_need_no_token(client):
    assert client.get("/static/js/main.js").status_code == 200
    three = client.get("/vendor/three.module.min.js")
    assert three.status_code == 200 and three.headers["content-type"].startswith("text/javascript")
    assert b"three.core.min.js" in three.content
    assert client.get("/vendor/web-ifc.wasm").status_code == 404


def _run(client) -> str:
    res = client.post("/api/runs", headers=BEARER,
                      json={"tree": "pour.xml", "operator": "ideal", "duration": 0.5})
    assert res.status_code == 200, res.text
    return res.json()["id"]


@pytest.mark.slow
def test_a_websocket_needs_the_token_and_the_studio_s_own_origin(client):
    run_id = _run(client)
    with pytest.raises(WebSocketDenialResponse) as denied, \
            client.websocket_connect(f"/api/runs/{run_id}"):
        pass
    assert denied.value.status_code == 401
    for origin in ("http://evil.example", "http://testserver:8080", "https://testserver",
                   "null"):
        with pytest.raises(WebSocketDenialResponse) as denied, \
                client.websocket_connect(f"/api/runs/{run_id}?token={TOKEN}",
                                         headers={"origin": origin}):
            pass
        assert denied.value.status_code == 403, origin
    with client.websocket_connect(f"/api/runs/{run_id}?token={TOKEN}",
                                  headers={"origin": "http://testserver"}) as ws:
        assert json.loads(ws.receive_text())["type"] == "status"
        ws.send_text(json.dumps({"type": "stop"}))


def test_a_3_mib_body_is_413_declared_or_streamed(client, workspace: Path):
    body = json.dumps({"xml": "x" * (3 * MiB)})
    res = client.post("/api/check", headers=BEARER, content=body)
    assert res.status_code == 413 and "2 MiB" in res.json()["detail"]

    def chunks():
        for _ in range(3):
            yield b"x" * MiB

    res = client.put("/api/trees/big.xml", headers=BEARER, content=chunks())
    assert res.status_code == 413
    assert not (workspace / "big.xml").exists()
    fits = json.dumps({"xml": "<root/>" + " " * (MiB)})
    assert client.post("/api/check", headers=BEARER, content=fits).status_code == 200


def test_puts_that_leave_the_workspace_are_400_and_write_nothing(client, workspace: Path):
    before = sorted(p.name for p in workspace.parent.rglob("*"))
    for path in ("%2e%2e/x.xml", "..%2fx.xml", "%2Ftmp%2Fx.xml", "notes.txt", "x.xml%00"):
        res = client.put(f"/api/trees/{path}", headers=BEARER, json={"xml": "<root/>"})
        assert res.status_code == 400, (path, res.text)
    assert sorted(p.name for p in workspace.parent.rglob("*")) == before


def _raw(port: int, request: bytes) -> tuple[int, bytes]:
    with socket.create_connection(("127.0.0.1", port), timeout=10) as s:
        s.sendall(request)
        data = b""
        while chunk := s.recv(65536):
            data += chunk
    head, _, body = data.partition(b"\r\n\r\n")
    return int(head.split(b" ")[1]), body


@pytest.mark.slow
def test_a_served_studio_refuses_dot_dot_sent_as_is_and_a_3_mib_body(workspace: Path):
    with live_studio(workspace) as studio:
        body = b'{"xml": "<root/>"}'
        status, text = _raw(studio.port, (
            b"PUT /api/trees/../x.xml HTTP/1.1\r\nHost: 127.0.0.1\r\nAuthorization: Bearer "
            + studio.token.encode() + b"\r\nContent-Type: application/json\r\nContent-Length: "
            + str(len(body)).encode() + b"\r\nConnection: close\r\n\r\n" + body))
        assert status == 400 and b"leaves the workspace" in text
        assert not (workspace.parent / "x.xml").exists()
        status, _ = _raw(studio.port, b"GET /api/palette HTTP/1.1\r\nHost: 127.0.0.1\r\n"
                                      b"Connection: close\r\n\r\n")
        assert status == 401
        with socket.create_connection(("127.0.0.1", studio.port), timeout=30) as s:
            s.sendall(b"POST /api/check HTTP/1.1\r\nHost: 127.0.0.1\r\nAuthorization: Bearer "
                      + studio.token.encode() + b"\r\nContent-Type: application/json\r\n"
                      b"Content-Length: " + str(3 * MiB).encode() + b"\r\n\r\n")
            # the studio may answer and close before the whole body is sent
            with contextlib.suppress(BrokenPipeError, ConnectionResetError):
                s.sendall(b"x" * (3 * MiB))
            reply = http.client.HTTPResponse(s)
            reply.begin()
            assert reply.status == 413
