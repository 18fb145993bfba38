"""A lossy UDP proxy on 127.0.0.1 for MAVLink tests: drops, duplicates and delays datagrams.

    proxy = LossyUdpProxy(upstream_port=vehicle_port, drop=0.2, duplicate=0.1, delay=0.1,
                          delay_s=0.3, seed=1).start()
    conn = open_link(f"udpout:127.0.0.1:{proxy.port}")   # the GCS talks to the proxy
    ...
    proxy.stop(); proxy.counts                           # what happened to each datagram

The GCS sends to ``proxy.port``; the proxy forwards to ``127.0.0.1:upstream_port`` from its
own socket and sends the vehicle's answers back to the GCS's last address. Each direction
gets the same faults, drawn independently per datagram: lost with probability ``drop``,
else sent twice with ``duplicate``, and held back ``delay_s`` with ``delay`` (so it arrives
after later datagrams: reordering). MAVLink over UDP is one message per datagram, so each
fault hits one message. ``counts`` also tallies MAVLink message types seen from the GCS
(e.g. ``MISSION_CLEAR_ALL``), parsed with pymavlink.
"""
from __future__ import annotations

import heapq
import random
import selectors
import socket
import threading
import time
from collections import Counter

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

LOOPBACK = "127.0.0.1"


class LossyUdpProxy:
    def __init__(self, upstream_port: int, *, drop: float = 0.0, duplicate: float = 0.0, delay: float = 0.0,
                 delay_s: float = 0.3, seed: int | None = None) -> None:
        self.upstream = (LOOPBACK, upstream_port)
        self.drop, self.duplicate, self.delay, self.delay_s = drop, duplicate, delay, delay_s
        self._rng = random.Random(seed)
        self.front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.front.bind((LOOPBACK, 0))
        self.back = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.back.bind((LOOPBACK, 0))
        self.port = self.front.getsockname()[1]
        self._client: tuple[str, int] | None = None
        self._held: list[tuple[float, int, socket.socket, bytes, tuple]] = []
        self._n = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="lossy-udp-proxy", daemon=True)
        self._parser = mavlink2.MAVLink(None)
        self._parser.robust_parsing = True
        self.counts: Counter = Counter()

    def start(self) -> LossyUdpProxy:
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        self.front.close()
        self.back.close()

    def __enter__(self) -> LossyUdpProxy:
        return self.start()

    def __exit__(self, *_) -> None:
        self.stop()

    def _forward(self, sock: socket.socket, data: bytes, dest: tuple, direction: str) -> None:
        r = self._rng.random()
        if r < self.drop:
            self.counts[f"{direction}_dropped"] += 1
            return
        copies = 2 if self._rng.random() < self.duplicate else 1
        if copies == 2:
            self.counts[f"{direction}_duplicated"] += 1
        for _ in range(copies):
            if self._rng.random() < self.delay:
                self.counts[f"{direction}_delayed"] += 1
                self._n += 1
                heapq.heappush(self._held, (time.monotonic() + self.delay_s, self._n, sock, data, dest))
            else:
                sock.sendto(data, dest)
        self.counts[f"{direction}_forwarded"] += 1

    def _tally(self, data: bytes) -> None:
        try:
            for msg in self._parser.parse_buffer(data) or []:
                self.counts["gcs:" + msg.get_type()] += 1
        except Exception:  # noqa: BLE001 - counting is best effort; forwarding never depends on it
            pass

    def _run(self) -> None:
        sel = selectors.DefaultSelector()
        sel.register(self.front, selectors.EVENT_READ, "up")
        sel.register(self.back, selectors.EVENT_READ, "down")
        while not self._stop.is_set():
            now = time.monotonic()
            while self._held and self._held[0][0] <= now:
                _, _, sock, data, dest = heapq.heappop(self._held)
                try:
                    sock.sendto(data, dest)
                except OSError:
                    pass
            timeout = 0.05 if not self._held else max(0.0, min(0.05, self._held[0][0] - now))
            for key, _ in sel.select(timeout):
                try:
                    data, addr = key.fileobj.recvfrom(65535)
                except OSError:
                    continue
                if key.data == "up":
                    self._client = addr
                    self._tally(data)
                    self._forward(self.back, data, self.upstream, "up")
                elif self._client is not None:
                    self._forward(self.front, data, self._client, "down")
        sel.close()
