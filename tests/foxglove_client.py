"""A small Foxglove WebSocket client for the tests: what a Foxglove app does when it connects.

It speaks the protocol (ws subprotocol ``foxglove.sdk.v1``): reads the server's
``serverInfo`` and ``advertise`` messages, subscribes to topics by name, and
collects the binary ``messageData`` frames (opcode 1: subscription id u32, log
time u64, payload) per topic.
"""

from __future__ import annotations

import json
import struct
import time
from collections import defaultdict

from websockets.sync.client import ClientConnection, connect

SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA = 0x01


class FoxgloveClient:
    def __init__(self, url: str, timeout: float = 30.0) -> None:
        self.connection: ClientConnection = connect(url, subprotocols=[SUBPROTOCOL], open_timeout=timeout).__enter__()
        self.channels: dict[str, dict] = {}
        self.received: dict[str, list[bytes]] = defaultdict(list)
        self._topic_of: dict[int, str] = {}

    def __enter__(self) -> FoxgloveClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.connection.close()

    def wait_for_channels(self, topics: list[str], timeout: float) -> None:
        self.receive_until(lambda: all(t in self.channels for t in topics), timeout,
                           f"channels {topics} advertised")

    def subscribe(self, topics: list[str]) -> None:
        subscriptions = []
        for topic in topics:
            sub_id = len(self._topic_of) + 1
            self._topic_of[sub_id] = topic
            subscriptions.append({"id": sub_id, "channelId": self.channels[topic]["id"]})
        self.connection.send(json.dumps({"op": "subscribe", "subscriptions": subscriptions}))

    def receive_until(self, done, timeout: float, what: str) -> None:
        """Read messages until ``done()``; AssertionError naming ``what`` after ``timeout`` seconds."""
        deadline = time.monotonic() + timeout
        while not done():
            left = deadline - time.monotonic()
            if left <= 0:
                raise AssertionError(f"no {what} within {timeout} s; channels {sorted(self.channels)}, "
                                     f"received {({t: len(m) for t, m in self.received.items()})}")
            try:
                frame = self.connection.recv(timeout=min(left, 1.0))
            except TimeoutError:
                continue
            self._take(frame)

    def _take(self, frame: str | bytes) -> None:
        if isinstance(frame, str):
            message = json.loads(frame)
            if message.get("op") == "advertise":
                for channel in message["channels"]:
                    self.channels[channel["topic"]] = channel
            return
        if frame[0] == MESSAGE_DATA:
            sub_id, _log_time = struct.unpack_from("<IQ", frame, 1)
            self.received[self._topic_of.get(sub_id, "?")].append(bytes(frame[13:]))
