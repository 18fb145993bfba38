"""Mode-S Beast binary framing (what dump1090 serves on TCP 30005): split, un-escape, encode.

A frame is ``0x1a``, a type byte (``0x31`` Mode A/C, 2 bytes; ``0x32`` Mode S short, 7 bytes;
``0x33`` Mode S long, 14 bytes; ``0x34`` receiver status, skipped), a 6-byte big-endian
12 MHz timestamp, a 1-byte signal level and the message. A ``0x1a`` inside the body is sent
twice. :class:`BeastFramer` is a streaming splitter: ``feed(chunk)`` returns the frames
completed so far and keeps an incomplete tail for the next chunk, so TCP segment boundaries
do not matter. Garbage between frames and frames cut short by a new marker are counted
(:attr:`BeastFramer.counts`) and skipped; nothing raises on data.
"""
from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

__all__ = ["BeastFrame", "BeastFramer", "encode_beast_frame", "BEAST_TICK_HZ", "ESC"]

ESC = 0x1A
#: dump1090's timestamp counter rate (Hz)
BEAST_TICK_HZ = 12_000_000.0
_MESSAGE_BYTES = {0x31: 2, 0x32: 7, 0x33: 14}
_STATUS = 0x34
#: a tail longer than this without a complete frame is garbage (bytes)
_MAX_TAIL = 4096


@dataclass(frozen=True)
class BeastFrame:
    """One frame: ``kind`` (0x31/0x32/0x33), ``ticks`` (12 MHz counter), ``signal`` (0..255),
    ``message`` (the Mode S / Mode A/C bytes)."""

    kind: int
    ticks: int
    signal: int
    message: bytes

    @property
    def hex(self) -> str:
        """The message as upper-case hex (what pyModeS decodes)."""
        return self.message.hex().upper()


class BeastFramer:
    """Streaming Beast splitter; see the module docstring."""

    def __init__(self) -> None:
        self._buf = bytearray()
        self.counts: Counter[str] = Counter()

    def feed(self, chunk: bytes) -> list[BeastFrame]:
        """Append ``chunk`` and return every frame completed by it, in stream order."""
        self._buf.extend(chunk)
        buf, out, i, n = self._buf, [], 0, len(self._buf)
        while i < n:
            if buf[i] != ESC:
                j = buf.find(bytes([ESC]), i)
                j = n if j < 0 else j
                self.counts["garbage_bytes"] += j - i
                i = j
                continue
            if i + 1 >= n:
                break
            kind = buf[i + 1]
            if kind == ESC:  # an escaped 0x1a outside a frame: not a frame start
                self.counts["garbage_bytes"] += 2
                i += 2
                continue
            if kind == _STATUS or kind not in _MESSAGE_BYTES:
                self.counts["status_frames" if kind == _STATUS else "unknown_type"] += 1
                i += 2  # resynchronise on the next marker
                continue
            need = 7 + _MESSAGE_BYTES[kind]
            body, j, cut = bytearray(), i + 2, False
            while len(body) < need and j < n:
                b = buf[j]
                if b == ESC:
                    if j + 1 >= n:
                        break
                    if buf[j + 1] != ESC:  # an unescaped marker: this frame was cut short
                        cut = True
                        break
                    j += 1
                body.append(b)
                j += 1
            if cut:
                self.counts["truncated_frames"] += 1
                i = j
                continue
            if len(body) < need:
                break  # incomplete: wait for more bytes
            out.append(BeastFrame(kind, int.from_bytes(body[:6], "big"), body[6], bytes(body[7:])))
            self.counts["frames"] += 1
            i = j
        del buf[:i]
        if len(buf) > _MAX_TAIL:
            self.counts["garbage_bytes"] += len(buf)
            buf.clear()
        return out


def encode_beast_frame(message: bytes, ticks: int, signal: int = 0x80) -> bytes:
    """One Beast frame for a 2-, 7- or 14-byte ``message`` at 12 MHz ``ticks`` (escaping 0x1a).

    >>> encode_beast_frame(bytes.fromhex("8D406B902015A678D4D220AA4BDA"), 1)[:2].hex()
    '1a33'
    """
    kinds = {v: k for k, v in _MESSAGE_BYTES.items()}
    if len(message) not in kinds:
        raise ValueError(f"a Beast message is 2, 7 or 14 bytes, got {len(message)}")
    if not 0 <= ticks < 1 << 48:
        raise ValueError(f"ticks must fit 48 bits, got {ticks}")
    body = ticks.to_bytes(6, "big") + bytes([signal & 0xFF]) + message
    return bytes([ESC, kinds[len(message)]]) + body.replace(bytes([ESC]), bytes([ESC, ESC]))
