"""MCAP files of JSON messages with JSON schemas: a small writer and a crash-tolerant reader.

Every channel the workbench writes (the run log, the replay log) carries JSON
messages (message encoding ``json``) described by a JSON Schema (schema encoding
``jsonschema``); the schema's name is its ``"title"`` (for Foxglove's well-known
schemas, e.g. ``foxglove.SceneUpdate``, exactly Foxglove's name).

Public API
----------
- ``JsonMcapWriter(path_or_stream, compression="zstd", chunk_size=...)``:
  ``add_channel(topic, schema)``, ``write(topic, message, log_time_ns)``,
  ``add_metadata(name, {str: str})``, ``add_attachment(name, media_type, data)``,
  ``flush(fsync=True)`` (ends the open chunk, so everything written so far is a
  complete, CRC-checked record on disk), ``finish()`` (summary + footer), ``close()``.
- ``read_json_mcap(path_or_bytes) -> McapContents``: every complete record of
  the file in order, tolerating a missing summary/footer and a truncated last
  record (a file cut by SIGKILL, or one still being written). Truncation is
  found by walking the record framing (opcode u8, length u64) against the
  file size, then the complete prefix is parsed with ``mcap``'s
  ``StreamReader`` with chunk CRCs validated; a chunk that fails its CRC ends
  the readable part.
- ``rewrite_json_mcap(contents, path, keep=None)``: writes a valid, finished
  MCAP file (atomically: temp file, fsync, rename) holding ``contents`` (all
  messages, or those for which ``keep(msg)`` is true).
- ``dumps(message) -> bytes``: compact JSON; numpy scalars/arrays are turned into
  Python numbers/lists; non-finite floats become the strings ``"NaN"``,
  ``"Infinity"``, ``"-Infinity"`` (strict JSON has no such numbers);
  ``restore_nonfinite(obj)`` maps those strings back to floats;
  ``loads(data)`` is ``restore_nonfinite(json.loads(data))``, without the walk when
  the bytes cannot hold such a string.

Times are integers in nanoseconds (the MCAP convention).
"""

from __future__ import annotations

import io
import json
import math
import os
import struct
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable

import numpy as np
from mcap.exceptions import EndOfFile
from mcap.records import Attachment, Channel, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

SCHEMA_ENCODING = "jsonschema"
MESSAGE_ENCODING = "json"
MCAP_MAGIC = b"\x89MCAP0\r\n"

_NONFINITE = {"NaN": math.nan, "Infinity": math.inf, "-Infinity": -math.inf}


# ---------------------------------------------------------------------------
# JSON encoding
# ---------------------------------------------------------------------------
def to_jsonable(obj: Any) -> Any:
    """Return ``obj`` with numpy types turned into Python ones and non-finite
    floats into the strings "NaN", "Infinity", "-Infinity"."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind in "biu" or (obj.dtype.kind == "f" and np.isfinite(obj).all()):
            return obj.tolist()  # Python bools, ints or finite floats already: nothing to walk
        return to_jsonable(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        f = float(obj)
        if math.isfinite(f):
            return f
        if math.isnan(f):
            return "NaN"
        return "Infinity" if f > 0 else "-Infinity"
    return obj


def restore_nonfinite(obj: Any) -> Any:
    """Inverse of the non-finite mapping of ``to_jsonable`` (recursively)."""
    if isinstance(obj, dict):
        return {k: restore_nonfinite(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [restore_nonfinite(v) for v in obj]
    if isinstance(obj, str) and obj in _NONFINITE:
        return _NONFINITE[obj]
    return obj


#: a JSON text holds one of the strings "NaN", "Infinity", "-Infinity" only if it holds
#: one of these bytes: the quoted names as ``dumps`` (any ``json.dumps``) writes them, or
#: a ``\\u`` escape, with which another writer could spell them
_NONFINITE_MARKS = (b'"NaN"', b'Infinity"', b"\\u")


def loads(data: bytes | bytearray | memoryview) -> Any:
    """``restore_nonfinite(json.loads(data))`` of UTF-8 JSON bytes; the walk is skipped
    when none of :data:`_NONFINITE_MARKS` occurs in them (a message without a
    non-finite value: most of a run log), which gives the same object."""
    b = bytes(data)
    obj = json.loads(b)
    if any(mark in b for mark in _NONFINITE_MARKS):
        return restore_nonfinite(obj)
    return obj


def dumps(message: Any, *, jsonable: bool = False) -> bytes:
    """Compact, strict JSON (UTF-8) of ``message`` (see ``to_jsonable``).
    Python's float repr round-trips exactly, so finite floats survive bit for bit.
    ``jsonable``: ``message`` is already ``to_jsonable``'s output (not walked again)."""
    return json.dumps(message if jsonable else to_jsonable(message), separators=(",", ":"),
                      allow_nan=False, ensure_ascii=False).encode("utf-8")


