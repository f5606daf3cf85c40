"""Security, fail closed: a DDS-Security request that rcl would not honour, or that the
middleware cannot provide, is refused (:class:`SecurityError`) before any fd participant
exists, never run insecure; :func:`one_line` formats an rcl error in one line.
"""

from __future__ import annotations

import os
import re

import rclpy

from fd_common.schema import FdError


class SecurityError(FdError):
    """DDS-Security was requested but cannot be provided: refuse to run (never insecure)."""


_FALSE = ('', '0', 'false', 'no', 'off')


def security_requested(env: dict[str, str] | None = None) -> bool:
    """True when ``ROS_SECURITY_ENABLE`` asks for security in any spelling (rcl itself only
    honours the exact string ``true``; anything else truthy would silently run insecure)."""
    env = os.environ if env is None else env
    return env.get('ROS_SECURITY_ENABLE', '').strip().lower() not in _FALSE


def check_security_env(env: dict[str, str] | None = None) -> None:
    """Refuse a security request that rcl would not honour or would honour only permissively.

    Raises :class:`SecurityError` (one line) when ``ROS_SECURITY_ENABLE`` is truthy but not
    exactly ``true``, when ``ROS_SECURITY_KEYSTORE`` is unset or not a directory, or when
    ``ROS_SECURITY_STRATEGY`` is set to anything but ``Enforce``. With security requested and
    no strategy set, ``Enforce`` is set here (rcl's default, Permissive, runs unsecured when an
    enclave is missing).
    """
    real = os.environ if env is None else env
    if not security_requested(real):
        return
    val = real.get('ROS_SECURITY_ENABLE', '')
    if val != 'true':
        raise SecurityError(f'security: ROS_SECURITY_ENABLE={val!r}: rcl enables DDS-Security '
                            "only for the exact value 'true'; refusing to run unsecured")
    ks = real.get('ROS_SECURITY_KEYSTORE', '')
    if not ks or not os.path.isdir(ks):
        raise SecurityError(f'security: ROS_SECURITY_ENABLE=true but ROS_SECURITY_KEYSTORE='
                            f'{ks!r} is not a keystore directory (see SECURITY.md); refusing to '
                            'run unsecured')
    strategy = real.get('ROS_SECURITY_STRATEGY', '')
    if strategy and strategy != 'Enforce':
        raise SecurityError(f'security: ROS_SECURITY_STRATEGY={strategy!r}: fd runs secured only '
                            "with 'Enforce' (Permissive falls back to no security)")
    real['ROS_SECURITY_STRATEGY'] = 'Enforce'


def security_failure(exc: BaseException) -> SecurityError:
    """One-line :class:`SecurityError` for an rcl failure while security was requested."""
    first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    rest = ' '.join(str(exc).split()) if 'security libraries' in str(exc) else first
    why = re.sub(r',? at /\S+:\d+', '', rest)
    return SecurityError(f'security: ROS_SECURITY_ENABLE=true but the middleware cannot provide '
                         f'DDS-Security ({why}); the PyPI Fast DDS wheel is built without it: '
                         'use a system ROS 2 install (SECURITY.md) or unset ROS_SECURITY_ENABLE')


_security_ok: bool = False


def ensure_security_capable(context=None) -> None:
    """Fail closed: when security is requested, prove that a secured participant can be
    created (a throw-away node in a private Context) before any fd node exists.

    Cost: nothing when ``ROS_SECURITY_ENABLE`` is unset; one extra participant otherwise.
    """
    global _security_ok
    if _security_ok or not security_requested():
        return
    check_security_env()
    ctx = rclpy.Context()
    try:
        rclpy.init(context=ctx)
        n = rclpy.create_node('fd_security_preflight', context=ctx,
                              enable_rosout=False, start_parameter_services=False)
        n.destroy_node()
    except FdError:
        raise
    except Exception as e:
        raise security_failure(e) from None
    finally:
        rclpy.try_shutdown(context=ctx)
    _security_ok = True


def one_line(exc: BaseException) -> str:
    """First line of an rcl/rclpy error without the C source locations."""
    text = str(exc).strip()
    first = text.splitlines()[0] if text else type(exc).__name__
    return re.sub(r',? at /\S+:\d+', '', first)
