"""A run served live over the Foxglove WebSocket protocol, with the topics and bytes it records.

``adrl launch FILE --foxglove [HOST:]PORT`` starts one in the environment's process
(or in the launcher's, with ``--in-process``): Foxglove (Open connection ->
Foxglove WebSocket -> ws://HOST:PORT) sees every recorded topic with its
rosbag2 schema (``ros2msg``, CDR), as it happens. The server is foxglove-sdk's
(Rust, its own threads), so a message costs the run a copy, not a send.

The protocol has no latching: a viewer that subscribes to a latched topic (the
map, ``/tf_static``, the run record) is sent its last message again, from the
run's own thread at its next write or flush (the SDK's callbacks run on its
threads and only mark the topic).
"""

from __future__ import annotations

import threading
from collections.abc import Mapping
from typing import Any

from ..errors import LogError
from ..msgdefs import full_definition
from ..names import RECORDED_TOPICS, RUN_CONFIG_TOPIC
from .sinks import add_run_topics

DEFAULT_PORT = 8765
"""Foxglove's own default port."""
DEFAULT_HOST = "127.0.0.1"
"""Only this machine, unless the address names a host (``0.0.0.0:8765`` serves every interface)."""


def parse_address(text: str) -> tuple[str, int]:
    """``PORT`` or ``HOST:PORT`` -> (host, port); LogError naming the value otherwise."""
    host, _, port_text = text.rpartition(":")
    try:
        port = int(port_text)
    except ValueError:
        port = -1
    if not 0 <= port <= 65535 or (":" in text and not host):
        raise LogError(f"Foxglove address {text!r} is not PORT or HOST:PORT with a port 0..65535 "
                       f"(e.g. {DEFAULT_PORT} or 0.0.0.0:{DEFAULT_PORT})")
    return host or DEFAULT_HOST, port


def url_of(host: str, port: int) -> str:
    """Where Foxglove connects (a server on every interface is reached on this machine's loopback)."""
    return f"ws://{'127.0.0.1' if host == '0.0.0.0' else host}:{port}"


def latched(topic: str) -> bool:
    spec = RECORDED_TOPICS.get(topic)
    return topic == RUN_CONFIG_TOPIC or (spec is not None and spec.durability == "transient_local")


class _Subscriptions:
    """The latched topics viewers subscribed to since the run last looked (noted on the SDK's threads)."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.pending: set[str] = set()

    def note(self, topic: str) -> None:
        if latched(topic):
            with self.lock:
                self.pending.add(topic)

    def listener(self) -> Any:
        """A foxglove.websocket.ServerListener that notes subscriptions here."""
        from foxglove.websocket import ServerListener

        subscriptions = self

        class Listener(ServerListener):  # type: ignore[misc]
            def on_subscribe(self, client: Any, channel: Any) -> None:
                subscriptions.note(channel.topic)

        return Listener()


class LiveServer:
    """A Foxglove WebSocket server fed with a run's messages (a MessageSink, adrl/logs/sinks.py)."""

    def __init__(self, address: str, types: Mapping[str, str] | None = None) -> None:
        """``types``: the per-step topics' types where they are not the tile tasks' (``Wire.topic_types``)."""
        import foxglove  # here, not at the top: the CLI uses this module's address parsing without it

        self._foxglove = foxglove
        self.host, requested = parse_address(address)
        self._subscriptions = _Subscriptions()
        self._context = foxglove.Context()
        self._channels: dict[str, Any] = {}
        add_run_topics(self, types)  # before the server starts: a viewer that connects gets every channel at once; one
        # advertised while it connected, then subscribed to at once, was seen never to deliver (tests/ros/test_live_view.py)
        try:
            self._server = foxglove.start_server(name="adrl", host=self.host, port=requested, context=self._context,
                                                 server_listener=self._subscriptions.listener())
        except Exception as err:  # the SDK raises its own error types for a taken or forbidden address
            raise LogError(f"cannot serve Foxglove on {self.host}:{requested} ({err}); "
                           f"pass another port, e.g. --foxglove {requested + 1}") from None
        self.port: int = self._server.port
        self._last: dict[str, bytes] = {}

    @property
    def url(self) -> str:
        return url_of(self.host, self.port)

    def add_topic(self, topic: str, type_name: str, qos: str | None = None) -> None:
        if topic in self._channels:
            return
        schema = self._foxglove.Schema(name=type_name, encoding="ros2msg", data=full_definition(type_name).encode())
        self._channels[topic] = self._foxglove.Channel(topic, schema=schema, message_encoding="cdr",
                                                       context=self._context)

    def write(self, topic: str, data: bytes, log_time: int, publish_time: int | None = None) -> None:
        channel = self._channels.get(topic)
        if channel is None:
            raise LogError(f"topic {topic!r} was not added to the live server")
        if topic in _LATCHED:
            self._last[topic] = data
        if self._subscriptions.pending:
            self.maybe_flush()
        channel.log(data, log_time=log_time)

    def maybe_flush(self) -> None:
        """Send the latched topics again to viewers that subscribed since the last call."""
        if not self._subscriptions.pending:
            return
        with self._subscriptions.lock:
            topics, self._subscriptions.pending = self._subscriptions.pending, set()
        for topic in sorted(topics):
            if topic in self._last:
                self._channels[topic].log(self._last[topic])

    def close(self) -> None:
        self._server.stop()


_LATCHED = frozenset(topic for topic in [*RECORDED_TOPICS, RUN_CONFIG_TOPIC] if latched(topic))
