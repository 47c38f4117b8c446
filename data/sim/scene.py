"""MJCF of one episode: table, floating gripper, cameras, task objects, distractors and decoys.

Body order is fixed (gripper, then objects in instance order, then the visual-only decoys last) so
that the physical part of the model is identical whatever the visual shift adds.
"""

import numpy as np

from data.sim.palette import BOWL_WALL, RECEPTACLES, TRAIN_COLOURS
from data.sim.shifts import Appearance
from data.sim.tasks import SceneObject

TIMESTEP = 0.002  # s; 2 ms keeps the 7 N grasp stable with elliptic cones
# Gripper frame origin = the grasp point midway between the finger pads (the end-effector position).
FINGER_OPEN = 0.035  # m, travel of each finger: open jaws are 7 cm apart
PAD_HALF = (0.012, 0.005, 0.022)  # half-extent of a finger pad (m)
PALM_Z = 0.043  # palm centre above the grasp point (m)
# Lowest end-effector height: the pads then clear the table by 2 mm.
EE_Z_MIN = PAD_HALF[2] + 0.002
FINGER_KP = 300.0  # N/m: ~6-7 N squeeze on a 4.5 cm object, 10x its weight with friction 1.5
TABLE_HALF = (0.40, 0.32)
TOP_CAMERA_POS = (0.0, -0.30, 0.50)
TOP_CAMERA_TARGET = (0.0, 0.015, 0.0)
# Wrist camera in the gripper frame: behind the jaws and just below the palm (so the palm stays
# out of view), looking down between the fingers at a point under the grasp point.
WRIST_CAMERA_POS = (-0.075, 0.0, 0.04)
WRIST_CAMERA_TARGET = (0.0, 0.0, -0.025)
GRIPPER_RGBA = "0.25 0.25 0.28 1"


def body_name(obj: SceneObject) -> str:
    return f"object_{obj.instance_id}"


def build_scene_xml(objects: list[SceneObject], look: Appearance, home: np.ndarray,
                    height: int, width: int) -> str:
    """MJCF string. ``home``: (3,) initial end-effector position (m); ``height``/``width``: the
    largest image the offscreen buffer must hold."""
    top_pos, top_axes = _camera_pose(TOP_CAMERA_POS, TOP_CAMERA_TARGET, up=(0, 1, 0),
                                     offset=look.camera_offsets.get("top"))
    wrist_pos, wrist_axes = _camera_pose(WRIST_CAMERA_POS, WRIST_CAMERA_TARGET, up=(1, 0, 0),
                                         offset=look.camera_offsets.get("wrist"))
    texture, material = _table_material(look)
    bodies = "\n".join(_object_body(obj) for obj in objects)
    decoys = "\n".join(_decoy_body(i, d) for i, d in enumerate(look.decoys))
    hx, hy, hz = home
    return f"""
<mujoco model="tabletop">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{TIMESTEP}" integrator="implicitfast" cone="elliptic" impratio="10"/>
  <!-- Fixed statistics: render clipping planes and solver scaling must not depend on the decoys. -->
  <statistic center="0 0 0.1" extent="0.8"/>
  <visual>
    <global offwidth="{width}" offheight="{height}"/>
    <!-- Shadows and multisampling cost ~200x per frame under OSMesa. -->
    <quality shadowsize="0" offsamples="0"/>
    <headlight ambient="{_rgb((look.ambient,) * 3)}" diffuse="0.15 0.15 0.15" specular="0 0 0"/>
    <map znear="0.01" zfar="10"/>
  </visual>
  <asset>
    {texture}
    {material}
  </asset>
  <default>
    <geom friction="1.0 0.01 0.001" solref="0.005 1"/>
    <default class="pad">
      <geom friction="1.5 0.02 0.002" condim="4" rgba="{GRIPPER_RGBA}"/>
    </default>
  </default>
  <worldbody>
    <light name="key" directional="true" pos="0 0 1.5" dir="{_rgb(look.light_dir)}"
           diffuse="{_rgb(look.light_rgb)}" specular="0.1 0.1 0.1" castshadow="false"/>
    <geom name="table" type="box" size="{TABLE_HALF[0]} {TABLE_HALF[1]} 0.02" pos="0 0 -0.02"
          material="table"/>
    <camera name="top" pos="{_rgb(top_pos)}" xyaxes="{_rgb(top_axes)}" fovy="45"/>
    <body name="ee_target" mocap="true" pos="{hx} {hy} {hz}"/>
    <body name="gripper" pos="{hx} {hy} {hz}" gravcomp="1">
      <freejoint name="gripper"/>
      <inertial pos="0 0 0.06" mass="0.4" diaginertia="0.002 0.002 0.002"/>
      <geom name="palm" type="box" size="0.015 0.055 0.008" pos="0 0 {PALM_Z}" rgba="{GRIPPER_RGBA}"/>
      <geom name="wrist" type="cylinder" size="0.015 0.025" pos="0 0 {PALM_Z + 0.033}"
            rgba="{GRIPPER_RGBA}"/>
      <camera name="wrist" pos="{_rgb(wrist_pos)}" xyaxes="{_rgb(wrist_axes)}" fovy="70"/>
      <body name="finger_left" gravcomp="1">
        <joint name="finger_left" type="slide" axis="0 1 0" range="0 {FINGER_OPEN}" damping="3"/>
        <geom name="pad_left" class="pad" type="box" size="{_rgb(PAD_HALF)}" pos="0 {PAD_HALF[1]} 0"
              mass="0.03"/>
      </body>
      <body name="finger_right" gravcomp="1">
        <joint name="finger_right" type="slide" axis="0 -1 0" range="0 {FINGER_OPEN}" damping="3"/>
        <geom name="pad_right" class="pad" type="box" size="{_rgb(PAD_HALF)}" pos="0 {-PAD_HALF[1]} 0"
              mass="0.03"/>
      </body>
    </body>
{bodies}
{decoys}
  </worldbody>
  <contact>
    <exclude body1="finger_left" body2="finger_right"/>
  </contact>
  <equality>
    <weld body1="ee_target" body2="gripper" solref="0.01 1"/>
  </equality>
  <actuator>
    <position name="finger_left" joint="finger_left" kp="{FINGER_KP}" ctrlrange="0 {FINGER_OPEN}"
              forcerange="-20 20"/>
    <position name="finger_right" joint="finger_right" kp="{FINGER_KP}" ctrlrange="0 {FINGER_OPEN}"
              forcerange="-20 20"/>
  </actuator>
</mujoco>
"""


