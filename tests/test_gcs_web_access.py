"""Only the ground-station page itself may use gcs_web_node's server (aclm_planner.gcs.access):
its own Host (no DNS rebinding), its own Origin (no other page in the operator's browser) and the
token made at each start. Real server on 127.0.0.1 and a real aiohttp client; no ROS."""
from __future__ import annotations

import asyncio
import json

import aiohttp
import pytest

from aclm_planner.gcs.access import AccessGate, Refusal
from aclm_planner.gcs.server import GcsServer

FOREIGN_ORIGIN = "http://evil.example"


@pytest.fixture
def served():
    """A started server whose ``on_request`` and ``on_refusal`` record what reached them."""
    requests: list[str] = []
    refusals: list[Refusal] = []

    def on_request(text: str) -> list[dict]:
        requests.append(text)
        return [{"type": "echo", "data": text}]

    server = GcsServer(lambda: [{"type": "track", "data": []}], on_request, config={"tile_url": ""}, port=0,
                       on_refusal=refusals.append)
    server.start()
    try:
        yield server, requests, refusals
    finally:
        server.stop()


def _origin(server: GcsServer) -> str:
    return f"http://127.0.0.1:{server.port}"


async def _get(url: str, **headers: str) -> tuple[int, str, dict]:
    async with aiohttp.ClientSession() as http, http.get(url, headers=headers) as r:
        return r.status, await r.text(), dict(r.headers)


async def _ws_status(url: str, origin: str | None) -> int:
    """The HTTP status of a refused WebSocket handshake (101 if it was accepted)."""
    async with aiohttp.ClientSession() as http:
        try:
            async with http.ws_connect(url, origin=origin) as ws:
                await ws.send_str('{"type": "choice"}')
                await ws.receive(timeout=5)
                return 101
        except aiohttp.WSServerHandshakeError as exc:
            return exc.status


def test_a_websocket_from_a_foreign_origin_is_refused_with_403_and_sends_nothing(served):
    server, requests, refusals = served
    url = f"{server.base_url}ws?token={server.token}"  # even with the right token
    assert asyncio.run(_ws_status(url, FOREIGN_ORIGIN)) == 403
    assert asyncio.run(_ws_status(url, None)) == 403  # browsers always send one on an upgrade
    # the page's origin is exact: localhost is another origin than 127.0.0.1
    assert asyncio.run(_ws_status(url, f"http://localhost:{server.port}")) == 403
    assert requests == []
    assert [(r.status, r.kind) for r in refusals] == [(403, "origin")] * 3
    assert "evil.example" in refusals[0].reason and server.refused == 3


def test_a_websocket_without_or_with_a_wrong_token_is_refused_with_401(served):
    server, requests, refusals = served
    assert asyncio.run(_ws_status(f"{server.base_url}ws", _origin(server))) == 401
    assert asyncio.run(_ws_status(f"{server.base_url}ws?token=", _origin(server))) == 401
    assert asyncio.run(_ws_status(f"{server.base_url}ws?token={server.token[:-1]}x", _origin(server))) == 401
    assert requests == []
    assert [r.kind for r in refusals] == ["token"] * 3
    assert "missing token" in refusals[0].reason and "wrong token" in refusals[2].reason


def test_a_snapshot_for_a_foreign_host_is_refused_with_421(served):
    """DNS rebinding: evil.example resolved to 127.0.0.1 reaches the port with its own Host."""
    server, _, refusals = served
    status, body, _ = asyncio.run(_get(f"{server.base_url}api/snapshot?token={server.token}",
                                       Host=f"evil.example:{server.port}"))
    assert status == 421 and "evil.example" in body and body.count("\n") == 1
    status, _, _ = asyncio.run(_get(f"{server.base_url}static/gcs.js", Host=f"evil.example:{server.port}"))
    assert status == 421  # static assets too: a rebinding page learns nothing of the server
    status, _, _ = asyncio.run(_get(f"{server.base_url}api/snapshot?token={server.token}",
                                    Host="127.0.0.1:1"))  # another port is another origin
    assert status == 421
    assert [r.kind for r in refusals] == ["host"] * 3


