"""The Foxglove live view: a WebSocket server that serves fd topics as ROS 2 messages
(``ros2msg`` schemas, CDR payloads), decimated for display, plus the car in 3D (no rclpy).

:class:`LiveView` owns one ``foxglove`` server (its own :class:`foxglove.Context`) and one
channel per topic. Messages are offered to it serialised, exactly as DDS delivers them
(:meth:`LiveView.offer`): a channel nobody watches costs one dictionary look-up, and a
watched one passes at most ``max_rate`` messages per second (wall time) on to the server.
From the latest ``plant/state`` (``fd_msgs/VehicleState``) :meth:`LiveView.tick` builds the
car (:mod:`fd_bringup.live.viz_geometry`) at ``marker_rate`` as a ``visualization_msgs/
MarkerArray`` on ``/viz/car`` and the frames ``map`` -> ``base_link`` and ``map`` ->
``wheel_<c>`` as ``tf2_msgs/TFMessage`` on ``/tf``; it returns the MarkerArray's CDR bytes
so that a ROS node can publish the same message.

The schemas come from the recorder's typestore (:func:`fd_bringup.bag.bagio.ensure_type`:
ROS 2 Jazzy plus ``fd_msgs`` from their ``.msg`` files) or, for a bag, from the definitions
the bag stores. Used by the ``foxglove_bridge`` node (``fdsim run --foxglove``) and by
``fdsim replay --foxglove``.

The server binds 127.0.0.1 by default; :func:`check_bind` refuses an address that is not a
loopback one unless remote access is asked for explicitly (the server has no
authentication: anyone who reaches the port sees every topic).
"""

from __future__ import annotations

import argparse
import contextlib
import ipaddress
import math
import socket
import sys
import time
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from fd_common.schema import FdError

from fd_bringup import procs
from fd_bringup.bag import bagio
from fd_bringup.live.viz_geometry import (
    CORNERS,
    MARKER_TYPES,
    CarGeometry,
    corner_heights,
    quaternion_rpy,
    scene,
    state_from_vehicle_state,
)

VIZ_TOPIC = '/viz/car'
VIZ_TYPE = 'visualization_msgs/msg/MarkerArray'
TF_TOPIC = '/tf'
TF_TYPE = 'tf2_msgs/msg/TFMessage'
STATE_TOPIC = '/plant/state'
STATE_TYPE = 'fd_msgs/msg/VehicleState'
FRAME = 'map'

#: never served: ROS infrastructure, and the outputs of the live view itself
EXCLUDED = ('/rosout', '/parameter_events', VIZ_TOPIC, TF_TOPIC)


class LiveViewError(FdError):
    """The live view cannot start (a refused address, a port in use, foxglove missing)."""


def check_bind(host: str, allow_remote: bool = False) -> str:
    """Return ``host`` if the server may bind it, else raise :class:`LiveViewError`.

    Loopback addresses (127.0.0.0/8, ::1) and ``localhost`` are always allowed; anything
    else (``0.0.0.0``, a LAN address, a host name) only with ``allow_remote``.
    """
    text = str(host).strip()
    if not text:
        raise LiveViewError('Foxglove host is empty (use 127.0.0.1)')
    if allow_remote:
        return text
    if text.lower() == 'localhost':
        return text
    try:
        loopback = ipaddress.ip_address(text.strip('[]')).is_loopback
    except ValueError:
        loopback = False
    if not loopback:
        raise LiveViewError(
            f'Foxglove host {text!r} is not a loopback address: the live view has no '
            'authentication and would serve every topic to other machines; bind 127.0.0.1 '
            '(the default) or pass --foxglove-allow-remote to bind it anyway')
    return text


def check_port(port: int) -> int:
    """Return ``port`` if it is a TCP port number (0: any free port), else raise."""
    if not isinstance(port, int) or not 0 <= port <= 65535:
        raise LiveViewError(f'Foxglove port {port!r} is not a TCP port (0-65535)')
    return port