def _object_body(obj: SceneObject) -> str:
    rgba = _rgb(TRAIN_COLOURS[obj.colour]) + " 1"
    x, y, z = obj.position
    name = body_name(obj)
    if obj.kind == "receptacle":
        geoms = _receptacle_geoms(obj, rgba)
        return f'    <body name="{name}" pos="{x} {y} {z}">\n{geoms}\n    </body>'
    geom = _shape_geom(obj.shape, obj.size, rgba, f'name="{name}" density="500"')
    return f'    <body name="{name}" pos="{x} {y} {z}">\n      <freejoint/>\n      {geom}\n    </body>'


def _decoy_body(index: int, decoy) -> str:
    # Visual only: no joint (static), no collision, so it cannot push, support or block anything.
    x, y, z = decoy.position
    rgba = _rgb(decoy.rgb) + " 1"
    geom = _shape_geom(decoy.shape, decoy.size, rgba, 'contype="0" conaffinity="0"')
    return f'    <body name="decoy_{index}" pos="{x} {y} {z}">\n      {geom}\n    </body>'


def _shape_geom(shape: str, size, rgba: str, extra: str) -> str:
    sx, sy, sz = (0.5 * s for s in size)
    if shape == "cube":
        return f'<geom type="box" size="{sx} {sy} {sz}" rgba="{rgba}" {extra}/>'
    if shape == "cylinder":
        return f'<geom type="cylinder" size="{sx} {sz}" rgba="{rgba}" {extra}/>'
    if shape == "sphere":
        return f'<geom type="sphere" size="{sx}" rgba="{rgba}" {extra}/>'
    raise ValueError(f"shape={shape!r} is unknown; allowed values: cube, cylinder, sphere")


def _receptacle_geoms(obj: SceneObject, rgba: str) -> str:
    spec = RECEPTACLES[obj.shape]
    half_x, _, height = (0.5 * obj.size[0], 0.5 * obj.size[1], obj.size[2])
    if obj.shape == "pad":
        return (f'      <geom type="box" size="{half_x} {half_x} {height / 2}" pos="0 0 {height / 2}" '
                f'rgba="{rgba}"/>')
    if obj.shape == "plate":
        return (f'      <geom type="cylinder" size="{half_x} {height / 2}" pos="0 0 {height / 2}" '
                f'rgba="{rgba}"/>')
    # Bowl: a floor disc plus a ring of wall boxes (MuJoCo has no concave primitive).
    floor = spec.surface
    lines = [f'      <geom type="cylinder" size="{half_x} {floor / 2}" pos="0 0 {floor / 2}" rgba="{rgba}"/>']
    n_walls = 14
    radius = half_x - BOWL_WALL / 2
    tangential = np.pi * radius / n_walls * 1.05  # half-length, slightly overlapping neighbours
    for k in range(n_walls):
        angle = 2 * np.pi * k / n_walls
        lines.append(f'      <geom type="box" size="{BOWL_WALL / 2} {tangential:.5f} {height / 2}" '
                     f'pos="{radius * np.cos(angle):.5f} {radius * np.sin(angle):.5f} {height / 2}" '
                     f'euler="0 0 {angle:.5f}" rgba="{rgba}"/>')
    return "\n".join(lines)


def _table_material(look: Appearance) -> tuple[str, str]:
    rgb = _rgb(look.table_rgb)
    if look.table_texture is None:
        return "", f'<material name="table" rgba="{rgb} 1" specular="0.1"/>'
    builtin, second, repeat = look.table_texture
    texture = (f'<texture name="table" type="2d" builtin="{builtin}" rgb1="{rgb}" '
               f'rgb2="{_rgb(second)}" width="128" height="128"/>')
    return texture, f'<material name="table" texture="table" texrepeat="{repeat} {repeat}" specular="0.1"/>'


def _camera_pose(pos, target, up, offset=None) -> tuple[np.ndarray, np.ndarray]:
    """Position and MJCF ``xyaxes`` (6,) of a camera at ``pos`` looking at ``target``, image-up
    roughly along ``up``; ``offset`` = (dpos, rotation vector) applied on top."""
    pos = np.asarray(pos, float)
    forward = np.asarray(target, float) - pos
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, np.asarray(up, float))
    right /= np.linalg.norm(right)
    image_up = np.cross(right, forward)
    if offset is not None:
        dpos, rotvec = (np.asarray(v, float) for v in offset)
        rot = _rotation(rotvec)
        pos = pos + dpos
        right, image_up = rot @ right, rot @ image_up
    return pos, np.concatenate([right, image_up])


def _rotation(rotvec: np.ndarray) -> np.ndarray:
    """Rodrigues: (3,) rotation vector -> (3, 3) matrix."""
    angle = np.linalg.norm(rotvec)
    if angle < 1e-12:
        return np.eye(3)
    k = rotvec / angle
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * kx + (1 - np.cos(angle)) * kx @ kx


def _rgb(values) -> str:
    return " ".join(f"{float(v):.5g}" for v in values)
