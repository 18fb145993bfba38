"""The ground-station web server: one page, its static files, and a WebSocket of live events.

An aiohttp application on its own asyncio loop in a daemon thread, so the ROS executor that
feeds it is never blocked. Routes: ``/`` (the page), ``/static/...`` (its JS and CSS, and the
vendored Leaflet), ``/ws`` (WebSocket: the page's configuration and the board's snapshot on
connect, then every event; requests from the page go to ``on_request``), ``/api/snapshot``
(the same snapshot as JSON, for scripts and tests).

:meth:`GcsServer.broadcast` may be called from any thread. Only loopback addresses are
served: the page can command the aircraft.
"""
from __future__ import annotations

import asyncio
import json
import threading
from collections.abc import Callable
from pathlib import Path

from aiohttp import WSMsgType, web

from aclm_msgs_json import PlanErrorCode

#: The page, its script and style, and the vendored Leaflet (see static/vendor/leaflet/VERSION).
STATIC_DIR = Path(__file__).resolve().parent / "static"
LOOPBACK_HOSTS = ("127.0.0.1", "localhost", "::1")
#: Largest WebSocket message accepted from a page, bytes (a choice is ~200).
MAX_WS_MESSAGE_BYTES = 16384
#: Events queued for one slow page before it is dropped (it reconnects and gets a snapshot).
MAX_PENDING_PER_CLIENT = 2000


class GcsServer:
    """Serve ``STATIC_DIR`` and a WebSocket on ``host:port`` (port 0 = any free port).

    ``snapshot()`` returns the events a new page gets; ``on_request(text)`` answers one page
    message with a list of events for that page alone (e.g. an error), and may broadcast.
    """

    def __init__(self, snapshot: Callable[[], list[dict]], on_request: Callable[[str], list[dict]],
                 config: dict, host: str = "127.0.0.1", port: int = 0) -> None:
        if host not in LOOPBACK_HOSTS:
            raise ValueError(f"host {host!r} is not a loopback address ({', '.join(LOOPBACK_HOSTS)})")
        self.host, self.port = host, int(port)
        self._snapshot, self._on_request, self._config = snapshot, on_request, config
        self._clients: dict[web.WebSocketResponse, asyncio.Queue] = {}
        self._loop = asyncio.new_event_loop()
        self._runner: web.AppRunner | None = None
        self._thread = threading.Thread(target=self._loop.run_forever, name="gcs-web", daemon=True)
        self.sent = 0  # events handed to pages

    @property
    def url(self) -> str:
        return f"http://{self.host}:{self.port}/"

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
        app = web.Application()
        app.router.add_get("/", self._index)
        app.router.add_get("/ws", self._ws)
        app.router.add_get("/api/snapshot", self._api_snapshot)
        app.router.add_static("/static/", STATIC_DIR, follow_symlinks=False)
        self._runner = web.AppRunner(app, access_log=None)
        await self._runner.setup()
        site = web.TCPSite(self._runner, self.host, self.port)
        await site.start()
        self.port = int(self._runner.addresses[0][1])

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
