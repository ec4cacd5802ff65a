"""rosbag2-compatible MCAP bags, written with the ``mcap`` package and read back with ``rosbags``.

A bag is a directory with ``metadata.yaml`` (rosbag2 version 9) and ``<name>.mcap``: profile ``ros2``,
message encoding ``cdr``, schemas ``ros2msg`` with nested definitions, channel metadata
``offered_qos_profiles`` and ``topic_type_hash``, and a ``rosbag2`` metadata record. Each message keeps
its receive time (MCAP log time) and its publisher's source time (MCAP publish time).

Crash safety: the file is written through to the OS and the writer emits one chunk every
``chunk_size`` bytes, so after a SIGKILL the file holds every completed chunk; at most one chunk (by default
256 KiB, about 0.3 s of the stack at 1 kHz) is lost. :func:`repair_bag` rebuilds the summary, footer and
metadata.yaml from what survived.
"""

from __future__ import annotations

import io
import os
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from ament_index_python.packages import get_package_share_directory
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

ROS_DISTRO = 'jazzy'
DEFAULT_CHUNK_SIZE = 256 * 1024


def typestore() -> Typestore:
    """Rosbags type store with the Jazzy standard types and every cdpr_msgs message."""
    store = get_typestore(Stores.ROS2_JAZZY)
    share = Path(get_package_share_directory('cdpr_msgs')) / 'msg'
    types: dict[str, Any] = {}
    for path in sorted(share.glob('*.msg')):
        types.update(get_types_from_msg(path.read_text(encoding='utf-8'), f'cdpr_msgs/msg/{path.stem}'))
    store.register(types)
    return store


