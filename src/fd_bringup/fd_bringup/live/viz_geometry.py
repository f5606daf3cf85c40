"""Geometry of the car on its four-poster for the live view (pure: numpy only, no rclpy).

From the plant state (``fd_msgs/VehicleState``: heave, pitch, roll, the four unsprung
displacements, the road under each wheel and the corner friction forces) this module
computes where the body corners, the wheels and the four-poster pads are, and describes the
scene as a list of plain marker dicts (``ns``, ``id``, ``type``, ``pose``, ``scale``,
``color``) that :mod:`fd_bringup.live.liveview` turns into ``visualization_msgs/MarkerArray``.

Frames and signs (REP 103): ``map`` is fixed to the rig, x forward, y left, z up; the body
frame ``base_link`` has its origin at the centre of gravity. A corner ``c`` of the body sits
at ``(x_c, y_c)`` = ``(a, +t_f/2)``, ``(a, -t_f/2)``, ``(-b, +t_r/2)``, ``(-b, -t_r/2)``
for fl, fr, rl, rr. The plant's pitch ``alpha`` is positive nose-up (the thesis's sign);
REP 103's pitch, the right-hand angle about y-left, is ``theta = -alpha`` (positive
nose-down). Roll ``phi`` about x-forward is positive left side up in both. To first order
(the plant is linear, model-notes N8) a body corner moves by

    ``z_c = z - x_c theta + y_c phi``

so a pure heave moves every corner alike, a pitch ``theta`` lowers the front corners by
``a theta`` and raises the rear ones by ``b theta``, and a roll ``phi`` raises the left
corners by ``t/2 phi`` and lowers the right ones by the same. Displacements are measured
from static equilibrium; the drawing adds the static heights of :class:`CarGeometry`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from fd_common.corners import CORNERS

__all__ = ['CORNERS', 'MARKER_TYPES', 'CarGeometry', 'CarState', 'body_corner_heights',
           'corner_heights', 'friction_colour', 'quaternion_rpy', 'scene',
           'state_from_vehicle_state']

#: marker types used here, with their ``visualization_msgs/Marker`` codes
MARKER_TYPES = {'CUBE': 1, 'SPHERE': 2, 'CYLINDER': 3}


@dataclass(frozen=True)
class CarGeometry:
    """Plan geometry of the car (the plant's parameters) and display sizes.

    Attributes
    ----------
    a, b : float
        Centre of gravity to the front and to the rear suspension line [m] (the plant's
        ``full_car.a`` / ``full_car.b``).
    track_front, track_rear : float
        Lateral spacing of the front and rear suspension points [m].
    wheel_radius, wheel_width : float
        Display size of a wheel [m].
    strut_length : float
        Display height of a body corner above its wheel centre at static equilibrium [m].
    body_thickness : float
        Display thickness of the body slab [m].
    pad_size, pad_height : float
        Display plan size (square) and height of a four-poster pad [m].
    exaggeration : float
        Display factor on every displacement and angle (1: true scale).
    """

    a: float = 1.025
    b: float = 3.204
    track_front: float = 1.462
    track_rear: float = 1.462
    wheel_radius: float = 0.29
    wheel_width: float = 0.18
    strut_length: float = 0.30
    body_thickness: float = 0.25
    pad_size: float = 0.45
    pad_height: float = 0.10
    exaggeration: float = 1.0

    @classmethod
    def from_plant_params(cls, params: Mapping[str, Any], **display: float) -> CarGeometry:
        """Geometry from a plant parameter set (flat ``full_car.a`` keys or nested dicts);
        missing values keep the defaults. ``display`` overrides the display sizes."""
        flat: dict[str, Any] = {}
        for k, v in params.items():
            if isinstance(v, Mapping):
                flat.update({f'{k}.{kk}': vv for kk, vv in v.items()})
            else:
                flat[k] = v
        kw: dict[str, float] = {}
        for name in ('a', 'b', 'track_front', 'track_rear'):
            v = flat.get(f'full_car.{name}', flat.get(name))
            if isinstance(v, (int, float)) and math.isfinite(v) and v > 0:
                kw[name] = float(v)
        kw.update(display)
        return cls(**kw)

    def corner_xy(self) -> np.ndarray:
        """Plan positions ``(x, y)`` [m] of the four suspension points, shape (4, 2)."""
        hf, hr = 0.5 * self.track_front, 0.5 * self.track_rear
        return np.array([[self.a, hf], [self.a, -hf], [-self.b, hr], [-self.b, -hr]])


@dataclass(frozen=True)
class CarState:
    """What the drawing needs of one plant state (SI units, REP 103 angles).

    Attributes
    ----------
    heave : float
        Body displacement at the centre of gravity [m], positive up.
    pitch : float
        REP 103 pitch ``theta`` [rad], positive nose-down (``-alpha`` of the plant).
    roll : float
        Roll ``phi`` [rad], positive left side up.
    unsprung : ndarray
        Wheel (unsprung) displacements under fl, fr, rl, rr [m], positive up.
    road : ndarray
        Pad (road) displacements under fl, fr, rl, rr [m], positive up.
    friction : ndarray
        Corner friction forces on the body [N], positive up.
    body : ndarray or None
        Body-corner displacements [m] if known directly (the quarter car: working space +
        unsprung displacement); None: from heave, pitch and roll.
    """

    heave: float = 0.0
    pitch: float = 0.0
    roll: float = 0.0
    unsprung: np.ndarray = field(default_factory=lambda: np.zeros(4))
    road: np.ndarray = field(default_factory=lambda: np.zeros(4))
    friction: np.ndarray = field(default_factory=lambda: np.zeros(4))
    body: np.ndarray | None = None


def state_from_vehicle_state(msg: Any) -> CarState:
    """:class:`CarState` from an ``fd_msgs/VehicleState`` (any object with its fields).

    The full car's body is placed by heave, pitch and roll; the 1-DOF rig and the quarter car
    occupy one corner, whose body height is its working space plus its unsprung
    displacement (the other corners read 0).
    """
    unsprung = np.asarray(msg.unsprung_disp, float).reshape(4)
    body = None
    if str(msg.model) != 'full_car':
        body = np.asarray(msg.working_space, float).reshape(4) + unsprung
    return CarState(heave=float(msg.cg_disp), pitch=-float(msg.pitch), roll=float(msg.roll),
                    unsprung=unsprung, road=np.asarray(msg.road, float).reshape(4),
                    friction=np.asarray(msg.friction_force, float).reshape(4), body=body)


def body_corner_heights(geom: CarGeometry, heave: float, pitch: float,
                        roll: float) -> np.ndarray:
    """Body-corner displacements [m] of fl, fr, rl, rr from heave [m], REP 103 pitch [rad]
    (positive nose-down) and roll [rad] (positive left up): ``z - x_c theta + y_c phi``."""
    xy = geom.corner_xy()
    return heave - xy[:, 0] * pitch + xy[:, 1] * roll


def corner_heights(geom: CarGeometry, st: CarState) -> np.ndarray:
    """Body-corner displacements [m] of the state (its ``body`` if given)."""
    if st.body is not None:
        return np.asarray(st.body, float).reshape(4)
    return body_corner_heights(geom, st.heave, st.pitch, st.roll)


def friction_colour(force: float, full_scale: float) -> tuple[float, float, float, float]:
    """RGBA (each in [0, 1]) of a friction force [N]: grey at 0, towards red for a force
    pushing the body up, towards blue for one pulling it down, saturating at
    ``|force| >= full_scale``; a non-finite force or full scale gives grey."""
    grey = (0.6, 0.6, 0.6, 1.0)
    if not (math.isfinite(force) and math.isfinite(full_scale) and full_scale > 0):
        return grey
    s = min(1.0, abs(force) / full_scale)
    hot = (0.9, 0.1, 0.1) if force > 0 else (0.1, 0.3, 0.95)
    r, g, b = (grey[i] + s * (hot[i] - grey[i]) for i in range(3))
    return (r, g, b, 1.0)


def quaternion_rpy(roll: float, pitch: float, yaw: float = 0.0) -> tuple[float, float, float,
                                                                          float]:
    """Quaternion ``(x, y, z, w)`` of REP 103 roll, pitch, yaw [rad] (``R = Rz Ry Rx``)."""
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)


def _marker(ns: str, mid: int, kind: str, pos: Sequence[float],
            quat: Sequence[float], scale: Sequence[float],
            colour: Sequence[float]) -> dict[str, Any]:
    return {'ns': ns, 'id': int(mid), 'type': kind,
            'pose': {'position': tuple(float(v) for v in pos),
                     'orientation': tuple(float(v) for v in quat)},
            'scale': tuple(float(v) for v in scale),
            'color': tuple(float(v) for v in colour)}


def scene(geom: CarGeometry, st: CarState, friction_full_scale: float = 1000.0,
          rear_axle: bool = True) -> list[dict[str, Any]]:
    """The car on its rig as plain marker dicts, in frame ``map``.

    Parameters
    ----------
    geom : CarGeometry
        Plan geometry and display sizes.
    st : CarState
        The state to draw.
    friction_full_scale : float
        Friction force [N] at which a strut's colour saturates (:func:`friction_colour`).
    rear_axle : bool
        Draw the rigid rear axle (the 7-DOF car's) between the rear wheels.

    Returns
    -------
    list of dict
        ``body`` (CUBE), ``wheel`` ×4 (CYLINDER), ``pad`` ×4 (CUBE), ``strut`` ×4 (CUBE from
        the wheel centre to the body corner, coloured by that corner's friction force) and
        ``axle`` (CYLINDER); each with ``ns``, ``id``, ``type``, ``pose`` (position
        ``(x, y, z)`` [m], orientation ``(x, y, z, w)``), ``scale`` [m] and ``color`` RGBA.
    """
    k = geom.exaggeration
    xy = geom.corner_xy()
    body = k * corner_heights(geom, st)
    wheel = k * np.asarray(st.unsprung, float).reshape(4)
    road = k * np.asarray(st.road, float).reshape(4)
    z_wheel0 = geom.pad_height + geom.wheel_radius        # wheel centre at rest
    z_body0 = z_wheel0 + geom.strut_length                # body corner at rest
    out: list[dict[str, Any]] = []
    # body: a slab through the corners (its pose from the corner heights, so the quarter car
    # and the 7-DOF car are drawn alike)
    zf, zr = 0.5 * (body[0] + body[1]), 0.5 * (body[2] + body[3])
    zl, zright = 0.5 * (body[0] + body[2]), 0.5 * (body[1] + body[3])
    length = geom.a + geom.b
    width = 0.5 * (geom.track_front + geom.track_rear)
    pitch = math.atan2(zr - zf, length)                   # REP 103: nose down positive
    roll = math.atan2(zl - zright, width)
    quat = quaternion_rpy(roll, pitch)
    centre = (0.5 * (geom.a - geom.b), 0.0,
              z_body0 + 0.25 * float(body.sum()) + 0.5 * geom.body_thickness)
    out.append(_marker('body', 0, 'CUBE', centre, quat,
                       (length + 0.3, width + 0.2, geom.body_thickness), (0.55, 0.6, 0.7, 0.55)))
    wheel_q = quaternion_rpy(0.5 * math.pi, 0.0)          # cylinder axis along y
    for i in range(4):
        x, y = xy[i]
        out.append(_marker('wheel', i, 'CYLINDER', (x, y, z_wheel0 + wheel[i]), wheel_q,
                           (2 * geom.wheel_radius, 2 * geom.wheel_radius, geom.wheel_width),
                           (0.1, 0.1, 0.1, 1.0)))
        out.append(_marker('pad', i, 'CUBE', (x, y, 0.5 * geom.pad_height + road[i]),
                           (0.0, 0.0, 0.0, 1.0),
                           (geom.pad_size, geom.pad_size, geom.pad_height), (0.85, 0.65, 0.1, 1.0)))
        bottom, top = z_wheel0 + wheel[i], z_body0 + body[i]
        height = max(1e-3, top - bottom)
        ys = y - math.copysign(0.5 * geom.wheel_width + 0.06, y)   # inboard of the wheel
        out.append(_marker('strut', i, 'CUBE', (x, ys, 0.5 * (top + bottom)),
                           (0.0, 0.0, 0.0, 1.0), (0.08, 0.08, height),
                           friction_colour(float(st.friction[i]), friction_full_scale)))
    if rear_axle:
        dz = wheel[2] - wheel[3]
        axle_roll = math.atan2(dz, geom.track_rear)
        out.append(_marker('axle', 0, 'CYLINDER',
                           (-geom.b, 0.0, z_wheel0 + 0.5 * (wheel[2] + wheel[3])),
                           quaternion_rpy(0.5 * math.pi + axle_roll, 0.0),
                           (0.07, 0.07, math.hypot(geom.track_rear, dz)), (0.3, 0.3, 0.3, 1.0)))
    return out
