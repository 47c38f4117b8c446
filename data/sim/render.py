"""Off-screen rendering of RGB and instance masks, one OpenGL context per environment.

Why not ``mujoco.Renderer``: each reset compiles a new model, and a ``Renderer`` is bound to one
model, so it would have to be closed and re-created every reset. Closing (or garbage-collecting)
a renderer while another is alive corrupted the other's segmentation output in our tests. This
class keeps a single GL context for the environment's whole life and re-creates only the
model-bound ``MjrContext`` (textures, meshes) under it when the model changes, the same
free-under-current-context sequence ``mujoco.Renderer.close`` uses.
"""

import atexit
import weakref

import numpy as np

from data.sim.mujoco_gl import mujoco

_SEGMENT_FLAGS = (mujoco.mjtRndFlag.mjRND_SEGMENT, mujoco.mjtRndFlag.mjRND_IDCOLOR)


class SceneRenderer:
    """Renders named cameras of the bound model at (height, width)."""

    def __init__(self, height: int, width: int, max_geom: int = 2000, shadows: bool = True):
        self.height = height
        self.width = width
        self.max_geom = max_geom
        # Shadows and reflections are extra render passes: on gym-aloha's 30k-triangle arms under OSMesa they were
        # 60 % of a frame (165 against 65 ms at 96x128, measured beside two training processes).
        self.shadows = shadows
        self._gl = mujoco.GLContext(width, height)
        self._gl.make_current()
        self._model = None
        self._context = None
        self._scene = None
        self._option = mujoco.MjvOption()
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._rect = mujoco.MjrRect(0, 0, width, height)
        _LIVE.add(self)

    def bind(self, model: mujoco.MjModel) -> None:
        """Switches to ``model`` (call after every model rebuild)."""
        self._gl.make_current()
        if self._context is not None:
            self._context.free()
        self._model = model
        self._scene = mujoco.MjvScene(model, maxgeom=self.max_geom)
        if not self.shadows:
            self._scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
            self._scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        self._context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_50)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._context)

    def render(self, data: mujoco.MjData, camera: str, geom_instance: np.ndarray | None = None):
        """RGB (H, W, 3) uint8, and if ``geom_instance`` ((ngeom,) uint8, instance id per geom) is
        given, also the instance mask (H, W) uint8 (0 = background or a geom with id 0)."""
        if self._context is None:
            raise RuntimeError("SceneRenderer.render called before bind() or after close()")
        camera_id = mujoco.mj_name2id(self._model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if camera_id < 0:
            raise ValueError(f"camera={camera!r} is not in the model")
        self._camera.fixedcamid = camera_id
        self._gl.make_current()
        mujoco.mjv_updateScene(self._model, data, self._option, None, self._camera,
                               mujoco.mjtCatBit.mjCAT_ALL, self._scene)
        rgb = self._draw()
        if geom_instance is None:
            return rgb, None
        for flag in _SEGMENT_FLAGS:
            self._scene.flags[flag] = 1
        try:
            ids = self._draw().astype(np.int32)
        finally:
            for flag in _SEGMENT_FLAGS:
                self._scene.flags[flag] = 0
        # Segmentation colour encodes (index in the scene's geom list) + 1; 0 is background.
        seg = ids[..., 0] + (ids[..., 1] << 8) + (ids[..., 2] << 16)
        lookup = np.zeros(self._scene.ngeom + 1, np.uint8)
        for i in range(self._scene.ngeom):
            geom = self._scene.geoms[i]
            if geom.objtype == mujoco.mjtObj.mjOBJ_GEOM and geom.segid >= 0:
                lookup[geom.segid + 1] = geom_instance[geom.objid]
        return rgb, lookup[np.minimum(seg, self._scene.ngeom)]

    def _draw(self) -> np.ndarray:
        mujoco.mjr_render(self._rect, self._scene, self._context)
        out = np.empty((self.height, self.width, 3), np.uint8)
        mujoco.mjr_readPixels(out, None, self._rect, self._context)
        return np.flipud(out)  # OpenGL rows start at the bottom

    def close(self) -> None:
        """Frees the GL resources; safe to call twice."""
        if self._gl is None:
            return
        if self._context is not None:
            self._gl.make_current()
            self._context.free()
            self._context = None
        self._gl.free()
        self._gl = None

    def __del__(self):
        # Explicit close() is the contract; this only avoids leaking a context on error paths.
        try:
            self.close()
        except Exception:
            pass


# Renderers still open at exit are closed while PyOpenGL can still run; left to interpreter
# teardown, OSMesa's own __del__ prints a ctypes traceback.
_LIVE: "weakref.WeakSet[SceneRenderer]" = weakref.WeakSet()


@atexit.register
def _close_live_renderers() -> None:
    for renderer in list(_LIVE):
        renderer.close()
