"""Log: a message to the ``bt.leaves`` logger and the trace."""

from __future__ import annotations

import enum
import logging

from py_trees.common import Status
from py_trees.ports import PortInformation

from bt.ports import Leaf

_log = logging.getLogger("bt.leaves")


class LogLevel(str, enum.Enum):
    """Severity of a Log message."""

    DEBUG = "debug"
    INFO = "info"
    WARNING = "warning"
    ERROR = "error"


_LEVELS = {LogLevel.DEBUG: logging.DEBUG, LogLevel.INFO: logging.INFO, LogLevel.WARNING: logging.WARNING,
           LogLevel.ERROR: logging.ERROR}


class Log(Leaf, register=False):
    """Log `message` to the ``bt.leaves`` logger and the trace (as the node's feedback), then SUCCESS."""

    INPUT_PORTS = {
        "message": PortInformation(str, required=True, description="the text"),
        "level": PortInformation(LogLevel, required=False, default_value=LogLevel.INFO,
                                 description="debug | info | warning | error"),
    }
    OUTPUT_PORTS: dict[str, PortInformation] = {}

    def update(self) -> Status:
        message = self.get_input("message")
        _log.log(_LEVELS[LogLevel(self.get_input("level"))], "%s: %s", self.name, message)
        self.feedback_message = message
        return Status.SUCCESS
