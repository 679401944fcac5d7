"""The plant scene, a part of the views that show a MuJoCo plant: the plant animated under the run's policy
from a start the learner sets, and its trail on a 2-D map beside it."""

import time
from collections import deque

import numpy as np

from lab.sim import MujocoPlant
from lab.ui import scene as sc

TRAIL_PERIOD_S = 0.2  # the trail is re-sent at most 5 times a second; the plant moves at the frame rate
SPEEDS = ["0.25×", "0.5×", "1×", "2×", "5×", "20×"]


class SampleClock:
    """How many samples of a replay or a simulation are due after dt of wall time at a speed. The wall time not
    yet played is carried over: a plant whose sample is longer than a frame (the acrobot's 0.2 s against the page's
    0.05-s frames) moves in real time, not one sample a frame (4× too fast) nor none at all (round(0.25) = 0)."""

    def __init__(self, most: int = 100):
        self.most, self.owed = most, 0.0

    def due(self, dt: float, sample_s: float, speed: float = 1.0) -> int:
        self.owed += dt * speed
        steps = int(self.owed / sample_s + 1e-9)
        self.owed -= steps * sample_s
        if steps > self.most:  # a stalled frame: skip ahead by at most `most` samples, owe nothing
            steps, self.owed = self.most, 0.0
        return steps