class RateLimiter:
    """Passes at most ``rate`` events per second of the clock it is given (0: all)."""

    def __init__(self, rate: float) -> None:
        if not (math.isfinite(rate) and rate >= 0):
            raise LiveViewError(f'display rate {rate!r} must be a finite number >= 0 [Hz]')
        self.period = 1.0 / rate if rate > 0 else 0.0
        self.last = -math.inf

    def due(self, now: float) -> bool:
        """True (and the event counted) when at least one period has passed since the last
        event that passed."""
        if now - self.last >= self.period:
            # keep the mean rate at ``rate`` when events come faster, never burst after a gap
            self.last = now if now - self.last > 2 * self.period else self.last + self.period
            return True
        return False


@dataclass
class _Topic:
    channel: Any
    msgtype: str
    header: bool
    limiter: RateLimiter
    sent: int = 0


def schema_text(msgtype: str) -> str:
    """The ``ros2msg`` definition of ``msgtype`` (the type followed by every type it uses),
    from the recorder's typestore."""
    ts = bagio.ensure_type(msgtype)
    return ts.generate_msgdef(msgtype, ros_version=2)[0]


def bag_topics(bag: str | Path) -> list[tuple[str, str, str | None]]:
    """``(topic, msgtype, ros2msg definition)`` of every topic of ``bag``, the definitions as
    the bag stores them (from the first message of each topic; None: today's)."""
    counts = bagio.topic_counts(bag)
    want = {t for t, (_mt, n) in counts.items() if n > 0}
    out: dict[str, tuple[str, str, str | None]] = {}
    for rec in bagio.iterate(bag, require=False):
        if rec.topic in out:
            if len(out) == len(want):
                break
            continue
        definition = None
        if rec.typestore is not None and rec.msgtype in rec.typestore.fielddefs:
            definition = rec.typestore.generate_msgdef(rec.msgtype, ros_version=2)[0]
        out[rec.topic] = (rec.topic, rec.msgtype, definition)
        if len(out) == len(want):
            break
    return list(out.values())


