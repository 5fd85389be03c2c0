"""The ``/shared`` blackboard namespace across processes: one Zenoh key per blackboard entry.

After each tick, every ``/shared/<key>`` entry this process changed is put on ``bt/<run>/shared/<key>`` as
JSON (``{"agent", "tick", "value"}``; numpy arrays keep their dtype and shape). Other processes set it on
their blackboard between ticks, never during one. On the wall clock a write is applied as soon as its
sample arrives; on the shared sim clock the coordinator relays the writes of tick k with tick k+1, in the
scenario's agent order, so every process applies the same writes in the same tick.
"""

from __future__ import annotations

import json
import threading
from typing import Any

import numpy as np
import py_trees

from .session import Keys

_PREFIX = "/shared/"


def encode(value: Any) -> Any:
    """A JSON-able form of a blackboard value (numpy arrays and scalars tagged so they come back)."""
    if isinstance(value, np.ndarray):
        return {"__ndarray__": value.tolist(), "dtype": str(value.dtype), "shape": list(value.shape)}
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, dict):
        return {str(k): encode(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [encode(v) for v in value]
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    raise TypeError(f"a /shared value must be JSON data or numpy arrays, got {type(value).__name__}")


def decode(data: Any) -> Any:
    """Inverse of :func:`encode`."""
    if isinstance(data, dict):
        if "__ndarray__" in data:
            return np.asarray(data["__ndarray__"], dtype=data["dtype"]).reshape(data["shape"])
        return {k: decode(v) for k, v in data.items()}
    if isinstance(data, list):
        return [decode(v) for v in data]
    return data


def _shared_entries() -> dict[str, Any]:
    storage = py_trees.blackboard.Blackboard.storage
    return {key[len(_PREFIX):]: value for key, value in storage.items() if key.startswith(_PREFIX)}


class SharedSync:
    """Publishes this process's ``/shared`` writes per key and applies the others'.

    Args:
        session: The Zenoh session.
        keys: The run's key expressions.
        agent: This process's agent (its own samples are ignored).
        apply_directly: True on the wall clock (apply samples as they come); False on the shared sim clock
            (apply what the coordinator relays).
    """

    def __init__(self, session: Any, keys: Keys, agent: str, apply_directly: bool) -> None:
        self.session = session
        self.keys = keys
        self.agent = agent
        self.apply_directly = apply_directly
        self._synced: dict[str, str] = {}  # key -> JSON text last published or applied
        self._pending: list[tuple[str, Any]] = []
        self._lock = threading.Lock()
        self._subscriber: Any = None

    def start(self) -> None:
        """Take the current ``/shared`` entries as known (not to publish) and subscribe to the others'."""
        self._synced = {key: json.dumps(encode(value), sort_keys=True) for key, value in _shared_entries().items()}
        self._subscriber = self.session.declare_subscriber(self.keys.shared(), self._on_sample)

    def undeclare(self) -> None:
        if self._subscriber is not None:
            self._subscriber.undeclare()
            self._subscriber = None

    def publish_changes(self, tick: int) -> list[list[Any]]:
        """Put every entry changed since the last call; returns ``[[key, encoded value], ...]``."""
        changes = []
        for key, value in sorted(_shared_entries().items()):
            encoded = encode(value)
            text = json.dumps(encoded, sort_keys=True)
            if self._synced.get(key) == text:
                continue
            with self._lock:
                self._synced[key] = text
            changes.append([key, encoded])
            payload = json.dumps({"agent": self.agent, "tick": tick, "value": encoded}).encode()
            self.session.put(self.keys.shared(key), payload)
        return changes

    def _on_sample(self, sample: Any) -> None:
        data = json.loads(sample.payload.to_bytes())
        if not self.apply_directly or data.get("agent") == self.agent:
            return
        key = str(sample.key_expr)[len(self.keys.shared("")):]
        with self._lock:
            self._pending.append((key, data["value"]))

    def queue_relayed(self, relay: list[list[Any]]) -> None:
        """Writes relayed by the coordinator: ``[[tick, agent, key, value], ...]`` (Zenoh thread)."""
        with self._lock:
            self._pending.extend((key, value) for _, agent, key, value in relay if agent != self.agent)

    def apply_relayed(self, relay: list[list[Any]]) -> None:
        """The coordinator applies what it relays (main thread)."""
        self.queue_relayed(relay)
        self.apply_pending()

    def apply_pending(self) -> None:
        """Set the received writes on the blackboard, in order (main thread, between ticks)."""
        with self._lock:
            pending, self._pending = self._pending, []
        for key, encoded in pending:
            py_trees.blackboard.Blackboard.set(_PREFIX + key, decode(encoded))
            with self._lock:
                self._synced[key] = json.dumps(encoded, sort_keys=True)

    def snapshot(self) -> dict[str, Any]:
        """The entries as last published or applied (for a joining process; any thread)."""
        with self._lock:
            synced = dict(self._synced)
        return {key: json.loads(text) for key, text in synced.items()}

    def adopt_snapshot(self, entries: dict[str, Any]) -> None:
        """Start from the others' view of ``/shared`` (a late joiner)."""
        for key, encoded in entries.items():
            py_trees.blackboard.Blackboard.set(_PREFIX + key, decode(encoded))
            with self._lock:
                self._synced[key] = json.dumps(encoded, sort_keys=True)
