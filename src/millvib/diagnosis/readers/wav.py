"""WAV files (RIFF and RF64): the header is parsed and checked before the samples are read.

Integer PCM samples are counts of the converter (right-justified: a 24-bit sample is a count
from -2^23 to 2^23 - 1; 8-bit samples are centred on zero); they have no unit until
``--scale`` or ``--units`` gives one, so a WAV of counts without either is refused. IEEE
float samples are taken as values in the default unit. A header that claims more samples
than the file holds is read as far as the file goes, with a note.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from millvib.diagnosis.readers.core import Recording, check_count, check_file
from millvib.errors import MillvibError, ParameterError

WAV_SUFFIXES = (".wav",)
_PCM, _FLOAT, _EXTENSIBLE = 1, 3, 0xFFFE


@dataclass(frozen=True)
class WavHeader:
    """What the header of a WAV file says and how much the file holds."""

    format_tag: int  #: 1 integer PCM, 3 IEEE float (of an extensible header: its subformat)
    channels: int
    rate_hz: int
    bits: int
    block_align: int
    offset: int  #: byte offset of the samples
    claimed_frames: int  #: frames (samples per channel) the data chunk claims
    frames: int  #: frames the file holds

    @property
    def integer(self) -> bool:
        return self.format_tag == _PCM


def _bad(path: Path, why: str) -> MillvibError:
    return MillvibError(f"{path}: not a readable WAV file ({why})")


def read_header(path: Path) -> WavHeader:
    """Parse the RIFF/RF64 chunks up to the data chunk; refuse what cannot be a recording."""
    size = path.stat().st_size
    fmt: tuple[int, int, int, int, int] | None = None
    ds64_data: int | None = None
    with path.open("rb") as fh:
        head = fh.read(12)
        if len(head) < 12 or head[8:12] != b"WAVE" or head[:4] not in (b"RIFF", b"RF64"):
            if head[:4] == b"RIFX":
                raise _bad(path, "big-endian RIFX; allowed: little-endian RIFF")
            raise _bad(path, "no RIFF/WAVE header")
        while True:
            chunk = fh.read(8)
            if len(chunk) < 8:
                raise _bad(path, "no data chunk" if fmt else "no fmt chunk")
            cid, csize = chunk[:4], struct.unpack("<I", chunk[4:])[0]
            if cid == b"ds64":
                body = fh.read(csize)
                if len(body) >= 16:
                    ds64_data = struct.unpack("<Q", body[8:16])[0]
                fh.seek(csize % 2, 1)
            elif cid == b"fmt ":
                body = fh.read(csize)
                if len(body) < 16:
                    raise _bad(path, f"fmt chunk of {len(body)} bytes, needs 16")
                tag, channels, rate, _, block, bits = struct.unpack("<HHIIHH", body[:16])
                if tag == _EXTENSIBLE and len(body) >= 26:
                    tag = struct.unpack("<H", body[24:26])[0]
                fmt = (tag, channels, rate, block, bits)
                fh.seek(csize % 2, 1)
            elif cid == b"data":
                if fmt is None:
                    raise _bad(path, "data chunk before the fmt chunk")
                if csize == 0xFFFFFFFF and ds64_data is not None:
                    csize = ds64_data
                offset = fh.tell()
                break
            else:
                fh.seek(csize + csize % 2, 1)
    tag, channels, rate, block, bits = fmt
    if channels == 0:
        raise _bad(path, "its header gives 0 channels")
    if rate == 0:
        raise _bad(path, "its header gives a sampling rate of 0 Hz")
    if tag not in (_PCM, _FLOAT):
        raise _bad(path, f"sample format {tag:#x}; allowed: integer PCM (1) or IEEE float (3)")
    if bits == 0 or block == 0 or block < channels * ((bits + 7) // 8):
        raise _bad(path, f"{bits} bits per sample in blocks of {block} bytes for {channels} "
                         "channel(s)")
    if tag == _FLOAT and bits not in (32, 64):
        raise _bad(path, f"{bits}-bit float samples; allowed: 32 or 64")
    held = max(size - offset, 0) // block
    return WavHeader(tag, channels, rate, bits, block, offset, csize // block,
                     min(held, csize // block))


def read_wav(path: Path, column: str | None, max_samples: int,
             names: dict[str, str]) -> tuple[Recording, WavHeader]:
    """The samples of one channel (``column``: its number from 0) as they are stored:
    counts for integer PCM, values for float."""
    check_file(path)
    hdr = read_header(path)
    col_flag = names.get("column", "column")
    channel = 0
    if column is not None:
        if not column.isdigit() or int(column) >= hdr.channels:
            raise ParameterError(f"{col_flag} = {column!r}: {path} has {hdr.channels} channel(s); "
                                 f"allowed: 0..{hdr.channels - 1}", "column")
        channel = int(column)
    check_count(hdr.frames, max_samples, f"{path} ({hdr.channels} channel(s) at "
                f"{hdr.rate_hz} Hz)", names.get("max_samples", "max_samples"))
    notes: list[str] = []
    if hdr.claimed_frames > hdr.frames:
        notes.append(f"the header of {path} claims {hdr.claimed_frames} samples per channel "
                     f"but the file holds {hdr.frames} (cut short?): the {hdr.frames} there "
                     "were read")
    values = _samples(path, hdr, channel)
    rec = Recording(values, float(hdr.rate_hz), f"{path}, channel {channel}",
                    f"channel {channel}", f"sampling rate in the header of {path}",
                    notes=tuple(notes))
    return rec, hdr


def _samples(path: Path, hdr: WavHeader, channel: int) -> np.ndarray:
    """One channel of the frames the file holds (read exactly, never the size the header
    claims): integer counts right-justified and centred, or float values."""
    width = hdr.block_align // hdr.channels
    if hdr.frames == 0:
        return np.zeros(0)
    frames = np.memmap(path, dtype=np.uint8, mode="r", offset=hdr.offset,
                       shape=(hdr.frames, hdr.block_align))
    b = np.array(frames[:, channel * width:(channel + 1) * width])
    del frames
    if not hdr.integer:
        if width != hdr.bits // 8:
            raise _bad(path, f"{hdr.bits}-bit float samples in {width}-byte slots")
        dtype = "<f4" if width == 4 else "<f8"
        return np.ascontiguousarray(b).view(dtype).ravel().astype(float)
    if width in (1, 2, 4, 8):
        kind = "u1" if width == 1 else f"<i{width}"
        counts = np.ascontiguousarray(b).view(kind).ravel().astype(np.int64)
    else:  # 3 bytes (24-bit) or other widths: little-endian bytes into a signed integer
        counts = np.zeros(hdr.frames, dtype=np.int64)
        for k in range(width):
            counts |= b[:, k].astype(np.int64) << (8 * k)
        sign = np.int64(1) << (8 * width - 1)
        counts = (counts ^ sign) - sign
    counts >>= 8 * width - hdr.bits  # the unused low bits of a left-justified sample
    if width == 1:  # 8-bit and less: unsigned, centred on 2^(bits-1)
        counts -= 1 << (hdr.bits - 1)
    return counts.astype(float)