class LiveView:
    """A Foxglove WebSocket server for fd topics; see the module docstring.

    Parameters
    ----------
    host, port : str, int
        Address to bind (checked by :func:`check_bind`); port 0 takes a free one.
    allow_remote : bool
        Allow a non-loopback ``host``.
    max_rate : float
        Most messages per second and topic sent to the clients [Hz] (0: every message).
    marker_rate : float
        Rate of the car markers and frames [Hz] (0: none).
    geometry : CarGeometry, optional
        The car's geometry (default: the plant's default 7-DOF car).
    friction_full_scale : float
        Friction force at which a strut's colour saturates [N].
    rear_axle : bool
        Draw the rear axle (the 7-DOF car).
    name : str
        Server name shown by the app.
    topics : list of (topic, msgtype, definition), optional
        Topics to advertise before the server starts (definition None: the typestore's).
    """

    def __init__(self, host: str = '127.0.0.1', port: int = 8765, *,
                 allow_remote: bool = False, max_rate: float = 50.0,
                 marker_rate: float = 30.0, geometry: CarGeometry | None = None,
                 friction_full_scale: float = 1000.0, rear_axle: bool = True,
                 name: str = 'fd',
                 topics: list[tuple[str, str, str | None]] | None = None) -> None:
        host = check_bind(host, allow_remote)
        check_port(port)
        try:
            import foxglove  # noqa: PLC0415 (optional foxglove-sdk: a one-line error when missing)
        except ImportError:
            raise LiveViewError('the foxglove-sdk package is not installed (it is in '
                                'ros2_ws/requirements.lock: run ros2_ws/fdsim setup)') from None
        self._fg = foxglove
        self.max_rate = float(max_rate)
        RateLimiter(self.max_rate)               # validates
        self.geometry = geometry or CarGeometry()
        self.friction_full_scale = float(friction_full_scale)
        self.rear_axle = bool(rear_axle)
        self.context = foxglove.Context()
        self.host = host
        self.topics: dict[str, _Topic] = {}
        self._marker_limiter = RateLimiter(marker_rate) if marker_rate > 0 else None
        self._state: tuple[bytes | memoryview, Any] | None = None
        self._state_new = False
        self.viz = self._channel(VIZ_TOPIC, VIZ_TYPE, schema_text(VIZ_TYPE))
        self.tf = self._channel(TF_TOPIC, TF_TYPE, schema_text(TF_TYPE))
        # channels known now are in place before a client can connect (foxglove-sdk 0.30:
        # a channel added while a client connects may be advertised to it but unknown to
        # its session, which then refuses the client's subscription)
        for topic, msgtype, definition in topics or ():
            self.advertise(topic, msgtype, definition)
        self._store = bagio.typestore()
        self.markers_sent = 0
        try:
            self.server = foxglove.start_server(name=name, host=host.strip('[]'), port=port,
                                                context=self.context)
        except Exception as e:  # the SDK raises a RuntimeError subclass with the OS reason
            raise LiveViewError(f'cannot start the Foxglove server on {host}:{port}: '
                                f'{e}') from None

    # channels -----------------------------------------------------------------------------
    @property
    def port(self) -> int:
        """The TCP port the server listens on."""
        return int(self.server.port)

    @property
    def url(self) -> str:
        """The WebSocket URL to open in Foxglove."""
        host = f'[{self.host}]' if ':' in self.host else self.host
        return f'ws://{host}:{self.port}'

    def _channel(self, topic: str, msgtype: str, definition: str) -> Any:
        fg = self._fg
        schema = fg.Schema(name=msgtype, encoding='ros2msg', data=definition.encode())
        return fg.Channel(topic, schema=schema, message_encoding='cdr', context=self.context)

    def advertise(self, topic: str, msgtype: str, definition: str | None = None) -> bool:
        """Offer ``topic`` of ``msgtype`` to the clients (its ``ros2msg`` ``definition``, e.g.
        from a bag, or the typestore's); False when the type is unknown or the topic is
        excluded or already advertised."""
        if topic in self.topics or topic in EXCLUDED:
            return False
        try:
            text = definition or schema_text(msgtype)
            header = bagio.has_header(msgtype)
        except bagio.BagError:
            return False
        self.topics[topic] = _Topic(self._channel(topic, msgtype, text), msgtype, header,
                                    RateLimiter(self.max_rate))
        return True

    def watched(self, topic: str) -> bool:
        """True when a client subscribes to ``topic`` (the plant state also when one watches
        the car): a ROS node subscribes to a topic only then."""
        t = self.topics.get(topic)
        if t is not None and t.channel.has_sinks():
            return True
        return topic == STATE_TOPIC and self.car_watched()

    def car_watched(self) -> bool:
        """True when a client subscribes to the car markers or the frames."""
        return self.viz.has_sinks() or self.tf.has_sinks()

    # data ---------------------------------------------------------------------------------
    def offer(self, topic: str, data: bytes | memoryview, now: float | None = None,
              log_time: int | None = None, store: Any = None) -> bool:
        """Take one serialised message of ``topic``; True when it was sent to the clients.

        ``now`` is the wall clock for the decimation [s] (default ``time.monotonic()``),
        ``log_time`` the message's time [ns] (default: its header stamp, else the wall
        clock), ``store`` the typestore that decodes it (a bag's; default today's
        definitions): the car is drawn from the plant state decoded with it.
        """
        t = self.topics.get(topic)
        if t is None:
            return False
        if topic == STATE_TOPIC:
            self._state = (data, store)
            self._state_new = True
        if not t.channel.has_sinks():
            return False
        if not t.limiter.due(time.monotonic() if now is None else now):
            return False
        if log_time is None:
            log_time = bagio.header_stamp_ns(data) if t.header else time.time_ns()
        t.channel.log(bytes(data), log_time=int(log_time))
        t.sent += 1
        return True

    def tick(self, now: float | None = None, ros: bool = False) -> bytes | None:
        """Build and send the car from the latest plant state if one arrived since the last
        call, the marker period has passed and a client watches the car (or ``ros``: a ROS
        subscriber wants it); returns the MarkerArray's CDR bytes (None when nothing was
        built)."""
        if self._marker_limiter is None or not self._state_new:
            return None
        if not (ros or self.car_watched()):
            return None
        if not self._marker_limiter.due(time.monotonic() if now is None else now):
            return None
        self._state_new = False
        assert self._state is not None
        data, store = self._state
        msg = (store or self._store).deserialize_cdr(bytes(data), STATE_TYPE)
        stamp = bagio.header_stamp_ns(data)
        st = state_from_vehicle_state(msg)
        cdr = self.marker_cdr(scene(self.geometry, st, self.friction_full_scale,
                                    rear_axle=self.rear_axle and str(msg.model) == 'full_car'),
                              stamp)
        if self.viz.has_sinks():
            self.viz.log(cdr, log_time=stamp)
        if self.tf.has_sinks():
            self.tf.log(self.tf_cdr(st, stamp), log_time=stamp)
        self.markers_sent += 1
        return cdr

    # messages -----------------------------------------------------------------------------
    def _header(self, stamp: int, frame: str = FRAME) -> Any:
        T = self._store.types
        sec, nsec = divmod(int(stamp), 1_000_000_000)
        return T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](sec=sec,
                                                                                nanosec=nsec),
                                        frame_id=frame)

    def marker_cdr(self, markers: list[dict[str, Any]], stamp: int) -> bytes:
        """CDR bytes of a ``visualization_msgs/MarkerArray`` of the marker dicts of
        :func:`fd_bringup.live.viz_geometry.scene` (frame ``map``, stamp [ns])."""
        T = self._store.types
        g = 'geometry_msgs/msg/'
        empty = np.zeros(0, np.uint8)
        out = []
        for m in markers:
            (px, py, pz), (qx, qy, qz, qw) = m['pose']['position'], m['pose']['orientation']
            sx, sy, sz = m['scale']
            r, gr, b, a = m['color']
            out.append(T['visualization_msgs/msg/Marker'](
                header=self._header(stamp), ns=m['ns'], id=m['id'],
                type=MARKER_TYPES[m['type']], action=0,
                pose=T[g + 'Pose'](position=T[g + 'Point'](x=px, y=py, z=pz),
                                   orientation=T[g + 'Quaternion'](x=qx, y=qy, z=qz, w=qw)),
                scale=T[g + 'Vector3'](x=sx, y=sy, z=sz),
                color=T['std_msgs/msg/ColorRGBA'](r=r, g=gr, b=b, a=a),
                lifetime=T['builtin_interfaces/msg/Duration'](sec=0, nanosec=0),
                frame_locked=False, points=[], colors=[], texture_resource='',
                texture=T['sensor_msgs/msg/CompressedImage'](header=self._header(0, ''),
                                                              format='', data=empty),
                uv_coordinates=[], text='', mesh_resource='',
                mesh_file=T['visualization_msgs/msg/MeshFile'](filename='', data=empty),
                mesh_use_embedded_materials=False))
        msg = T[VIZ_TYPE](markers=out)
        return bytes(self._store.serialize_cdr(msg, VIZ_TYPE))

    def tf_cdr(self, st: Any, stamp: int) -> bytes:
        """CDR bytes of a ``tf2_msgs/TFMessage``: ``map`` -> ``base_link`` (the body at the
        centre of gravity) and ``map`` -> ``wheel_<c>`` (each wheel centre)."""
        T = self._store.types
        g = 'geometry_msgs/msg/'
        geom = self.geometry
        k = geom.exaggeration
        z_wheel0 = geom.pad_height + geom.wheel_radius
        z_body0 = z_wheel0 + geom.strut_length

        def tr(child: str, xyz: tuple[float, float, float],
               quat: tuple[float, float, float, float]) -> Any:
            return T[g + 'TransformStamped'](
                header=self._header(stamp), child_frame_id=child,
                transform=T[g + 'Transform'](
                    translation=T[g + 'Vector3'](x=xyz[0], y=xyz[1], z=xyz[2]),
                    rotation=T[g + 'Quaternion'](x=quat[0], y=quat[1], z=quat[2], w=quat[3])))
        body = corner_heights(geom, st)
        heave = st.heave if st.body is None else float(np.mean(body))
        frames = [tr('base_link', (0.0, 0.0, z_body0 + k * heave),
                     quaternion_rpy(k * st.roll, k * st.pitch))]
        for i, (x, y) in enumerate(geom.corner_xy()):
            frames.append(tr(f'wheel_{CORNERS[i]}',
                             (float(x), float(y), z_wheel0 + k * float(st.unsprung[i])),
                             (0.0, 0.0, 0.0, 1.0)))
        return bytes(self._store.serialize_cdr(T[TF_TYPE](transforms=frames), TF_TYPE))

    @classmethod
    def for_bag(cls, opts: LiveViewOptions, bag: str | Path) -> LiveView:
        """A live view for replaying ``bag``: the car's geometry from the plant parameters
        the bag's run metadata stores (defaults where it has none)."""
        try:
            doc = bagio.read_run_metadata(bag)
        except bagio.BagError:
            doc = {}
        node = (doc.get('nodes') or {}).get('/plant') or {}
        plant = node.get('params', {}) if isinstance(node, dict) else {}
        full = str(plant.get('model', 'full_car')) == 'full_car'
        view = cls(opts.host, opts.port, allow_remote=opts.allow_remote,
                   max_rate=opts.max_rate, geometry=CarGeometry.from_plant_params(plant),
                   rear_axle=full, name='fd replay', topics=bag_topics(bag))
        print(f'replay: Foxglove live view on {view.url}', file=sys.stderr, flush=True)
        return view

    def offer_record(self, rec: bagio.Record) -> bool:
        """Serve one bag record (advertised with the definitions its bag stores the first
        time its topic comes; its bag time is the log time) and update the car."""
        if rec.topic not in self.topics and rec.topic not in EXCLUDED:
            definition = None
            if rec.typestore is not None and rec.msgtype in rec.typestore.fielddefs:
                definition = rec.typestore.generate_msgdef(rec.msgtype, ros_version=2)[0]
            self.advertise(rec.topic, rec.msgtype, definition)
        sent = self.offer(rec.topic, rec.data, log_time=rec.timestamp, store=rec.typestore)
        self.tick()
        return sent

    def stats(self) -> dict[str, int]:
        """Messages sent to the clients per topic (and the car's updates)."""
        out = {n: t.sent for n, t in self.topics.items()}
        out[VIZ_TOPIC] = self.markers_sent
        return out

    def close(self) -> None:
        """Stop the server (the clients are disconnected)."""
        try:
            self.server.stop()
        except Exception:  # stopping twice, or at interpreter shutdown
            pass


