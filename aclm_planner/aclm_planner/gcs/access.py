"""Who may use the ground-station page: its own origin, on loopback, with this run's token.

The page can command the aircraft, so any other page open in the operator's browser must not
reach it. Three checks, in this order, on every HTTP request and WebSocket upgrade:

1. ``Host`` is the page's own (``127.0.0.1:PORT``, ``localhost:PORT``, ``[::1]:PORT``): anything
   else is a DNS-rebinding page that resolved its own name to 127.0.0.1 -> 421.
2. ``Origin``, when the browser sends one, is exactly ``http://`` + that ``Host``; a WebSocket
   upgrade must carry it (browsers always do) -> 403.
3. Everything but the static assets needs the token made at each start
   (:func:`secrets.token_urlsafe`), as the query parameter ``token`` or the header
   ``X-ACLM-Token``, compared in constant time -> 401.

No aiohttp here: :meth:`AccessGate.check` takes plain strings, so the rules are tested alone.
"""
from __future__ import annotations

import hmac
import secrets
from dataclasses import dataclass

#: Bytes of randomness in a token (43 URL-safe characters).
TOKEN_BYTES = 32
#: The header a script may send the token in instead of the query parameter ``token``.
TOKEN_HEADER = "X-ACLM-Token"
#: Path prefix served without the token: the page's JS, CSS and the vendored Leaflet (no data).
PUBLIC_PREFIX = "/static/"
#: Host names the page is served under (the port is the bound one).
PAGE_HOSTS = ("127.0.0.1", "localhost", "[::1]")


def new_token() -> str:
    """A fresh unguessable token (one per server start)."""
    return secrets.token_urlsafe(TOKEN_BYTES)


@dataclass(frozen=True)
class Refusal:
    """A request turned away: the HTTP ``status``, the counter ``kind`` and a one-line ``reason``."""

    status: int
    kind: str  # "host" | "origin" | "token": the diagnostics counter it adds to
    reason: str


class AccessGate:
    """The three checks for a server bound to ``port`` with ``token``."""

    def __init__(self, port: int, token: str) -> None:
        if not token:
            raise ValueError("the token must not be empty")
        self.port, self._token = int(port), token.encode("utf-8")
        self._hosts = {f"{h}:{self.port}" for h in PAGE_HOSTS}

    def check(self, path: str, host: str | None, origin: str | None, token: str | None,
              websocket: bool) -> Refusal | None:
        """None if the request may go on, else why not. ``host``/``origin``/``token`` as received
        (None when absent); ``websocket`` for an upgrade request."""
        host_key = (host or "").strip().lower()
        if host_key not in self._hosts:
            return Refusal(421, "host", f"Host {_quote(host)} is not this page's (127.0.0.1:{self.port} or "
                                        f"localhost:{self.port})")
        if origin is None:
            if websocket:
                return Refusal(403, "origin", "WebSocket upgrade without an Origin header")
        elif origin.strip().lower() != f"http://{host_key}":
            return Refusal(403, "origin", f"Origin {_quote(origin)} is not this page's (http://{host_key})")
        if path.startswith(PUBLIC_PREFIX):
            return None
        if token is None or token == "":
            return Refusal(401, "token", "missing token: open the URL the node announces (gcs/state info.url)")
        if not hmac.compare_digest(token.encode("utf-8", "replace"), self._token):
            return Refusal(401, "token", "wrong token (the node makes a new one at each start: open its "
                                         "current URL)")
        return None

    def page_url(self, host: str) -> str:
        """The page's URL with the token, for the log and ``gcs/state``."""
        return f"http://{host}:{self.port}/?token={self._token.decode('ascii')}"


def _quote(value: str | None) -> str:
    """A header value as a short printable quote for a one-line reason (it is the caller's text)."""
    if value is None:
        return "(absent)"
    return repr(value[:80].encode("ascii", "backslashreplace").decode("ascii"))
