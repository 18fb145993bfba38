"""The ground-station web server: one page, its static files, and a WebSocket of live events.

An aiohttp application on its own asyncio loop in a daemon thread, so the ROS executor that
feeds it is never blocked. Routes: ``/`` (the page), ``/static/...`` (its JS and CSS, and the
vendored Leaflet), ``/ws`` (WebSocket: the page's configuration and the board's snapshot on
connect, then every event; requests from the page go to ``on_request``), ``/api/snapshot``
(the same snapshot as JSON, for scripts and tests).

Every request passes :class:`aclm_planner.gcs.access.AccessGate` first (the page's own Host and
Origin; this run's token for all but ``/static/``): a refused one is answered with its status and
a one-line reason, reported to ``on_refusal``, and reaches no handler. :attr:`GcsServer.url` is
the page's URL with the token. :meth:`GcsServer.broadcast` may be called from any thread. Only
loopback addresses are served: the page can command the aircraft.
"""
from __future__ import annotations

import asyncio
import json
import threading
from collections.abc import Callable
from pathlib import Path

from aiohttp import WSMsgType, web

from aclm_msgs_json import PlanErrorCode
from aclm_planner.gcs.access import TOKEN_HEADER, AccessGate, Refusal, new_token

#: The page, its script and style, and the vendored Leaflet (see static/vendor/leaflet/VERSION).
STATIC_DIR = Path(__file__).resolve().parent / "static"
LOOPBACK_HOSTS = ("127.0.0.1", "localhost", "::1")
#: Largest WebSocket message accepted from a page, bytes (a choice is ~200).
MAX_WS_MESSAGE_BYTES = 16384
#: Events queued for one slow page before it is dropped (it reconnects and gets a snapshot).
MAX_PENDING_PER_CLIENT = 2000
#: Sent with every answer: the token in the page's URL must not leak to a tile server as a
#: Referer, and no other site may frame the page (a framed button is a click away from a command).
SECURITY_HEADERS = {"Referrer-Policy": "no-referrer", "X-Frame-Options": "DENY",
                    "Content-Security-Policy": "frame-ancestors 'none'", "X-Content-Type-Options": "nosniff"}