# ---------------------------------------------------------------------------
# Writer
# ---------------------------------------------------------------------------
class JsonMcapWriter:
    """MCAP writer for JSON messages with JSON schemas.

    Parameters
    ----------
    output : path or binary stream (opened ``"wb"`` if a path; the stream is not
        closed by ``finish`` unless this writer opened it).
    compression : ``"zstd"``, ``"lz4"`` or ``"none"`` (per chunk).
    chunk_size : bytes of uncompressed messages after which a chunk is closed.
    profile : MCAP header profile ("" for plain JSON channels).
    """

    def __init__(self, output: str | os.PathLike | io.BufferedIOBase, *,
                 compression: str = "zstd", chunk_size: int = 1 << 20,
                 profile: str = "", library: str = "neuroevo") -> None:
        comp = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4,
                "none": CompressionType.NONE}[compression]
        if isinstance(output, (str, os.PathLike)):
            self._stream = open(output, "wb")
            self._own = True
        else:
            self._stream = output
            self._own = False
        self._writer = Writer(self._stream, chunk_size=chunk_size, compression=comp)
        self._writer.start(profile=profile, library=library)
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._finished = False

    @property
    def stream(self):
        """The underlying binary stream."""
        return self._stream

    def add_channel(self, topic: str, schema: dict, metadata: dict[str, str] | None = None) -> int:
        """Register ``topic`` with JSON schema ``schema`` (named by its ``"title"``).
        A schema with the same title is registered once. Returns the channel id."""
        if topic in self._channels:
            return self._channels[topic]
        name = schema.get("title")
        if not name:
            raise ValueError(f"schema for {topic!r} has no title")
        sid = self._schemas.get(name)
        if sid is None:
            sid = self._writer.register_schema(
                name=name, encoding=SCHEMA_ENCODING,
                data=json.dumps(schema, separators=(",", ":")).encode("utf-8"))
            self._schemas[name] = sid
        cid = self._writer.register_channel(topic=topic, message_encoding=MESSAGE_ENCODING,
                                            schema_id=sid, metadata=dict(metadata or {}))
        self._channels[topic] = cid
        return cid

    def write(self, topic: str, message: Any, log_time_ns: int,
              publish_time_ns: int | None = None, sequence: int = 0, *,
              jsonable: bool = False) -> None:
        """Append one JSON message on ``topic`` (registered before) at ``log_time_ns``;
        ``jsonable``: ``message`` is ``to_jsonable``'s output already (see :func:`dumps`)."""
        cid = self._channels[topic]
        t = int(log_time_ns)
        self._writer.add_message(channel_id=cid, log_time=t, data=dumps(message, jsonable=jsonable),
                                 publish_time=t if publish_time_ns is None else int(publish_time_ns),
                                 sequence=sequence)

    def write_raw(self, topic: str, data: bytes, log_time_ns: int, publish_time_ns: int | None = None) -> None:
        """Append an already-encoded JSON message (bytes) on ``topic``."""
        t = int(log_time_ns)
        self._writer.add_message(channel_id=self._channels[topic], log_time=t, data=data,
                                 publish_time=t if publish_time_ns is None else int(publish_time_ns))

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        """Write a metadata record (a flat string -> string map)."""
        self._writer.add_metadata(name, {str(k): str(v) for k, v in data.items()})

    def add_attachment(self, name: str, media_type: str, data: bytes,
                       log_time_ns: int = 0, create_time_ns: int = 0) -> None:
        """Write an attachment record (e.g. ``config.resolved.json``)."""
        self._writer.add_attachment(create_time=int(create_time_ns), log_time=int(log_time_ns),
                                    name=name, media_type=media_type, data=bytes(data))

    def flush(self, fsync: bool = True) -> None:
        """Close the open chunk and push everything to the OS (and to disk with
        ``fsync``). After this, a reader sees every message written so far."""
        self._writer.flush()
        if fsync:
            try:
                os.fsync(self._stream.fileno())
            except (AttributeError, OSError, io.UnsupportedOperation):
                pass

    def finish(self) -> None:
        """Write the summary and footer (idempotent); closes a file this writer opened."""
        if self._finished:
            return
        self._finished = True
        self._writer.finish()
        self._stream.flush()
        if self._own:
            try:
                os.fsync(self._stream.fileno())
            except OSError:
                pass
            self._stream.close()

    close = finish

    def __enter__(self) -> "JsonMcapWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.finish()