# --------------------------------------------------------------------------------------------
# Command-line options and the bridge process (fdsim run / fdsim replay)
# --------------------------------------------------------------------------------------------

DEFAULT_PORT = 8765


@dataclass(frozen=True)
class LiveViewOptions:
    """What ``--foxglove ...`` asked for (validated by :func:`options_from_args`)."""

    host: str = '127.0.0.1'
    port: int = DEFAULT_PORT
    allow_remote: bool = False
    max_rate: float = 50.0

    @property
    def url(self) -> str:
        host = f'[{self.host.strip("[]")}]' if ':' in self.host else self.host
        return f'ws://{host}:{self.port}'


def add_options(ap: argparse.ArgumentParser) -> None:
    """``--foxglove`` and its options, for the commands that can serve a live view."""
    g = ap.add_argument_group('Foxglove live view')
    g.add_argument('--foxglove', action='store_true',
                   help='serve the topics and the car in 3D to Foxglove (app or web) over a '
                   f'WebSocket, ws://127.0.0.1:{DEFAULT_PORT} by default')
    g.add_argument('--foxglove-port', type=int, default=DEFAULT_PORT, metavar='PORT',
                   help=f'TCP port of the live view (default {DEFAULT_PORT})')
    g.add_argument('--foxglove-host', default='127.0.0.1', metavar='ADDR',
                   help='address to bind (default 127.0.0.1; a non-loopback address needs '
                   '--foxglove-allow-remote)')
    g.add_argument('--foxglove-allow-remote', action='store_true',
                   help='allow a non-loopback --foxglove-host (the server has no '
                   'authentication: anyone who reaches the port sees every topic)')
    g.add_argument('--foxglove-rate', type=float, default=50.0, metavar='HZ',
                   help='most messages per second and topic sent to Foxglove (default 50; '
                   '0: every message)')


