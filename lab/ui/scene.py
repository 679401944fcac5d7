"""What the 3D scene shows: the plant from its MJCF geoms, the Q/V surface, the policy map.

State-space pictures are drawn in normalized coordinates: the state box maps to a unit
square (state 0 along x, state 1 along y), values to a height of SURFACE_HEIGHT.
"""

import mujoco
import numpy as np
import trimesh

from lab.common.colors import action_colors, to_uint8, viridis

PLANT_ORIGIN = (-1.4, 0.0, 0.45)
SURFACE_ORIGIN = (0.0, 0.0, 0.0)
POLICY_ORIGIN = (1.4, 0.0, 0.0)
SURFACE_HEIGHT = 0.5
TRAIL = 400  # segments of the live trajectory drawn on the policy map (2 s of the pendulum)


def geom_mesh(model: mujoco.MjModel, g: int) -> trimesh.Trimesh | None:
    """A trimesh of MJCF geom g in its body's frame (MuJoCo's cylinders and capsules run along local z)."""
    kind, size = model.geom_type[g], model.geom_size[g]
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        mesh = trimesh.creation.box(extents=2 * size)
    elif kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        mesh = trimesh.creation.icosphere(subdivisions=2, radius=size[0])
    elif kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        mesh = trimesh.creation.cylinder(radius=size[0], height=2 * size[1], sections=32)
    elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        mesh = trimesh.creation.capsule(radius=size[0], height=2 * size[1], count=[16, 16])
    else:
        return None
    transform = np.eye(4)
    transform[:3, :3] = quat_to_matrix(model.geom_quat[g])
    transform[:3, 3] = model.geom_pos[g]
    mesh.apply_transform(transform)
    rgba = to_uint8(model.geom_rgba[g])
    mesh.visual = trimesh.visual.ColorVisuals(mesh, face_colors=np.tile(rgba, (len(mesh.faces), 1)))
    return mesh


def quat_to_matrix(wxyz) -> np.ndarray:
    out = np.zeros(9)
    mujoco.mju_quat2Mat(out, np.asarray(wxyz, float))
    return out.reshape(3, 3)


class PlantView:
    """The MuJoCo plant, one scene frame per body, poses copied from mjData each frame."""

    def __init__(self, scene, model: mujoco.MjModel, scale: float, root: str = "/plant", follow: str | None = None):
        self.model, self.scale = model, scale
        self.follow = model.body(follow).id if follow else None  # a body kept in view: the plant slides under it
        self.root = scene.add_frame(root, show_axes=False, position=PLANT_ORIGIN)
        self.frames = {}
        for b in range(model.nbody):
            name = model.body(b).name or ("world" if b == 0 else f"body{b}")
            frame = scene.add_frame(f"{root}/{name}", show_axes=False)
            meshes = [m for g in range(model.ngeom) if model.geom_bodyid[g] == b and (m := geom_mesh(model, g))]
            for i, mesh in enumerate(meshes):
                scene.add_mesh_trimesh(f"{root}/{name}/geom{i}", mesh.apply_scale(scale))
            self.frames[b] = frame

    def update(self, data: mujoco.MjData) -> None:
        """Copy the bodies' poses; with `follow`, shift the whole plant (its track too) so that the followed body
        stays at the plant's place, as a camera following it would show."""
        offset = np.zeros(3)
        if self.follow is not None:
            offset[0] = -data.xpos[self.follow][0] * self.scale
        for b, frame in self.frames.items():
            if frame._impl.removed:  # the tab closed, or its scene was rebuilt: drawing into it is a no-op
                return
            frame.position = data.xpos[b] * self.scale + offset
            frame.wxyz = data.xquat[b]


