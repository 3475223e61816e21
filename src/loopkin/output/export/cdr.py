"""Little-endian CDR (the ROS 2 wire format) for messages whose sequences all have a known length, many at once with
numpy: a :class:`CdrLayout` is one struct laid out field by field, :meth:`CdrLayout.fill` writes ``count`` of them
as one (count, size) byte array, and :func:`repeated` lays out a sequence of structs whose alignment may shift
from one to the next. The bytes are those ``rosbags`` serialises for the same messages (tests/test_rosbag_cdr.py
compares every payload of a bag).
"""

from __future__ import annotations

from typing import Any

import numpy as np

#: The 4-byte header before every payload: CDR, little endian.
ENCAPSULATION = b"\x00\x01\x00\x00"


class CdrLayout:
    """The little-endian CDR layout of one struct whose sequences all have a known length, built field by field
    (offsets aligned to each field's size, counted from the start of the payload, after the 4-byte encapsulation
    header, as ``rosbags`` and ROS 2 do); :meth:`fill` then writes ``count`` such structs at once with numpy.

    ``start`` is the payload offset where the first struct begins: a struct repeats with a fixed layout only when
    its size is a multiple of 8 (:func:`repeated`)."""

    def __init__(self, start: int) -> None:
        self.start = self.end = start
        self.fields: list[tuple[str, str, tuple[int, ...], int]] = []  # name, dtype, shape, offset in the struct
        self.constants: list[tuple[int, bytes]] = []

    def _at(self, align: int, size: int) -> int:
        self.end += -self.end % align
        offset = self.end - self.start
        self.end += size
        return offset

    def value(self, name: str, dtype: str, count: int = 0) -> None:
        """A primitive (``count`` 0) or a fixed array of ``count`` of them, filled per struct."""
        size = np.dtype(dtype).itemsize
        self.fields.append((name, dtype, (count,) if count else (), self._at(size, size * max(count, 1))))

    def constant(self, data: bytes, align: int = 4) -> None:
        self.constants.append((self._at(align, len(data)), data))

    def string(self, text: str) -> None:
        data = text.encode() + b"\0"
        self.constant(len(data).to_bytes(4, "little") + data)

    def strings(self, texts: list[str]) -> None:
        self.constant(len(texts).to_bytes(4, "little"))
        for text in texts:
            self.string(text)

    def doubles(self, name: str, count: int) -> None:
        """A sequence<float64> of ``count`` values (an empty one is its count alone, with no alignment after it)."""
        self.constant(count.to_bytes(4, "little"))
        if count:
            self.value(name, "<f8", count)

    def stamp(self, name: str) -> None:
        """builtin_interfaces Time or Duration: int32 sec, uint32 nanosec from ``name`` [ns] (filled by
        :meth:`fill` from one int64 array)."""
        self.value(f"{name}.sec", "<i4")
        self.value(f"{name}.nanosec", "<u4")

    @property
    def size(self) -> int:
        return self.end - self.start

    def fill(self, count: int, values: dict[str, Any]) -> Any:
        """(count, size) uint8: ``count`` structs, field ``name`` from ``values[name]`` (first axis per struct, or
        one value for all), stamps from ``values[name]`` [ns]; padding zero as ``rosbags`` writes it."""
        names, formats, offsets = [], [], []
        for name, dtype, shape, offset in self.fields:
            names.append(name)
            formats.append((dtype, shape) if shape else dtype)
            offsets.append(offset)
        records = np.zeros(
            count, dtype=np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": self.size})
        )
        for name in {name.rsplit(".", 1)[0] for name in names if name.endswith(".sec")}:
            sec, nanosec = np.divmod(np.asarray(values[name], dtype=np.int64), 1_000_000_000)
            records[f"{name}.sec"], records[f"{name}.nanosec"] = sec, nanosec
        for name in names:
            if not name.endswith((".sec", ".nanosec")):
                records[name] = values[name]
        raw = records.view(np.uint8).reshape(count, self.size)
        for offset, data in self.constants:
            raw[:, offset : offset + len(data)] = np.frombuffer(data, dtype=np.uint8)
        return raw


def repeated(layout: Any, start: int, count: int, values: dict[str, Any]) -> tuple[list[bytes], int]:
    """``count`` structs of a sequence beginning at payload offset ``start``, ``layout(start)`` giving a
    :class:`CdrLayout` for a struct at that offset: (bytes chunks, end offset). A struct whose size is not a multiple of
    8 shifts the alignment of the next one, so it is laid out alone and the rest from where it ends."""
    chunks, done = [], 0
    while done < count:
        struct = layout(start)
        k = count - done if struct.size % 8 == 0 else 1
        chunks.append(struct.fill(k, {name: v[done : done + k] for name, v in values.items()}).tobytes())
        start += struct.size * k
        done += k
    return chunks, start