class PlantScene:
    """The view's plant in MuJoCo (none for a plant without an MJCF) and its animation controls.

    Made inside the view's "View" folder: it adds "animate plant", "animation speed", a start slider per
    state (each spanning the state box's width around the equilibrium) and "restart animation". Its scene
    nodes belong to the view (they go when the view goes). The trail shows the states `map_axes` on the map
    at `trail_origin`, over [low, high].
    """

    def __init__(self, view, system, start, trail_origin, loop: bool = True, caption_y: float = -0.72):
        self.view, self.system, self.trail_origin, self.loop = view, system, trail_origin, loop
        self.start = np.array(start, float)
        self.map_axes = list(system.roa_axes)
        self.low, self.high = system.x_low[self.map_axes], system.x_high[self.map_axes]
        self.animate, self.speed = view.session.animate_default, 1.0
        self.t_anim = self.trail_at = 0.0
        self.clock = SampleClock()
        self.trajectory: deque[np.ndarray] = deque(maxlen=sc.TRAIL + 1)  # the trail drawn, nothing more
        gui, post, guard = view.client.gui, view.session.post, view.session.guard
        self.animate_box = gui.add_checkbox("animate plant", self.animate, hint="run the MuJoCo plant under the policy")
        self.speed_box = gui.add_dropdown("animation speed", options=SPEEDS, initial_value="1×")
        center, half, units = system.upright, (system.x_high - system.x_low) / 2, system.state_units
        self.start_sliders = [
            gui.add_slider(f"start {name}", min=float(center[i] - half[i]), max=float(center[i] + half[i]),
                           step=0.001 if units[i] == "rad" else 0.01 if half[i] < 10 else 0.1,
                           initial_value=float(self.start[i]), hint="initial state of the animation")
            for i, name in enumerate(system.state_names)]
        self.restart_button = gui.add_button("restart animation")
        guard.on_update(self.animate_box, lambda e: post(lambda: setattr(self, "animate", bool(e.target.value))))
        guard.on_update(self.speed_box, lambda e: post(lambda: setattr(self, "speed", float(e.target.value[:-1]))))
        self.post = post
        for i, slider in enumerate(self.start_sliders):
            guard.on_update(slider, lambda e, i=i: self._start_changed(i, e))
        guard.on_update(self.restart_button, lambda _: post(self.restart))
        self.sim = None if system.mujoco is None else MujocoPlant(system)
        if self.sim is not None:
            self.plant = sc.PlantView(view.client.scene, self.sim.model, scale=system.scene_scale,
                                      follow=system.scene_follow)
            view.put(self.plant.root)
        view.caption("/captions/plant", f"MuJoCo {system.name.replace('_', ' ')}", (sc.PLANT_ORIGIN[0], caption_y, 0))
        self.restart()

    # -- the animation ------------------------------------------------------------------
    def _start_changed(self, i: int, event) -> None:  # viser thread: the value the guard accepted, read now
        value = float(event.target.value)
        self.post(lambda: self.restart_with(i, value))

    def restart_with(self, i: int, value: float) -> None:
        """Start component i changed (a value its slider's guard accepted): the animation starts again from it.
        The other components are this view's own, not read back from sliders a crafted message may be changing."""
        start = self.start.copy()
        start[i] = value
        self.start = start
        self.restart()

    def restart(self) -> None:
        self.trajectory = deque([self.start.copy()], maxlen=sc.TRAIL + 1)
        self.t_anim = 0.0
        if self.sim is not None:
            self.sim.set_state(self.start)
            self.plant.update(self.sim.data)

    def advance(self, policy, dt: float, duration_s: float) -> None:
        """Step MuJoCo under the policy for dt of wall time at the chosen speed (at most 100 samples a frame);
        start again after the rollout's duration and a second (when the view loops)."""
        if self.sim is None:
            return
        steps = self.clock.due(dt, self.system.dt, self.speed)
        for _ in range(steps):
            x = self.sim.state()
            self.sim.step(policy(x[None])[0])
            self.trajectory.append(self.sim.state())
        self.t_anim += steps * self.system.dt
        if self.loop and self.t_anim > duration_s + 1.0:
            self.restart()
        self.plant.update(self.sim.data)
        if time.monotonic() - self.trail_at >= TRAIL_PERIOD_S:
            self.draw_trail()
            self.trail_at = time.monotonic()

    def samples_due(self, dt: float, sample_s: float) -> int:
        """How many recorded samples of sample_s a replay plays in this frame, at the animation speed."""
        return self.clock.due(dt, sample_s, self.speed)

    def show(self, states: np.ndarray, new: bool = False) -> None:
        """Put the plant at the last of `states` and add them to the trail (a replay of recorded states)."""
        if self.sim is None:
            return
        if new:
            self.trajectory = deque(maxlen=sc.TRAIL + 1)
        self.sim.set_state(states[-1])
        self.plant.update(self.sim.data)
        self.trajectory.extend(states)
        self.draw_trail()

    # -- the trail on the map ---------------------------------------------------------------
    def set_map(self, axes, low, high) -> None:
        """The map the trail is drawn on: its two states and their ranges (a change of states restarts the trail)."""
        if list(axes) != self.map_axes and self.trajectory:
            self.trajectory = deque([self.trajectory[-1]], maxlen=sc.TRAIL + 1)
        self.map_axes, self.low, self.high = list(axes), np.asarray(low, float), np.asarray(high, float)

    def draw_trail(self) -> None:
        """The last TRAIL states on the map: a fixed number of segments, updated in place."""
        states = np.array(self.trajectory)[:, self.map_axes]
        units = self.system.state_units
        center = (self.low + self.high) / 2
        for j, axis in enumerate(self.map_axes):  # an angle is drawn at its turn nearest to the map's centre
            if units[axis] == "rad":
                states[:, j] = center[j] + (states[:, j] - center[j] + np.pi) % (2 * np.pi) - np.pi
        traj = sc.normalize(states, self.low, self.high)
        if len(traj) < 2:
            return
        seg = np.stack([traj[:-1], traj[1:]], axis=1)
        seg[np.abs(np.diff(traj[:, 0])) > 0.5] = seg[-1]  # angle wrap: do not draw across the map
        seg = np.concatenate([np.repeat(seg[:1], sc.TRAIL - len(seg), axis=0), seg])  # pad to TRAIL
        seg, on_map = sc.clip_segments(seg)  # the part of each segment over the map; the rest under it, unseen
        height = np.where(on_map, 0.006, -0.05)[:, None, None] * np.ones(seg.shape[:2] + (1,))
        pts = np.concatenate([np.where(on_map[:, None, None], seg, 0.0), height], axis=2).astype(np.float32)
        nodes = self.view.nodes
        if "/policy/trajectory" in nodes:
            nodes["/policy/trajectory"].points = pts
        else:
            self.view.put(self.view.client.scene.add_line_segments(
                "/policy/trajectory", pts, colors=(255, 200, 0), thickness=3, thickness_units="screen",
                position=self.trail_origin))


class PlantPose:
    """The view's plant in MuJoCo, put at given states (a replay of states computed elsewhere), no controls."""

    def __init__(self, view, system, caption: str, caption_y: float = -0.72):
        self.sim = MujocoPlant(system)
        self.plant = sc.PlantView(view.client.scene, self.sim.model, scale=system.scene_scale,
                                  follow=system.scene_follow)
        view.put(self.plant.root)
        view.caption("/captions/plant", caption, (sc.PLANT_ORIGIN[0], caption_y, 0))

    def show(self, x) -> None:
        self.sim.set_state(x)
        self.plant.update(self.sim.data)