def clip_segments(seg: np.ndarray, lo: float = -0.5, hi: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """Segments (S, 2, 2) cut to the square [lo, hi]² (Liang–Barsky, all at once): (the cut segments, which of
    them keep a part inside). A trail drawn on a map stays on it, whatever states it passes through."""
    p0, d = seg[:, 0], seg[:, 1] - seg[:, 0]
    t0, t1 = np.zeros(len(seg)), np.ones(len(seg))
    keep = np.ones(len(seg), bool)
    for axis in (0, 1):
        for p, q in ((-d[:, axis], p0[:, axis] - lo), (d[:, axis], hi - p0[:, axis])):
            parallel = p == 0
            keep &= ~(parallel & (q < 0))
            with np.errstate(divide="ignore", invalid="ignore"):
                t = np.where(parallel, 0.0, q / np.where(parallel, 1.0, p))
            t0 = np.where(~parallel & (p < 0), np.maximum(t0, t), t0)
            t1 = np.where(~parallel & (p > 0), np.minimum(t1, t), t1)
    keep &= t0 <= t1
    cut = np.stack([p0 + t0[:, None] * d, p0 + t1[:, None] * d], axis=1)
    return np.where(keep[:, None, None], cut, seg), keep


def normalize(x: np.ndarray, low, high) -> np.ndarray:
    """State coordinates → the unit square centered at 0."""
    return (np.asarray(x)[..., :2] - low[:2]) / (high[:2] - low[:2]) - 0.5


def surface_mesh(values: np.ndarray, lo: float, hi: float, colors: np.ndarray | None = None,
                 colors_range: tuple[float, float] | None = None) -> trimesh.Trimesh:
    """A height field over the unit square from values on an (n0, n1) grid, colored by viridis (of the values, or
    of `colors` on the same grid over `colors_range`)."""
    n0, n1 = values.shape
    u, v = np.meshgrid(np.linspace(-0.5, 0.5, n0), np.linspace(-0.5, 0.5, n1), indexing="ij")
    t = (values - lo) / (hi - lo if hi > lo else 1.0)
    vertices = np.stack([u.ravel(), v.ravel(), SURFACE_HEIGHT * t.ravel()], axis=1)
    i = np.arange(n0 - 1)[:, None] * n1 + np.arange(n1 - 1)[None, :]
    a, b, c, d = i, i + n1, i + n1 + 1, i + 1
    faces = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    shade = viridis(values.ravel(), lo, hi) if colors is None else viridis(colors.ravel(), *(colors_range or
                                                                                          (None, None)))
    rgba = np.concatenate([to_uint8(shade), np.full((n0 * n1, 1), 255, np.uint8)], axis=1)
    faces = np.concatenate([faces, faces[:, ::-1]])  # both sides visible
    return trimesh.Trimesh(vertices, faces, vertex_colors=rgba, process=False)


def policy_image(action_index: np.ndarray, actions: np.ndarray, cell_px: int = 8,
                 marked: np.ndarray | None = None) -> np.ndarray:
    """Greedy action per grid point as an RGB image: state 0 to the right, state 1 up, crisp cells; `marked` cells
    (a boolean grid, e.g. where the policy differs from the exact one) are drawn dark."""
    rgb = action_colors(actions)[action_index]
    if marked is not None:
        rgb = np.where(marked[..., None], rgb * 0.25, rgb)
    img = to_uint8(rgb.transpose(1, 0, 2)[::-1])
    return np.repeat(np.repeat(img, cell_px, axis=0), cell_px, axis=1)


# -- layout: captions and the camera -------------------------------------------------------------
CAPTION_HEIGHT = 0.07  # captions are sized in scene units: they keep their spacing at any zoom
CHAR_WIDTH = 0.6  # a caption's width per character, in caption heights (for the layout check)
DEFAULT_FOV, DEFAULT_ASPECT = 0.873, 1.4  # until the browser reports its camera
FRAMING_FOV = 0.45  # rad: the page's camera (viser's 0.873 puts a row of objects in perspective, the near ones large)
FILL = 0.96  # the framed box's farthest corner, as a fraction of the way from the canvas centre to its edge
ELEVATION = 0.62  # rad: the camera looks down on the row of objects from the front


def caption(scene, name: str, text: str, position, anchor: str = "top-center", height: float = CAPTION_HEIGHT):
    """A caption in the scene: centred under (or over) what it names, sized in scene units."""
    return scene.add_label(name, text, position=tuple(float(v) for v in position), font_size_mode="scene",
                           font_scene_height=height, anchor=anchor)


def caption_screen_box(text: str, position, anchor: str, height: float, camera_position, look_at, fov: float,
                       aspect: float) -> np.ndarray:
    """Where a caption lands on the canvas, (x0, y0, x1, y1) in normalized device coordinates (−1…1, y up).

    A caption sized in scene units is drawn facing the camera, `height` tall at its anchor's depth; its width is
    estimated at CHAR_WIDTH heights per character."""
    (cx, cy), depth = project(position, camera_position, look_at, fov, aspect)[0], _depth(position, camera_position, look_at)
    h = height / (depth * np.tan(fov / 2))  # NDC units are half the canvas height
    w = CHAR_WIDTH * height * len(text) / (depth * np.tan(fov / 2) * aspect)
    vertical, horizontal = anchor.split("-")
    x0 = {"left": cx, "center": cx - w / 2, "right": cx - w}[horizontal]
    y1 = {"top": cy, "center": cy + h / 2, "bottom": cy + h}[vertical]
    return np.array([x0, y1 - h, x0 + w, y1])


def _depth(point, position, look_at) -> float:
    f = np.asarray(look_at, float) - np.asarray(position, float)
    return float((np.asarray(point, float) - np.asarray(position, float)) @ (f / np.linalg.norm(f)))


def map_axis_captions(names, units, low, high, origin) -> list[tuple[str, str, tuple, str]]:
    """(name, text, position, anchor) of a unit-square map's axis captions: the horizontal state under its front
    edge, the vertical one over its back edge, each with its range and unit."""
    def span(i):
        unit = f" {units[i]}" if units[i] and units[i] != "–" else ""
        return f"{_num(low[i])} … {_num(high[i])}{unit}"
    x = origin[0]
    return [("x", f"{names[0]}: {span(0)} →", (x, -0.53, 0.0), "top-center"),
            ("y", f"↑ {names[1]}: {span(1)}", (x, 0.53, 0.0), "bottom-center")]


def _num(v: float) -> str:
    text = f"{v:.3g}"
    return text.replace("-", "\u2212", 1) if text.startswith("-") else text


def framing(box_low, box_high, fov: float, aspect: float, elevation: float = ELEVATION) -> tuple[tuple, tuple]:
    """Camera (position, look_at) that shows the box whole in a canvas of this vertical fov and aspect, from the
    front (−y) and above, as near as it can: the box's farthest corner from the canvas centre lands at FILL of the
    way to the canvas edge (bisection over the distance; the corners' extent falls as the camera backs away)."""
    lo, hi = np.asarray(box_low, float), np.asarray(box_high, float)
    center = (lo + hi) / 2
    corners = np.array(np.meshgrid(*zip(lo, hi), indexing="ij")).reshape(3, -1).T
    forward = np.array([0.0, np.cos(elevation), -np.sin(elevation)])
    reach = float(np.linalg.norm(hi - lo)) / 2
    near, far = reach * 1.01, reach * 1.01 + 1.0
    while np.abs(project(corners, center - far * forward, center, fov, aspect)).max() > FILL:
        far *= 2
    for _ in range(50):  # the camera outside the box's sphere: every corner in front of it
        mid = (near + far) / 2
        if np.abs(project(corners, center - mid * forward, center, fov, aspect)).max() > FILL:
            near = mid
        else:
            far = mid
    return tuple(center - far * forward), tuple(center)


def project(points, position, look_at, fov: float, aspect: float) -> np.ndarray:
    """Scene points → normalized device coordinates (−1…1 across the canvas) of a pinhole camera with +z up."""
    p = np.atleast_2d(np.asarray(points, float))
    eye, target = np.asarray(position, float), np.asarray(look_at, float)
    f = (target - eye) / np.linalg.norm(target - eye)
    r = np.cross(f, [0.0, 0.0, 1.0])
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    d = p - eye
    depth = d @ f
    tan_v = np.tan(fov / 2)
    return np.column_stack([(d @ r) / (depth * tan_v * aspect), (d @ u) / (depth * tan_v)])