def check_port_free(host: str, port: int) -> None:
    """Raise :class:`LiveViewError` when ``host:port`` cannot be bound (port 0: no check)."""
    if port == 0:
        return
    h = host.strip('[]')
    fam = socket.AF_INET6 if ':' in h else socket.AF_INET
    with socket.socket(fam, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((h, port))
        except OSError as e:
            raise LiveViewError(f'Foxglove port {h}:{port} cannot be bound ({e.strerror}): '
                                'another live view or program holds it; pass '
                                '--foxglove-port N') from None


def options_from_args(args: argparse.Namespace) -> LiveViewOptions | None:
    """The validated live-view options of :func:`add_options` (None without ``--foxglove``);
    raises :class:`LiveViewError` (a one-line error) for a refused address, a bad port or
    rate, or a port in use."""
    if not getattr(args, 'foxglove', False):
        return None
    host = check_bind(args.foxglove_host, args.foxglove_allow_remote)
    port = check_port(args.foxglove_port)
    RateLimiter(args.foxglove_rate)
    check_port_free(host, port)
    return LiveViewOptions(host=host, port=port, allow_remote=bool(args.foxglove_allow_remote),
                           max_rate=float(args.foxglove_rate))


def bridge_ros_args(opts: LiveViewOptions, plant: Mapping[str, Any] | None = None) -> list[str]:
    """``--ros-args`` of the ``foxglove_bridge`` node for ``opts`` and the plant's parameters
    (its geometry, and whether the car has a rear axle)."""
    geom = CarGeometry.from_plant_params(plant or {})
    full = str((plant or {}).get('model', 'full_car')) == 'full_car'
    vals: dict[str, Any] = {'host': opts.host, 'port': opts.port,
                            'allow_remote': opts.allow_remote, 'max_rate': opts.max_rate,
                            'a': geom.a, 'b': geom.b, 'track_front': geom.track_front,
                            'track_rear': geom.track_rear, 'rear_axle': full}
    out: list[str] = []
    for k, v in vals.items():
        text = str(v).lower() if isinstance(v, bool) else (repr(float(v)) if isinstance(
            v, float) else str(v))
        out += ['-p', f'{k}:={text}']
    return out


def start_bridge(opts: LiveViewOptions, plant: Mapping[str, Any] | None, *, env: dict[str, str],
                 log_dir: Path) -> Any:
    """Start the ``foxglove_bridge`` node process (a :class:`fd_bringup.procs.NodeProcess`)."""
    p = procs.NodeProcess('/foxglove_bridge', 'fd_bringup', 'foxglove_bridge',
                          bridge_ros_args(opts, plant), env=env, log_dir=log_dir)
    return p.start()


@contextlib.contextmanager
def serving(opts: LiveViewOptions | None, plant: Mapping[str, Any] | None,
            domain: int | None, log_dir: Path,
            log: Callable[[str], None] | None = None) -> Iterator[int | None]:
    """Run the ``foxglove_bridge`` node beside a graph for the ``with`` block.

    Yields the domain the graph must run in: ``domain``, or a private one allocated here
    when ``domain`` is None (the bridge must be in the graph's domain). Without ``opts``
    nothing is started and ``domain`` is yielded as it is. The bridge is stopped when the
    block ends; a bridge that failed is reported through ``log``, it never fails the run.
    """
    if opts is None:
        yield domain
        return
    if log is None:
        def log(text: str) -> None:
            print(text, file=sys.stderr)
    own = domain is None
    d = procs.allocate_domain() if own else int(domain)   # type: ignore[arg-type]
    bridge = None
    try:
        bridge = start_bridge(opts, plant, env=procs.ros_env(d), log_dir=log_dir)
        log(f'Foxglove live view on {opts.url} (layout: '
            f'{procs.REPO / "src/fd_bringup/foxglove/fd_layout.json"})')
        yield d
    finally:
        if bridge is not None:
            rc = bridge.stop(timeout=10.0)
            if rc not in (0, None, -2, -15, 130, 143):
                log(f'warning: the Foxglove live view ended with exit code {rc}: '
                    f'{bridge.last_error()}')
        if own:
            procs.release_domain(d)
