"""Opening a Zenoh session for one agent's process, and the key expressions the backend uses.

Sessions run in Zenoh's *peer* mode: processes connect to each other directly, no router is needed.
Multicast scouting is always off, so a session only talks to the endpoints it is given (and, through
gossip, to the peers those endpoints know). Endpoints are Zenoh locators ``<protocol>/<address>:<port>``,
e.g. ``tcp/127.0.0.1:7447`` or, between two machines, ``tcp/<address of the listening machine>:7447``.
"""

from __future__ import annotations

import json
import re
import socket
from typing import Any

DEFAULT_LEASE_S = 1.0
_ENDPOINT = re.compile(r"^(tcp|udp|tls|quic)/(\[[0-9a-fA-F:.]+\]|[^\s/:\[\]]+):(\d{1,5})$")


class EndpointError(ValueError):
    """An endpoint that is not ``<protocol>/<address>:<port>``."""


def check_endpoint(text: str) -> str:
    """Return ``text`` if it is a Zenoh locator such as ``tcp/127.0.0.1:7447``, else raise EndpointError."""
    match = _ENDPOINT.match(text)
    if match is None or not 0 <= int(match.group(3)) <= 65535:
        raise EndpointError(
            f"endpoint {text!r} is not <protocol>/<address>:<port> (e.g. tcp/127.0.0.1:7447; "
            "protocols: tcp, udp, tls, quic)"
        )
    return text


def free_loopback_ports(count: int) -> list[int]:
    """Ports on 127.0.0.1 that are free now (bound together so they differ, then released)."""
    sockets = []
    try:
        for _ in range(count):
            handle = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            handle.bind(("127.0.0.1", 0))
            sockets.append(handle)
        return [handle.getsockname()[1] for handle in sockets]
    finally:
        for handle in sockets:
            handle.close()


def zenoh_config(listen: list[str], connect: list[str], lease_s: float = DEFAULT_LEASE_S) -> Any:
    """A peer-mode config: listen and connect only where told, no multicast scouting.

    Args:
        listen: Endpoints this process accepts connections on (may be empty).
        connect: Endpoints of peers to connect to; Zenoh keeps retrying the ones not up yet.
        lease_s: Link lease: a peer silent this long (process frozen, cable pulled) is dropped, and with it
            its liveliness token. A process that dies closes its sockets and is dropped at once.
    """
    import zenoh

    if lease_s <= 0:
        raise ValueError(f"lease must be positive, got {lease_s}")
    config = zenoh.Config()
    config.insert_json5("mode", json.dumps("peer"))
    config.insert_json5("listen/endpoints", json.dumps([check_endpoint(e) for e in listen]))
    config.insert_json5("connect/endpoints", json.dumps([check_endpoint(e) for e in connect]))
    config.insert_json5("connect/exit_on_failure", "false")
    config.insert_json5("connect/timeout_ms", "-1")  # keep trying: peers may start later
    config.insert_json5("connect/retry", json.dumps({"period_init_ms": 50, "period_max_ms": 250,
                                                      "period_increase_factor": 2}))
    config.insert_json5("scouting/delay", "0")  # nothing to scout for: open at once
    # a link that does not complete its handshake in this time is given up (default 10 s; a frozen peer's
    # socket still accepts, so closing this session would wait that long)
    handshake_ms = str(max(1000, round(2000 * lease_s)))
    config.insert_json5("transport/unicast/open_timeout", handshake_ms)
    config.insert_json5("transport/unicast/accept_timeout", handshake_ms)
    config.insert_json5("scouting/multicast/enabled", "false")
    config.insert_json5("transport/link/tx/lease", str(max(1, round(lease_s * 1000))))
    config.insert_json5("transport/link/tx/keep_alive", "4")
    return config


def open_session(listen: list[str], connect: list[str], lease_s: float = DEFAULT_LEASE_S) -> Any:
    """Open a Zenoh peer session (see :func:`zenoh_config`)."""
    import zenoh

    return zenoh.open(zenoh_config(listen, connect, lease_s))


class Keys:
    """The key expressions of one run: ``bt/<run>/...``.

    ``alive/<agent>`` liveliness tokens; ``state/<agent>`` each party's barrier state;
    ``coord`` the coordinator's decisions (and, on the shared sim clock, its ticks);
    ``history/<agent>`` a queryable that tells a (re)joining process what happened so far;
    ``shared/<key>`` one ``/shared`` blackboard entry.
    """

    def __init__(self, run: str) -> None:
        if not run or any(c in run for c in "/*$?#"):
            raise ValueError(f"run id {run!r} must be non-empty and contain none of / * $ ? #")
        self.prefix = f"bt/{run}"

    def alive(self, agent: str = "*") -> str:
        return f"{self.prefix}/alive/{agent}"

    def state(self, agent: str = "*") -> str:
        return f"{self.prefix}/state/{agent}"

    def coord(self) -> str:
        return f"{self.prefix}/coord"

    def history(self, agent: str = "*") -> str:
        return f"{self.prefix}/history/{agent}"

    def shared(self, key: str = "**") -> str:
        return f"{self.prefix}/shared/{key}"

    def last_segment(self, key_expr: str) -> str:
        return str(key_expr).rsplit("/", 1)[-1]
