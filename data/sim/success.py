"""Sub-task and task success, judged from physics state alone (positions, velocities, contacts).

Nothing here reads the expert's phase: a success label means the world is in that state.
"""

import numpy as np

from data.sim.mujoco_gl import mujoco
from data.sim.palette import RECEPTACLES
from data.sim.tasks import SceneObject, SubTask

LIFT_HEIGHT = 0.03  # m above the resting height for a grasp to count
REST_TOLERANCE = 0.012  # m of height error still called "resting on" the support
REST_SPEED = 0.05  # m/s; a falling or sliding object is not placed yet
INSIDE_MARGIN = 0.005  # m the centre must stay inside a receptacle's rim


class SuccessChecker:
    """Evaluates the sub-tasks of one episode against ``data``. ``geom_instance``: (ngeom,) int
    instance id per geom (0 = none); ``finger_geoms``: ids of the two pad geoms."""

    def __init__(self, model: mujoco.MjModel, objects: list[SceneObject], subtasks: list[SubTask],
                 body_ids: list[int], geom_instance: np.ndarray, finger_geoms: tuple[int, int]):
        self.model = model
        self.objects = objects
        self.subtasks = subtasks
        self.body_ids = body_ids
        self.geom_instance = geom_instance
        self.finger_geoms = finger_geoms
        # Free-joint velocity addresses of movable objects (receptacles are static).
        self.dof_adr = {}
        for obj, body in zip(objects, body_ids, strict=True):
            if model.body_jntnum[body]:
                self.dof_adr[obj.instance_id] = model.jnt_dofadr[model.body_jntadr[body]]

    def evaluate(self, data: mujoco.MjData) -> list[bool]:
        """Whether each sub-task's end condition holds now: (n_subtasks,) bools."""
        touching = self._finger_contacts(data)
        return [self._holds(data, st, touching) for st in self.subtasks]

    def _holds(self, data, subtask: SubTask, touching: dict[int, set[int]]) -> bool:
        target_id, related_id = subtask.objects
        target = self.objects[target_id - 1]
        pos = data.xpos[self.body_ids[target_id - 1]]
        if subtask.kind == "grasp":
            lifted = pos[2] - 0.5 * target.size[2] > LIFT_HEIGHT
            return bool(lifted and touching.get(target_id, set()) == set(self.finger_geoms))
        if target_id in touching or self._speed(data, target_id) > REST_SPEED:
            return False
        support = self.objects[related_id - 1]
        support_pos = data.xpos[self.body_ids[related_id - 1]]
        offset = pos[:2] - support_pos[:2]
        if support.kind == "receptacle":
            spec = RECEPTACLES[support.shape]
            limit = spec.inner_half - INSIDE_MARGIN
            inside = np.linalg.norm(offset) < limit if spec.round else np.all(np.abs(offset) < limit)
            rest_z = spec.surface + 0.5 * target.size[2]
            return bool(inside and abs(pos[2] - rest_z) < REST_TOLERANCE)
        # Stack: centre over the base's top face, resting on it, and the base still on the table.
        on_top = np.all(np.abs(offset) < 0.5 * np.array(support.size[:2]))
        rest_z = support_pos[2] + 0.5 * (support.size[2] + target.size[2])
        base_down = abs(support_pos[2] - 0.5 * support.size[2]) < REST_TOLERANCE / 2
        return bool(on_top and abs(pos[2] - rest_z) < REST_TOLERANCE and base_down)

    def _speed(self, data, instance_id: int) -> float:
        adr = self.dof_adr.get(instance_id)
        return 0.0 if adr is None else float(np.linalg.norm(data.qvel[adr:adr + 3]))

    def _finger_contacts(self, data) -> dict[int, set[int]]:
        """instance id -> set of finger pad geoms it touches."""
        touching: dict[int, set[int]] = {}
        if data.ncon == 0:
            return touching
        pairs = data.contact.geom[:data.ncon]
        for g1, g2 in pairs:
            for finger, other in ((g1, g2), (g2, g1)):
                if finger in self.finger_geoms and self.geom_instance[other]:
                    touching.setdefault(int(self.geom_instance[other]), set()).add(int(finger))
        return touching
