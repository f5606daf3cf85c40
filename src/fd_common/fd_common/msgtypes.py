"""Message classes by their ROS type name (``pkg/msg/Name``), for nodes that handle topics
whose type is a parameter (the recorder, the fault relay, the live view)."""

from __future__ import annotations

import importlib
from typing import Any

from fd_common.schema import ParameterError

__all__ = ['message_class']


def message_class(name: str, what: str = 'msg_type') -> Any:
    """``pkg/msg/Name`` (or ``pkg.msg.Name``) -> the generated message class.

    Raises :class:`ParameterError` naming ``what`` (the parameter that held the name) when
    the name is malformed or the type is not installed.
    """
    parts = str(name).replace('.', '/').split('/')
    if len(parts) != 3 or parts[1] != 'msg' or not all(parts):
        raise ParameterError(f'{what}: {name!r} is not of the form package/msg/Name')
    try:
        return getattr(importlib.import_module(f'{parts[0]}.msg'), parts[2])
    except (ImportError, AttributeError):
        raise ParameterError(f'{what}: {name!r} is not an installed message type') from None
