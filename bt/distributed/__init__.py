"""Agents in separate processes or machines: barriers, ``/shared`` and peer liveness over Eclipse Zenoh.

Needs the ``distributed`` extra (``pip install 'bt-coop[distributed]'``). See docs/distributed.md.
"""

from .hub import CLOCKS, LOST_REASON, ZenohBarrierHub
from .session import DEFAULT_LEASE_S, EndpointError, Keys, check_endpoint, free_loopback_ports, open_session

__all__ = [
    "CLOCKS", "DEFAULT_LEASE_S", "LOST_REASON", "EndpointError", "Keys", "ZenohBarrierHub", "check_endpoint",
    "free_loopback_ports", "open_session",
]