# ---------------------------------------------------------------------------
# Reader
# ---------------------------------------------------------------------------
@dataclass
class JsonMessage:
    """One decoded message: ``topic``, ``schema_name``, ``log_time`` [ns],
    ``publish_time`` [ns], ``data`` (the decoded JSON; non-finite strings restored
    only if asked), ``raw`` (the message bytes)."""

    topic: str
    schema_name: str
    log_time: int
    publish_time: int
    data: Any
    raw: bytes = field(repr=False)


@dataclass
class McapContents:
    """The complete records of a (possibly truncated) JSON MCAP file, in file order.

    ``schemas``: name -> schema dict; ``topics``: topic -> schema name;
    ``messages``: list of ``JsonMessage``; ``metadata``: list of ``(name, {str: str})``;
    ``attachments``: list of ``(name, media_type, bytes)``; ``finished``: the footer
    was read; ``valid_bytes``: length of the readable prefix; ``file_bytes``: size read;
    ``problem``: why reading stopped early (``None`` if it did not)."""

    schemas: dict[str, dict] = field(default_factory=dict)
    topics: dict[str, str] = field(default_factory=dict)
    channel_metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    messages: list[JsonMessage] = field(default_factory=list)
    metadata: list[tuple[str, dict[str, str]]] = field(default_factory=list)
    attachments: list[tuple[str, str, bytes]] = field(default_factory=list)
    finished: bool = False
    valid_bytes: int = 0
    file_bytes: int = 0
    problem: str | None = None

    def by_topic(self, topic: str) -> list[JsonMessage]:
        """Messages on ``topic`` in file order."""
        return [m for m in self.messages if m.topic == topic]


def _complete_prefix(data: bytes) -> tuple[int, str | None]:
    """Length of the prefix of ``data`` made of the magic and whole records.

    MCAP framing: 8-byte magic, then records ``opcode:u8 length:u64 body``; a
    finished file ends with the magic again after the footer."""
    n = len(data)
    if n < 8 or data[:8] != MCAP_MAGIC:
        return 0, "not an MCAP file (bad or missing magic)"
    pos = 8
    while pos < n:
        if pos + 9 > n:
            return pos, f"truncated record header at byte {pos}"
        opcode = data[pos]
        (length,) = struct.unpack_from("<Q", data, pos + 1)
        end = pos + 9 + length
        if end > n:
            return pos, f"truncated record (opcode 0x{opcode:02x}) at byte {pos}"
        pos = end
        if opcode == 0x02:  # footer: the closing magic follows
            if data[pos:pos + 8] == MCAP_MAGIC:
                return pos + 8, None
            return pos, "footer without closing magic"
    return pos, None