class GcsServer:
    """Serve ``STATIC_DIR`` and a WebSocket on ``host:port`` (port 0 = any free port).

    ``snapshot()`` returns the events a new page gets; ``on_request(text)`` answers one page
    message with a list of events for that page alone (e.g. an error), and may broadcast.
    ``on_refusal(refusal)`` hears of every request the access gate turned away (server thread).
    ``token`` (default: a fresh one) is what pages must present.
    """

    def __init__(self, snapshot: Callable[[], list[dict]], on_request: Callable[[str], list[dict]],
                 config: dict, host: str = "127.0.0.1", port: int = 0,
                 on_refusal: Callable[[Refusal], None] | None = None, token: str | None = None) -> None:
        if host not in LOOPBACK_HOSTS:
            raise ValueError(f"host {host!r} is not a loopback address ({', '.join(LOOPBACK_HOSTS)})")
        self.host, self.port = host, int(port)
        self.token = token or new_token()
        self._snapshot, self._on_request, self._config = snapshot, on_request, config
        self._on_refusal = on_refusal
        self._gate: AccessGate | None = None  # made once the port is bound (port 0 = any)
        self.refused = 0  # requests the gate turned away
        self._clients: dict[web.WebSocketResponse, asyncio.Queue] = {}
        self._loop = asyncio.new_event_loop()
        self._runner: web.AppRunner | None = None
        self._thread = threading.Thread(target=self._loop.run_forever, name="gcs-web", daemon=True)
        self.sent = 0  # events handed to pages

    @property
    def url(self) -> str:
        """The page's URL with the token (what the operator opens)."""
        return f"{self.base_url}?token={self.token}"

    @property
    def base_url(self) -> str:
        """The page's URL without the token (safe to show in diagnostics)."""
        return f"http://{'[::1]' if self.host == '::1' else self.host}:{self.port}/"

    def start(self, timeout_s: float = 10.0) -> str:
        """Start serving; return the page's URL. Raises OSError if the port cannot be bound."""
        self._thread.start()
        try:
            asyncio.run_coroutine_threadsafe(self._start(), self._loop).result(timeout_s)
        except BaseException:
            self.stop()
            raise
        return self.url

    async def _start(self) -> None:
        app = web.Application(middlewares=[self._guard])
        app.router.add_get("/", self._index)
        app.router.add_get("/ws", self._ws)
        app.router.add_get("/api/snapshot", self._api_snapshot)
        app.router.add_static("/static/", STATIC_DIR, follow_symlinks=False)
        self._runner = web.AppRunner(app, access_log=None)
        await self._runner.setup()
        site = web.TCPSite(self._runner, self.host, self.port)
        await site.start()
        self.port = int(self._runner.addresses[0][1])
        self._gate = AccessGate(self.port, self.token)

    def stop(self, timeout_s: float = 5.0) -> None:
        if self._runner is not None and self._loop.is_running():
            try:  # open pages first: the runner's clean-up would wait for their handlers
                asyncio.run_coroutine_threadsafe(self._close_pages(), self._loop).result(timeout_s)
                asyncio.run_coroutine_threadsafe(self._runner.cleanup(), self._loop).result(timeout_s)
            except (TimeoutError, RuntimeError):
                pass
        if self._loop.is_running():
            self._loop.call_soon_threadsafe(self._loop.stop)
            self._thread.join(timeout_s)

    async def _close_pages(self) -> None:
        for ws in list(self._clients):
            await ws.close(message=b"server stopping")
        self._clients.clear()

    # ------------------------------------------------------------------ events out
    def broadcast(self, event: dict) -> None:
        """Send ``event`` to every open page (thread-safe, never blocks the caller)."""
        if not self._loop.is_running():
            return
        text = json.dumps(event, separators=(",", ":"), allow_nan=False)
        self._loop.call_soon_threadsafe(self._enqueue_all, text)

    def _enqueue_all(self, text: str) -> None:
        for ws, queue in list(self._clients.items()):
            if queue.qsize() >= MAX_PENDING_PER_CLIENT:
                self._clients.pop(ws, None)
                asyncio.ensure_future(ws.close(message=b"too slow"))
                continue
            queue.put_nowait(text)

    # ------------------------------------------------------------------ access
    @web.middleware
    async def _guard(self, request: web.Request, handler: Callable) -> web.StreamResponse:
        """The access gate in front of every route (static files and unknown paths too)."""
        if self._gate is None:  # not yet bound: nothing to check against
            return web.Response(status=503, text="starting\n")
        websocket = request.headers.get("Upgrade", "").lower() == "websocket"
        refusal = self._gate.check(request.path, request.headers.get("Host"), request.headers.get("Origin"),
                                   request.query.get("token", request.headers.get(TOKEN_HEADER)), websocket)
        if refusal is not None:
            self.refused += 1
            if self._on_refusal is not None:
                self._on_refusal(refusal)
            headers = {**SECURITY_HEADERS, "Cache-Control": "no-store"}
            if refusal.status == 401:
                headers["WWW-Authenticate"] = 'Bearer realm="aclm-gcs"'
            return web.Response(status=refusal.status, text=refusal.reason + "\n", headers=headers)
        response = await handler(request)
        if not response.prepared:  # a WebSocket's handshake is already sent
            response.headers.update(SECURITY_HEADERS)
        return response

    # ------------------------------------------------------------------ handlers
    async def _index(self, request: web.Request) -> web.StreamResponse:
        return web.FileResponse(STATIC_DIR / "index.html", headers={"Cache-Control": "no-store"})

    async def _api_snapshot(self, request: web.Request) -> web.Response:
        return web.json_response({"config": self._config, "events": self._snapshot()})

    async def _ws(self, request: web.Request) -> web.WebSocketResponse:
        ws = web.WebSocketResponse(max_msg_size=MAX_WS_MESSAGE_BYTES, heartbeat=20.0)
        await ws.prepare(request)
        queue: asyncio.Queue = asyncio.Queue()
        queue.put_nowait(json.dumps({"type": "config", "data": self._config}))
        for event in self._snapshot():
            queue.put_nowait(json.dumps(event, separators=(",", ":"), allow_nan=False))
        self._clients[ws] = queue
        sender = asyncio.ensure_future(self._send_loop(ws, queue))
        try:
            async for msg in ws:
                if msg.type == WSMsgType.TEXT:
                    # the check publishes on ROS: run it off the loop, so a slow publish never stalls pages
                    replies = await self._loop.run_in_executor(None, self._answer, msg.data)
                    for event in replies:
                        queue.put_nowait(json.dumps(event, separators=(",", ":")))
                elif msg.type == WSMsgType.BINARY:
                    code = PlanErrorCode.INVALID_MESSAGE
                    queue.put_nowait(json.dumps({"type": "choice_error", "data": {
                        "error_code": int(code), "error_name": code.name, "error_msg": "binary messages refused"}}))
        finally:
            self._clients.pop(ws, None)
            sender.cancel()
        return ws

    def _answer(self, text: str) -> list[dict]:
        """``on_request``, with any failure of it an error on the page rather than a closed socket."""
        try:
            return self._on_request(text)
        except Exception as exc:  # noqa: BLE001 - a page must always get an answer
            code = PlanErrorCode.UNKNOWN
            return [{"type": "choice_error", "data": {"error_code": int(code), "error_name": code.name,
                                                      "error_msg": f"request failed: {type(exc).__name__}: {exc}"}}]

    async def _send_loop(self, ws: web.WebSocketResponse, queue: asyncio.Queue) -> None:
        while not ws.closed:
            text = await queue.get()
            try:
                await ws.send_str(text)
            except (ConnectionError, RuntimeError):
                return
            self.sent += 1
