"""Right-side twins of left-side ``MjSpec`` elements: the reflection y -> -y of the
chassis frame (ISO 8855, y left), so that a vehicle is written from one side's data.

A reflection is not a rotation: the mirror image of a right-handed body frame is
left-handed. A twin body's frame is the image with one local axis reversed, the axis
closest to the mirror's normal (y for a frame parallel to the chassis frame; x for a rear
link whose x is its lateral pivot axis), which makes it right-handed again; every local
coordinate of the twin (child bodies, joints, sites, geom end points, centre of mass,
principal inertia frame) is the left one with that axis reversed. A body on the centre
plane (chassis, rack, rear axle) is its own image; its frame must be parallel to the chassis
frame, so its twins' coordinates are its children's with y reversed.

Joints keep their local axis (and default class), so a twin joint's coordinate moves
either with the mirror image of the left joint's motion or against it: :meth:`Mirror.sign`
says which (+1 or -1). A hinge turns the other way in the mirror (an angular velocity is a
pseudovector), so a hinge about the reversed axis keeps its sign and a hinge about another
axis flips; a slide along the reversed axis flips. Geoms keep their local orientation
(the vehicle's geoms are capsules given by end points, cylinders and boxes, symmetric
about it).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

SIDE_TOKENS = {"fl": "fr", "rl": "rr", "l": "r"}
"""Name part of a left element -> that of its twin (``wheel_fl`` -> ``wheel_fr``,
``lower_arm_fl_rx`` -> ``lower_arm_fr_rx``, ``rack_end_l`` -> ``rack_end_r``)."""
CENTRE_PLANE_AXIS = 1
"""The local axis (y) a frame parallel to the chassis frame has normal to the mirror."""


def twin_name(name: str) -> str:
    """The name of the right twin of left element ``name`` (exactly one side token)."""
    parts = name.split("_")
    sides = [i for i, part in enumerate(parts) if part in SIDE_TOKENS]
    if len(sides) != 1:
        raise ValueError(f"{name!r}: a left-side name needs one side token "
                         f"({', '.join(SIDE_TOKENS)})")
    parts[sides[0]] = SIDE_TOKENS[parts[sides[0]]]
    return "_".join(parts)


def _reversed(vector: np.ndarray, axis: int) -> np.ndarray:
    out = np.array(vector, dtype=float)
    out[axis] = -out[axis]
    return out


def _reflection(axis: int) -> np.ndarray:
    return np.diag(_reversed(np.ones(3), axis))


def _quat(matrix: np.ndarray) -> np.ndarray:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, matrix.reshape(-1))
    return quat


def _matrix(quat: np.ndarray) -> np.ndarray:
    matrix = np.zeros(9)
    mujoco.mju_quat2Mat(matrix, np.asarray(quat, dtype=float))
    return matrix.reshape(3, 3)


def _frame(body: mujoco.MjsBody) -> np.ndarray:
    """Columns: the body's x, y, z axes in its parent's frame (``xyaxes`` as written)."""
    if body.alt.type == mujoco.mjtOrientation.mjORIENTATION_XYAXES:
        x, y = np.asarray(body.alt.xyaxes[:3]), np.asarray(body.alt.xyaxes[3:])
        return np.column_stack([x, y, np.cross(x, y)])
    if body.alt.type != mujoco.mjtOrientation.mjORIENTATION_QUAT:
        raise ValueError(f"body {body.name}: mirror takes a frame given by quat or xyaxes")
    return _matrix(body.quat)


class Mirror:
    """Makes right twins in ``spec`` and remembers each twin body's reversed local axis."""

    def __init__(self, spec: mujoco.MjSpec) -> None:
        self.spec = spec
        self._axis: dict[str, int] = {}
        self._sign: dict[str, float] = {}

    def _reversed_axis(self, body: mujoco.MjsBody) -> int:
        """The reversed local axis of a twin body, or y of a body on the centre plane (one
        without a side in its name, with the chassis axes)."""
        if body.name in self._axis:
            return self._axis[body.name]
        if set(body.name.split("_")) & set(SIDE_TOKENS):
            raise ValueError(f"body {body.name}: a left body is mirrored as a whole "
                             "(Mirror.body), not element by element")
        if not np.array_equal(_frame(body), np.eye(3)):
            raise ValueError(f"body {body.name}: a body on the centre plane needs the chassis "
                             "axes to be mirrored across")
        return CENTRE_PLANE_AXIS

    def _default(self, element: mujoco.MjsSite | mujoco.MjsGeom | mujoco.MjsJoint
                 | mujoco.MjsEquality) -> mujoco.MjsDefault:
        return self.spec.find_default(element.classname.name)

    def site(self, left: mujoco.MjsSite) -> mujoco.MjsSite:
        """The twin of a site on a body of the centre plane (the chassis, the rear axle)."""
        body = left.parent
        return self._site(body, left, self._reversed_axis(body))

    def _site(self, body: mujoco.MjsBody, left: mujoco.MjsSite, axis: int) -> mujoco.MjsSite:
        return body.add_site(self._default(left), name=twin_name(left.name),
                             pos=_reversed(left.pos, axis), size=left.size, rgba=left.rgba)

    def body(self, left: mujoco.MjsBody) -> mujoco.MjsBody:
        """The twin of ``left`` and of its whole subtree, a child of ``left``'s parent (a
        body on the centre plane)."""
        parent = left.parent
        return self._body(parent, left, self._reversed_axis(parent))

    def _body(self, parent: mujoco.MjsBody, left: mujoco.MjsBody,
              parent_axis: int) -> mujoco.MjsBody:
        frame = _frame(left)
        axis = int(np.argmax(np.abs(frame[parent_axis])))
        image = _reflection(parent_axis) @ frame @ _reflection(axis)
        twin = parent.add_body(
            name=twin_name(left.name), childclass=left.childclass,
            pos=_reversed(left.pos, parent_axis), mass=left.mass,
            ipos=_reversed(left.ipos, axis), inertia=left.inertia,
            iquat=_quat(_reflection(axis) @ _matrix(left.iquat) @ _reflection(axis)),
            explicitinertial=left.explicitinertial,
        )
        if left.alt.type == mujoco.mjtOrientation.mjORIENTATION_XYAXES:
            twin.alt.type = mujoco.mjtOrientation.mjORIENTATION_XYAXES
            twin.alt.xyaxes = np.concatenate([image[:, 0], image[:, 1]])
        else:
            twin.quat = _quat(image)
        self._axis[twin.name] = axis
        for joint in left.joints:
            self._joint(twin, joint, axis)
        for geom in left.geoms:
            fromto = np.asarray(geom.fromto, dtype=float)
            if not math.isnan(fromto[0]):
                fromto = np.concatenate([_reversed(fromto[:3], axis),
                                         _reversed(fromto[3:], axis)])
            twin.add_geom(self._default(geom), type=geom.type, size=geom.size,
                          pos=_reversed(geom.pos, axis), fromto=fromto, rgba=geom.rgba)
        for site in left.sites:
            self._site(twin, site, axis)
        for child in left.bodies:
            self._body(twin, child, axis)
        return twin

    def _joint(self, twin: mujoco.MjsBody, left: mujoco.MjsJoint, axis: int) -> None:
        joint = twin.add_joint(self._default(left), name=twin_name(left.name), type=left.type,
                               axis=left.axis, pos=_reversed(left.pos, axis),
                               stiffness=left.stiffness, damping=left.damping)
        unit = np.asarray(left.axis, dtype=float)
        along = float(np.dot(unit, _reversed(unit, axis)) / np.dot(unit, unit))
        if left.type in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE):
            if abs(abs(along) - 1.0) > 1e-12:
                raise ValueError(f"joint {left.name}: a mirrored joint axis must be along "
                                 "the reversed local axis or normal to it")
            hinge = left.type == mujoco.mjtJoint.mjJNT_HINGE
            self._sign[joint.name] = -along if hinge else along

    def sign(self, twin_joint: str) -> float:
        """+1 if twin joint ``twin_joint``'s coordinate is its left joint's in the mirror
        image of that joint's motion, -1 if it is minus it."""
        return self._sign[twin_joint]

    def tendon(self, left: mujoco.MjsTendon) -> mujoco.MjsTendon:
        """The twin of a spatial tendon through sites (each replaced by its twin)."""
        twin = self.spec.add_tendon(left.default(), name=twin_name(left.name),
                                    stiffness=left.stiffness, springlength=left.springlength,
                                    damping=left.damping, width=left.width, rgba=left.rgba)
        for wrap in left.path:
            if wrap.type != mujoco.mjtWrap.mjWRAP_SITE:
                raise ValueError(f"tendon {left.name}: mirror takes spatial tendons through "
                                 "sites only")
            twin.wrap_site(twin_name(wrap.target.name))
        return twin

    def equality(self, left: mujoco.MjsEquality) -> mujoco.MjsEquality:
        """The twin of an equality between two elements (each replaced by its twin)."""
        return self.spec.add_equality(
            self._default(left), name=twin_name(left.name), type=left.type,
            objtype=left.objtype, name1=twin_name(left.name1),
            name2=twin_name(left.name2) if left.name2 else "", data=left.data,
            solref=left.solref, solimp=left.solimp,
        )
