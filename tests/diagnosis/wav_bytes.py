"""WAV files written byte by byte from the RIFF layout (Microsoft/IBM 1991), independent of
any WAV library, so that the readers are tested against the format itself."""

from __future__ import annotations

import struct
from pathlib import Path


def wav_bytes(data: bytes, *, channels: int = 1, rate: int = 1000, bits: int = 16,
              tag: int = 1, claimed: int | None = None, block: int | None = None) -> bytes:
    """A canonical 44-byte-header WAV of ``data``; ``claimed`` is the data size the header
    states (default: the real one)."""
    width = (bits + 7) // 8
    block = channels * width if block is None else block
    size = len(data) if claimed is None else claimed
    fmt = struct.pack("<HHIIHH", tag, channels, rate, rate * block, block, bits)
    body = b"WAVE" + b"fmt " + struct.pack("<I", len(fmt)) + fmt + b"data" + \
        struct.pack("<I", size & 0xFFFFFFFF) + data
    return b"RIFF" + struct.pack("<I", min(len(body), 0xFFFFFFFF)) + body


def rf64_bytes(data: bytes, claimed: int, *, rate: int = 1000, bits: int = 16) -> bytes:
    """An RF64 WAV (EBU Tech 3306) whose ds64 chunk claims ``claimed`` data bytes."""
    width = bits // 8
    fmt = struct.pack("<HHIIHH", 1, 1, rate, rate * width, width, bits)
    ds64 = struct.pack("<QQQI", 0, claimed, claimed // width, 0)
    body = (b"WAVE" + b"ds64" + struct.pack("<I", len(ds64)) + ds64 + b"fmt " +
            struct.pack("<I", len(fmt)) + fmt + b"data" + struct.pack("<I", 0xFFFFFFFF) + data)
    return b"RF64" + struct.pack("<I", 0xFFFFFFFF) + body


def write(path: Path, content: bytes) -> Path:
    path.write_bytes(content)
    return path