def test_a_snapshot_without_or_with_a_wrong_token_is_refused_with_401(served):
    server, _, refusals = served
    for url in (f"{server.base_url}api/snapshot", f"{server.base_url}api/snapshot?token=nope",
                server.base_url):  # the page itself too: it is useless without its token
        status, body, headers = asyncio.run(_get(url))
        assert status == 401 and "token" in body, (url, status, body)
        assert headers["WWW-Authenticate"].startswith("Bearer")
    status, _, _ = asyncio.run(_get(f"{server.base_url}api/snapshot", **{"X-ACLM-Token": "é" * 43}))
    assert status == 401  # not ASCII: refused, not a server error
    status, body, _ = asyncio.run(_get(f"{server.base_url}api/snapshot?token={server.token}", Origin=FOREIGN_ORIGIN))
    assert status == 403 and "evil.example" in body  # a foreign page's fetch, even with the token
    assert [r.kind for r in refusals] == ["token"] * 4 + ["origin"]


def test_the_page_with_its_own_host_origin_and_token_gets_page_snapshot_and_websocket(served):
    server, requests, refusals = served

    async def session():
        async with aiohttp.ClientSession() as http:
            async with http.get(server.url) as r:
                page = (r.status, await r.text(), r.headers.get("Referrer-Policy"))
            async with http.get(f"{server.base_url}api/snapshot", headers={"X-ACLM-Token": server.token,
                                                                           "Origin": _origin(server)}) as r:
                snap = (r.status, await r.json())
            async with http.get(f"{server.base_url}static/gcs.js") as r:  # no token needed for assets
                script = (r.status, await r.text())
            async with http.ws_connect(f"{server.base_url}ws?token={server.token}", origin=_origin(server)) as ws:
                first = [json.loads((await ws.receive(timeout=10)).data) for _ in range(2)]
                await ws.send_str("hello")
                echo = json.loads((await ws.receive(timeout=10)).data)
            return page, snap, script, first, echo

    page, snap, script, first, echo = asyncio.run(session())
    assert page[0] == 200 and "gcs.js" in page[1] and page[2] == "no-referrer"
    assert snap == (200, {"config": {"tile_url": ""}, "events": [{"type": "track", "data": []}]})
    assert script[0] == 200 and "TOKEN" in script[1]
    assert [e["type"] for e in first] == ["config", "track"] and echo == {"type": "echo", "data": "hello"}
    assert requests == ["hello"] and refusals == [] and server.refused == 0


def test_each_start_makes_a_new_token_and_the_url_carries_it():
    a = GcsServer(list, lambda text: [], config={}, port=0)
    b = GcsServer(list, lambda text: [], config={}, port=0)
    assert a.token != b.token and len(a.token) >= 40
    assert a.url == f"{a.base_url}?token={a.token}"


def test_the_gate_accepts_only_the_pages_own_hosts_and_matching_origin():
    gate = AccessGate(8000, "t0ken")
    ok = dict(path="/api/snapshot", token="t0ken", websocket=False)
    assert gate.check(host="127.0.0.1:8000", origin=None, **ok) is None
    assert gate.check(host="LOCALHOST:8000", origin="http://localhost:8000", **ok) is None
    assert gate.check(host="[::1]:8000", origin="http://[::1]:8000", **ok) is None
    assert gate.check(host="127.0.0.1", origin=None, **ok).status == 421  # no port: not the page's
    assert gate.check(host=None, origin=None, **ok).status == 421
    assert gate.check(host="127.0.0.1:8000", origin="https://127.0.0.1:8000", **ok).status == 403
    assert gate.check(host="127.0.0.1:8000", origin="null", **ok).status == 403  # a sandboxed frame, a file
    assert gate.page_url("127.0.0.1") == "http://127.0.0.1:8000/?token=t0ken"
    with pytest.raises(ValueError):
        AccessGate(8000, "")