def read_json_mcap(source: str | os.PathLike | bytes, *, decode: bool = True) -> McapContents:
    """Read every complete record of a JSON MCAP file (see module docstring).

    ``source``: a path or the file's bytes. ``decode``: parse message JSON into
    ``JsonMessage.data`` (else ``data`` is ``None``). A file that is not MCAP at all
    raises ``ValueError``; truncation never raises."""
    if isinstance(source, (bytes, bytearray, memoryview)):
        data = bytes(source)
    else:
        with open(source, "rb") as fh:
            data = fh.read()
    out = McapContents(file_bytes=len(data))
    valid, problem = _complete_prefix(data)
    if valid == 0:
        raise ValueError(problem or "not an MCAP file")
    out.problem = problem
    schemas_by_id: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    reader = StreamReader(io.BytesIO(data[:valid]), validate_crcs=True)
    last_ok = 8
    try:
        for rec in reader.records:
            if isinstance(rec, Schema):
                schemas_by_id[rec.id] = rec
                if rec.name not in out.schemas:
                    out.schemas[rec.name] = json.loads(rec.data) if rec.data else {}
            elif isinstance(rec, Channel):
                channels[rec.id] = rec
                sch = schemas_by_id.get(rec.schema_id)
                out.topics[rec.topic] = sch.name if sch is not None else ""
                out.channel_metadata[rec.topic] = dict(rec.metadata)
            elif isinstance(rec, Message):
                ch = channels[rec.channel_id]
                sch = schemas_by_id.get(ch.schema_id)
                out.messages.append(JsonMessage(
                    topic=ch.topic, schema_name=sch.name if sch is not None else "",
                    log_time=rec.log_time, publish_time=rec.publish_time,
                    data=json.loads(rec.data) if decode else None, raw=bytes(rec.data)))
            elif isinstance(rec, Metadata):
                out.metadata.append((rec.name, dict(rec.metadata)))
            elif isinstance(rec, Attachment):
                out.attachments.append((rec.name, rec.media_type, bytes(rec.data)))
            elif isinstance(rec, Footer):
                out.finished = True
            last_ok = reader._stream.count  # noqa: SLF001 (position after the record)
    except EndOfFile:
        if last_ok != valid:  # pragma: no cover - the framing walk makes this unreachable
            out.problem = f"record cut short after byte {last_ok}"
            valid = last_ok
        elif out.problem is None:
            out.problem = "no footer (still being written, or the writer was stopped)"
    except Exception as exc:  # a complete-looking but corrupt record ends the readable part
        out.problem = f"unreadable record after byte {last_ok}: {type(exc).__name__}: {exc}"
        valid = last_ok
    out.valid_bytes = valid
    return out


def rewrite_json_mcap(contents: McapContents, path: str | os.PathLike,
                      keep: Callable[[JsonMessage], bool] | None = None,
                      compression: str = "zstd") -> None:
    """Write ``contents`` as a valid, finished MCAP file at ``path``, atomically
    (temp file in the same folder, fsync, rename). Metadata and attachments are
    kept; messages are kept if ``keep`` is None or ``keep(msg)`` is true."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
    _chmod_default(fd)
    try:
        with os.fdopen(fd, "wb") as fh:
            w = JsonMcapWriter(fh, compression=compression)
            copy_into(w, contents, keep)
            w.finish()
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    _fsync_dir(path.parent)


def copy_into(w: JsonMcapWriter, contents: McapContents,
              keep: Callable[[JsonMessage], bool] | None = None,
              metadata: bool = True, attachments: bool = True) -> None:
    """Copy channels, (kept) messages, and optionally metadata and attachments of
    ``contents`` into the open writer ``w`` (message bytes copied unchanged)."""
    if metadata:
        for name, md in contents.metadata:
            w.add_metadata(name, md)
    if attachments:
        for name, media_type, blob in contents.attachments:
            w.add_attachment(name, media_type, blob)
    for topic, sname in contents.topics.items():
        w.add_channel(topic, contents.schemas.get(sname) or {"title": sname or topic},
                      contents.channel_metadata.get(topic))
    for m in contents.messages:
        if keep is None or keep(m):
            w.write_raw(m.topic, m.raw, m.log_time, m.publish_time)


def _chmod_default(fd: int) -> None:
    """Give a ``mkstemp`` file (mode 0600) the mode a plain ``open`` would (0666 & ~umask).
    The umask is read from /proc (setting it to read it would race other threads)."""
    mask = 0o022
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    mask = int(line.split()[1], 8)
                    break
    except (OSError, ValueError):
        pass
    try:
        os.fchmod(fd, 0o666 & ~mask)
    except OSError:
        pass


def _fsync_dir(folder: Path) -> None:
    try:
        dfd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(dfd)
    except OSError:
        pass
    finally:
        os.close(dfd)


def iter_topics(contents: McapContents, topics: Iterable[str]) -> dict[str, list[JsonMessage]]:
    """``{topic: [messages]}`` for the given topics (each list in file order)."""
    wanted = {t: [] for t in topics}
    for m in contents.messages:
        if m.topic in wanted:
            wanted[m.topic].append(m)
    return wanted