def qos_dicts(profiles: list[Any]) -> list[dict[str, Any]]:
    """rosbag2 v9 QoS dictionaries of rclpy QoS profiles (as ``ros2 bag`` writes them)."""
    out = []
    for q in profiles:
        def dur(d: Any) -> dict[str, int]:
            ns = d.nanoseconds
            return {'sec': ns // 1_000_000_000, 'nsec': ns % 1_000_000_000}
        out.append({
            'history': q.history.name.lower(), 'depth': int(q.depth),
            'reliability': q.reliability.name.lower(), 'durability': q.durability.name.lower(),
            'deadline': dur(q.deadline), 'lifespan': dur(q.lifespan), 'liveliness': q.liveliness.name.lower(),
            'liveliness_lease_duration': dur(q.liveliness_lease_duration),
            'avoid_ros_namespace_conventions': bool(q.avoid_ros_namespace_conventions),
        })
    return out


class _DirectFile:
    """A write-through file: each write goes to the OS at once.

    A SIGKILL so loses only the chunk the MCAP writer is still assembling in memory (mcap wraps raw
    files in a buffer it never flushes).
    """

    def __init__(self, path: Path) -> None:
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        self._pos = 0

    def write(self, data: bytes) -> int:
        view = memoryview(data)
        while view:
            n = os.write(self._fd, view)
            view = view[n:]
            self._pos += n
        return len(data)

    def tell(self) -> int:
        return self._pos

    def flush(self) -> None:
        pass

    def close(self) -> None:
        os.fsync(self._fd)
        os.close(self._fd)


@dataclass
class _Topic:
    name: str
    msgtype: str
    type_hash: str
    qos: list[dict[str, Any]]
    channel_id: int
    count: int = 0


@dataclass
class BagWriter:
    """Writes one rosbag2 MCAP bag; :meth:`close` finishes the file and writes metadata.yaml."""

    path: Path
    chunk_size: int = DEFAULT_CHUNK_SIZE
    custom_data: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.path = Path(self.path)
        if self.path.exists():
            raise FileExistsError(f'{self.path} exists already: a bag is never overwritten')
        self.path.mkdir(parents=True)
        self.file_name = f'{self.path.name}.mcap'
        self._stream = _DirectFile(self.path / self.file_name)
        self._writer = Writer(self._stream,  # type: ignore[arg-type]  # it only calls write, tell and flush
                              chunk_size=self.chunk_size, compression=CompressionType.ZSTD)
        self._writer.start(profile='ros2', library='cdpr_bringup_scripts recorder')
        if self.custom_data:
            # Written at once, outside any chunk, so the run's settings survive a SIGKILL.
            self._writer.add_metadata('cdpr_run', dict(self.custom_data))
        self._store = typestore()
        self._schemas: dict[str, int] = {}
        self.topics: dict[str, _Topic] = {}
        self.start_ns: int | None = None
        self.end_ns = 0
        self.closed = False

    def add_topic(self, name: str, msgtype: str, qos: list[dict[str, Any]], type_hash: str = '') -> None:
        """Register a topic (idempotent)."""
        if name in self.topics:
            return
        if msgtype not in self._schemas:
            msgdef, _ = self._store.generate_msgdef(msgtype, ros_version=2)
            self._schemas[msgtype] = self._writer.register_schema(msgtype, 'ros2msg', msgdef.encode())
        type_hash = type_hash or self._store.hash_rihs01(msgtype)
        qos_text = yaml.safe_dump(qos, default_flow_style=False, sort_keys=False)
        cid = self._writer.register_channel(name, 'cdr', self._schemas[msgtype],
                                            {'offered_qos_profiles': qos_text, 'topic_type_hash': type_hash})
        self.topics[name] = _Topic(name, msgtype, type_hash, qos, cid)

    def write(self, topic: str, data: bytes, log_time: int, publish_time: int) -> None:
        """Write one serialized (CDR) message; times in ns."""
        t = self.topics[topic]
        self._writer.add_message(t.channel_id, log_time, data, publish_time, t.count)
        t.count += 1
        self.start_ns = log_time if self.start_ns is None else min(self.start_ns, log_time)
        self.end_ns = max(self.end_ns, log_time)

    def metadata(self) -> dict[str, Any]:
        """The rosbag2 (version 9) metadata of what was written."""
        return bag_metadata(
            self.file_name, list(self.topics.values()), self.start_ns or 0, self.end_ns, self.custom_data
        )

    def close(self) -> None:
        """Finish the MCAP file (summary, footer) and write metadata.yaml."""
        if self.closed:
            return
        self.closed = True
        meta = self.metadata()
        self._writer.add_metadata(
            'rosbag2', {'serialized_metadata': yaml.safe_dump(meta['rosbag2_bagfile_information'])}
        )
        self._writer.finish()
        self._stream.close()
        write_metadata_yaml(self.path, meta)


def bag_metadata(
    file_name: str, topics: list[Any], start_ns: int, end_ns: int, custom: dict[str, str]
) -> dict[str, Any]:
    """metadata.yaml content (rosbag2 version 9) for one MCAP file."""
    count = sum(t.count for t in topics)
    duration = max(0, end_ns - start_ns)
    return {'rosbag2_bagfile_information': {
        'version': 9,
        'storage_identifier': 'mcap',
        'relative_file_paths': [file_name],
        'duration': {'nanoseconds': duration},
        'starting_time': {'nanoseconds_since_epoch': start_ns},
        'message_count': count,
        'topics_with_message_count': [
            {'topic_metadata': {'name': t.name, 'type': t.msgtype, 'serialization_format': 'cdr',
                                'offered_qos_profiles': t.qos, 'type_description_hash': t.type_hash},
             'message_count': t.count} for t in topics],
        'compression_format': '',
        'compression_mode': '',
        'files': [{'path': file_name, 'starting_time': {'nanoseconds_since_epoch': start_ns},
                   'duration': {'nanoseconds': duration}, 'message_count': count}],
        'custom_data': dict(custom) or None,
        'ros_distro': ROS_DISTRO,
    }}


def write_metadata_yaml(bag: Path, meta: dict[str, Any]) -> None:
    """Write metadata.yaml atomically (a crash never leaves half a file)."""
    tmp = bag / 'metadata.yaml.tmp'
    tmp.write_text(yaml.safe_dump(meta, default_flow_style=False, sort_keys=False), encoding='utf-8')
    os.replace(tmp, bag / 'metadata.yaml')


def mcap_file(bag: Path) -> Path:
    """The .mcap file of a bag directory (or the path itself if it is a file)."""
    bag = Path(bag)
    if bag.is_file():
        return bag
    files = sorted(bag.glob('*.mcap'))
    if not files:
        raise FileNotFoundError(f'no .mcap file in {bag}')
    return files[0]


@dataclass
class Salvage:
    """What a (possibly truncated) MCAP file still holds."""

    schemas: dict[int, Schema]
    channels: dict[int, Channel]
    messages: list[Message]
    metadata: list[Metadata]
    complete: bool              # the footer was read: the file was closed properly
    error: str = ''


def salvage(path: Path) -> Salvage:
    """Read every record of an MCAP file in order, stopping cleanly at a truncation."""
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    messages: list[Message] = []
    metadata: list[Metadata] = []
    complete = False
    error = ''
    from mcap.records import Footer
    with open(path, 'rb') as f:
        data = f.read()
    try:
        for rec in StreamReader(io.BytesIO(data), skip_magic=False, emit_chunks=False).records:
            if isinstance(rec, Schema):
                schemas[rec.id] = rec
            elif isinstance(rec, Channel):
                channels[rec.id] = rec
            elif isinstance(rec, Message):
                messages.append(rec)
            elif isinstance(rec, Metadata):
                metadata.append(rec)
            elif isinstance(rec, Footer):
                complete = True
    except Exception as exc:   # a truncated last chunk or record: keep everything before it
        error = f'{type(exc).__name__}: {exc}'
    return Salvage(schemas, channels, messages, metadata, complete, error)


def repair_bag(bag: Path) -> dict[str, Any]:
    """Rebuild a bag whose recorder died: a complete MCAP file and metadata.yaml from what survived.

    The damaged file is kept beside the new one as ``<name>.mcap.damaged``.

    Returns:
        A summary: messages kept per topic, whether the file was already complete, the read error.
    """
    bag = Path(bag)
    src = mcap_file(bag)
    got = salvage(src)
    damaged = src.with_suffix('.mcap.damaged')
    os.replace(src, damaged)
    custom: dict[str, str] = {}
    for md in got.metadata:
        if md.name == 'cdpr_run':
            custom.update(md.metadata)
    with open(src, 'wb') as stream:
        w = Writer(stream, compression=CompressionType.ZSTD)
        w.start(profile='ros2', library='cdpr-bag-repair')
        if custom:
            w.add_metadata('cdpr_run', custom)
        sid = {s.id: w.register_schema(s.name, s.encoding, s.data) for s in got.schemas.values()}
        cid = {
            c.id: w.register_channel(c.topic, c.message_encoding, sid.get(c.schema_id, 0), dict(c.metadata))
            for c in got.channels.values()
        }
        topics: dict[int, _Topic] = {}
        for c in got.channels.values():
            schema = got.schemas.get(c.schema_id)
            qos = yaml.safe_load(c.metadata.get('offered_qos_profiles', '[]')) or []
            topics[c.id] = _Topic(
                c.topic, schema.name if schema else '', c.metadata.get('topic_type_hash', ''), qos, cid[c.id]
            )
        start, end = None, 0
        for m in got.messages:
            w.add_message(cid[m.channel_id], m.log_time, m.data, m.publish_time, m.sequence)
            topics[m.channel_id].count += 1
            start = m.log_time if start is None else min(start, m.log_time)
            end = max(end, m.log_time)
        meta = bag_metadata(src.name, list(topics.values()), start or 0, end, custom)
        w.add_metadata(
            'rosbag2', {'serialized_metadata': yaml.safe_dump(meta['rosbag2_bagfile_information'])}
        )
        w.finish()
    write_metadata_yaml(bag, meta)
    return {'complete_before': got.complete, 'read_error': got.error,
            'messages': {t.name: t.count for t in topics.values()}}


def read_messages(bag: Path, topics: set[str] | None = None) -> Iterator[tuple[str, str, int, Any]]:
    """Deserialized messages of a bag through rosbags: (topic, type, log time ns, message)."""
    from rosbags.rosbag2 import Reader
    store = typestore()
    with Reader(bag) as reader:
        conns = [c for c in reader.connections if topics is None or c.topic in topics]
        if not conns:                       # rosbags reads every connection for an empty list
            return
        for conn, t, raw in reader.messages(connections=conns):
            yield conn.topic, conn.msgtype, t, store.deserialize_cdr(raw, conn.msgtype)


def custom_data(bag: Path) -> dict[str, str]:
    """The custom_data of a bag's metadata.yaml."""
    meta = yaml.safe_load((Path(bag) / 'metadata.yaml').read_text(encoding='utf-8'))
    return meta['rosbag2_bagfile_information'].get('custom_data') or {}
