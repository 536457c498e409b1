"""Who may talk to the studio (docs/design.md §13): the token, its cookie, the Origin check.

``phast studio`` makes a random token and prints it in the studio's address. Every request to
``/api/...`` and every websocket needs it — as ``Authorization: Bearer TOKEN``, as
``?token=TOKEN``, or in the cookie the page gets when it is opened with ``?token=`` (HttpOnly,
so the page's scripts never see it, and SameSite=Strict, so no other site's page can send
it). A request without it is answered 401. The page itself (``/``) needs it too: opened with
the token, it sets the cookie and redirects to the address without it, so the token does not
stay in the address bar or the history. The page's own static files and three.js are public.

A browser sends its page's origin with every websocket; a websocket whose ``Origin`` is not
the studio's own (``http://`` and the address the studio is reached at, on its port) is
refused, whatever token it carries. Clients that are not browsers send no ``Origin``; they
need the token all the same.
"""

from __future__ import annotations

import hmac
import secrets
from collections.abc import Awaitable, Callable, MutableMapping
from http.cookies import SimpleCookie
from typing import Any
from urllib.parse import parse_qs, urlsplit

Scope = MutableMapping[str, Any]
Message = MutableMapping[str, Any]
Receive = Callable[[], Awaitable[Message]]
Send = Callable[[Message], Awaitable[None]]
ASGIApp = Callable[[Scope, Receive, Send], Awaitable[None]]

COOKIE = "phast_studio_token"
"""The name of the cookie holding the token."""

PROTECTED_PREFIX = "/api/"
LOOPBACK_NAMES = frozenset({"127.0.0.1", "localhost", "::1", "[::1]"})


def new_token() -> str:
    """A fresh random token (32 bytes, URL-safe)."""
    return secrets.token_urlsafe(32)


def _headers(scope: Scope) -> dict[str, str]:
    return {k.decode("latin-1").lower(): v.decode("latin-1") for k, v in scope.get("headers", [])}


def presented_token(scope: Scope) -> tuple[str | None, str]:
    """The token a request carries and where: ``"header"``, ``"query"``, ``"cookie"`` (or
    ``None`` and ``""``)."""
    headers = _headers(scope)
    auth = headers.get("authorization", "")
    if auth[:7].lower() == "bearer ":
        return auth[7:].strip(), "header"
    query = parse_qs(scope.get("query_string", b"").decode("latin-1"))
    if query.get("token"):
        return query["token"][0], "query"
    cookie = SimpleCookie()
    try:
        cookie.load(headers.get("cookie", ""))
    except Exception:  # a malformed cookie header is no token
        return None, ""
    if COOKIE in cookie:
        return cookie[COOKIE].value, "cookie"
    return None, ""


class Guard:
    """ASGI middleware: the token on ``/api/...`` and ``/``, the Origin on websockets.

    ``port`` is the port the studio listens on; ``hosts`` the host names it answers to (the
    bound address, and the loopback names when it is bound to loopback); ``None`` accepts any
    host name (bound to every interface, the studio cannot know which address a browser uses).
    """

    def __init__(self, app: ASGIApp, token: str, port: int,
                 hosts: frozenset[str] | None) -> None:
        self.app = app
        self.token = token
        self.port = port
        self.hosts = hosts

    def valid(self, token: str | None) -> bool:
        return token is not None and hmac.compare_digest(token.encode(), self.token.encode())

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        kind = scope["type"]
        if kind not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        path: str = scope.get("path", "")
        protected = path.startswith(PROTECTED_PREFIX) or path == "/"
        token, where = presented_token(scope)
        if kind == "websocket":
            if not self.origin_ok(scope):
                await _deny_websocket(scope, receive, send, 403, "origin not allowed")
                return
            if not self.valid(token):
                await _deny_websocket(scope, receive, send, 401, "token required")
                return
            await self.app(scope, receive, send)
            return
        if not protected:
            await self.app(scope, receive, send)
            return
        if not self.valid(token):
            await _plain(send, 401, _unauthorised(path), "application/json"
                         if path.startswith(PROTECTED_PREFIX) else "text/html; charset=utf-8")
            return
        if where == "query" and path == "/" and scope.get("method") == "GET":
            await _set_cookie_and_redirect(send, self.token)
            return
        await self.app(scope, receive, send)

    def origin_ok(self, scope: Scope) -> bool:
        headers = _headers(scope)
        origin = headers.get("origin")
        if origin is None:
            return True
        host = headers.get("host", "")
        parts = urlsplit(origin)
        if parts.scheme != "http" or parts.netloc != host or not host:
            return False
        try:
            port = parts.port or 80
        except ValueError:
            return False
        if port != self.port:
            return False
        name = (parts.hostname or "").lower()
        return self.hosts is None or name in self.hosts or f"[{name}]" in self.hosts


def allowed_hosts(host: str) -> frozenset[str] | None:
    """The host names a studio bound to ``host`` answers to (``None``: any)."""
    if host in ("0.0.0.0", "::", ""):
        return None
    names = {host.lower()}
    if host in LOOPBACK_NAMES or host.startswith("127."):
        names |= LOOPBACK_NAMES
    return frozenset(names)


def _unauthorised(path: str) -> bytes:
    if path.startswith(PROTECTED_PREFIX):
        return (b'{"detail": "token required: open the address phast studio printed, or send '
                b'Authorization: Bearer TOKEN"}')
    return (b"<!doctype html><title>PHAST Studio</title><p>This studio needs its token: open "
            b"the address <code>phast studio</code> printed (it ends in <code>?token=</code>"
            b"...).</p>")


async def _plain(send: Send, status: int, body: bytes, content_type: str,
                 extra: list[tuple[bytes, bytes]] | None = None) -> None:
    headers = [(b"content-type", content_type.encode()),
               (b"content-length", str(len(body)).encode()), *(extra or [])]
    await send({"type": "http.response.start", "status": status, "headers": headers})
    await send({"type": "http.response.body", "body": body})


async def _set_cookie_and_redirect(send: Send, token: str) -> None:
    cookie = f"{COOKIE}={token}; HttpOnly; SameSite=Strict; Path=/"
    await _plain(send, 303, b"", "text/plain",
                 [(b"location", b"/"), (b"set-cookie", cookie.encode()),
                  (b"cache-control", b"no-store")])


async def _deny_websocket(scope: Scope, receive: Receive, send: Send, status: int,
                          reason: str) -> None:
    """Refuse a websocket handshake: an HTTP response where the server can send one, else a
    close before accepting (which the server answers with 403)."""
    message = await receive()  # websocket.connect
    if message.get("type") != "websocket.connect":
        return
    if "websocket.http.response" in scope.get("extensions", {}):
        body = reason.encode()
        await send({"type": "websocket.http.response.start", "status": status,
                    "headers": [(b"content-type", b"text/plain"),
                                (b"content-length", str(len(body)).encode())]})
        await send({"type": "websocket.http.response.body", "body": body})
    else:
        await send({"type": "websocket.close", "code": 1008, "reason": reason})
