"""Rerun recordings of runs: the ONLY module that imports rerun.

One `.rrd` per run. Properties `config` and `versions` hold the resolved config and
package versions; scalars per iterate go to the `iteration` timeline (buffered, sent
with `send_columns`); V and the greedy policy as images every few iterates; the
final rollout on the `sim_time` timeline. `close()` flushes and finalizes the file;
use the recorder as a context manager so that this also happens on exceptions and Ctrl-C.

A server makes thousands of recordings a day, so a recording gives back what it took.
rerun-sdk 0.41 keeps two native threads alive for every stream created with its default
`send_properties=True` and for every blueprint stream that `save(default_blueprint=...)`
makes; neither is released by `disconnect()` or by dropping the stream. The recorder
therefore opens its streams without the automatic properties (it sends the name, the start
time and its own properties itself), draws each kind of blueprint from one long-lived
blueprint stream (`blueprint_kind`: a handful for the process), and sweeps the dropped stream with the SDK's orphan cleanup.
The file is written as `run.rrd.part` and renamed to `run.rrd` once finalized, so a
`run.rrd` is always complete; a write failure (a full disk) raises `RecordingError`.
"""

import json
import shutil
import sys
import threading
import time
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
import rerun_bindings
from rerun.recording_stream import RecordingStream

from lab.common.colors import action_colors, image_of, to_uint8, viridis

FLUSH_EVERY_S = 0.25
FULL_DISK_CLOSE_S = 3.0  # the SDK's time to finish a recording on a disk the run found full
CLOSE_TIMEOUT_S = 120.0  # the SDK's flush waits forever by default; a stuck file writer must not hang the run
LOG_DIAGNOSTICS = ("error", "gain_error", "error_pi")  # errors that fall over decades: also recorded as log₁₀
APPLICATION_ID = "bellman-lab"
SWATCH_PX = 8  # a swatch cell's side in the policy-colours image (the view scales it up)
# the rollout charts' colours, a state or input each (Tableau's ten: told apart, and none of them the viewer's grey)
SIGNAL_COLORS = [(31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189), (140, 86, 75),
                 (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207)]


class RecordingError(OSError):
    """The recording could not be written (e.g. the disk is full); the partial file has been removed."""


_blueprint_streams: dict[tuple[str, str, str], RecordingStream] = {}
_blueprint_lock = threading.Lock()


def blueprint_kind(layout: str, plant: str, timeline: str, signals: tuple = ()) -> tuple:
    """What a default blueprint depends on: the plant only for the layout that frames it in 3-D; the rollout's
    signals ((name, unit) of each state and input) for its charts."""
    return layout, (plant if layout in ("q", "q_reference") and plant in PLANT_EYES else ""), timeline, tuple(signals)


def _blueprint_storage(layout: str, plant: str = "", timeline: str = "iteration", signals: tuple = ()):
    """The layout's default blueprint as in-memory storage, drawn from one long-lived blueprint stream per kind of
    blueprint: the layout, the run's timeline and, for the one layout that frames a plant, a plant with its own
    eye. A handful of such streams (2 native threads each) for the life of the process."""
    kind = blueprint_kind(layout, plant, timeline, signals)
    with _blueprint_lock:
        stream = _blueprint_streams.get(kind)
        if stream is None:
            stream = RecordingStream._from_native(rerun_bindings.new_blueprint(
                application_id=APPLICATION_ID, make_default=False, make_thread_default=False, default_enabled=True))
            _blueprint_streams[kind] = stream
        memory = stream.memory_recording()
        stream.set_time("blueprint", sequence=0)
        default_blueprint(*kind)._log_to_stream(stream)
        return memory.storage


def flatten(d: dict, prefix: str = "") -> dict[str, object]:
    """Nested config as dotted keys; lists become JSON text (one value per property)."""
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(flatten(v, key + "."))
        elif isinstance(v, (list, tuple)):
            out[key] = json.dumps(v)
        else:
            out[key] = v
    return out


PLANT_EYES = {  # the 3-D plant view's camera (position, look-at), framed on each plant's recorded model
    "pendulum": ((0.0, -0.16, 0.0), (0.0, 0.0, 0.0)),
    "cleaning_robot": ((2.5, -5.5, 3.5), (2.5, 0.0, 0.0)),
}


def _log_series(entity: str, title: str) -> rrb.TimeSeriesView:
    """A log-scale plot (Rerun's plots have linear axes only): the series' base-10 log, on the iteration timeline."""
    return rrb.TimeSeriesView(origin=entity, name=f"log₁₀ {title}")


def _rollout_view(title: str, signals: tuple) -> rrb.Tabs:
    """The final rollout, on whatever timeline the viewer shows: each state and input against t (s) as a static
    bar chart of its own (its unit on its own axis; Rerun 0.41 has one timeline for all views, and the run's is
    `iteration`), and all of them on `sim_time`, where the plant replays them."""
    charts = [rrb.BarChartView(origin=f"/rollout/chart/{name}", name=f"{title}: {name} ({unit}) against t (s)")
              for name, unit in signals]
    return rrb.Tabs(*charts, rrb.TimeSeriesView(origin="/rollout/signals", name=f"{title} (timeline sim_time)"))


def default_blueprint(layout: str = "q", plant: str = "", timeline: str = "iteration",
                      signals: tuple = ()) -> rrb.Blueprint:
    """The viewer's first layout. It opens on the run's timeline (`iteration`, `episode` for the online learners), where the convergence plots (δ and the
    errors as log₁₀, each on its own axis), the surfaces and the matrices live; the final rollout and the plant are
    on `sim_time` (their view names say so), the rollout also as static charts against t that every timeline shows.
    Surfaces come with their axes' ranges beside them and the actions' colours as swatches."""
    time_panel = rrb.TimePanel(timeline=timeline, state="expanded", play_state="following")  # shows the whole run
    if layout == "lqr":
        return rrb.Blueprint(
            rrb.Horizontal(
                rrb.Vertical(
                    _log_series("/diagnostics/log10_error", "‖P_j − P*‖_F"),
                    _log_series("/convergence/log10_delta", "δ = ‖P_j − P_j−1‖"),
                    rrb.TimeSeriesView(origin="/diagnostics/spectral_radius", name="spectral radius of A − BK_j"),
                    _rollout_view("closed-loop rollout", signals),
                ),
                rrb.Vertical(
                    rrb.TensorView(origin="/lqr/P", name="P_j"),
                    rrb.TensorView(origin="/lqr/K", name="K_j"),
                ),
                rrb.Vertical(
                    rrb.Spatial2DView(origin="/lqr/eigenvalues", name="eigenvalues of A − BK_j (unit circle)"),
                    rrb.Spatial2DView(origin="/lqr/region_of_attraction", name="region of attraction (green: caught)"),
                ),
            ),
            time_panel,
            collapse_panels=True,
        )
    if layout == "study":
        return rrb.Blueprint(
            rrb.Horizontal(
                rrb.Vertical(
                    rrb.TimeSeriesView(origin="/diagnostics/sweep_ms", name="ms per sweep, per row of the study"),
                    rrb.TimeSeriesView(origin="/diagnostics/memory_mb", name="MiB of Φ′, per row of the study"),
                ),
                rrb.TextDocumentView(origin="/study/row", name="the row (timeline: row of the study)"),
            ),
            time_panel,
            collapse_panels=True,
        )
    if layout == "swing_up":
        return rrb.Blueprint(
            rrb.Horizontal(
                _rollout_view("swing-up and catch", signals),
                rrb.Vertical(
                    rrb.Spatial2DView(origin="/surfaces/energy", name="E − E_top on the slice"),
                    rrb.Spatial2DView(origin="/surfaces/policy", name="controller τ(x)"),
                    rrb.TextDocumentView(origin="/surfaces/legend", name="legend"),
                ),
                rrb.Vertical(
                    rrb.TensorView(origin="/lqr/K", name="catching LQR gain K"),
                    rrb.Spatial2DView(origin="/lqr/eigenvalues", name="eigenvalues of A − BK"),
                ),
            ),
            time_panel,
            collapse_panels=True,
        )
    eye = PLANT_EYES.get(plant)
    reference = (rrb.Vertical(
        _log_series("/reference/log10_error_v", "‖V̂ − V*‖∞ (exact reference)"),
        rrb.Spatial2DView(origin="/reference/error", name="|V̂ − V*| (viridis from 0)"),
        rrb.Spatial2DView(origin="/reference/policy_differs", name="greedy ≠ exact (dark)"),
    ),) if layout == "q_reference" else ()
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                _log_series("/convergence/log10_delta", "δ per iteration"),
                rrb.TimeSeriesView(origin="/convergence/return", name="return of the greedy policy"),
                _rollout_view("final greedy rollout", signals),
            ),
            rrb.Vertical(
                rrb.Spatial2DView(origin="/surfaces/V", name="V = max_u Q"),
                rrb.Spatial2DView(origin="/surfaces/policy", name="greedy policy"),
                rrb.Spatial2DView(origin="/surfaces/policy_colours", name="the greedy policy's colours"),
                rrb.TextDocumentView(origin="/surfaces/legend", name="legend"),
                row_shares=[3, 3, 1.5, 1],
            ),
            *reference,
            rrb.Spatial3DView(origin="/rollout/plant", name="plant: the final rollout's path (red); it moves on sim_time",
                              eye_controls=rrb.EyeControls3D(position=eye[0], look_target=eye[1], eye_up=(0, 0, 1))
                              if eye else None),
        ),
        time_panel,
        collapse_panels=True,
    )


class RunRecorder:
    def __init__(self, path: Path, *, name: str, config: dict, versions: dict[str, str], layout: str = "q",
                 timeline: str = "iteration", plant: str = "", signals: tuple = ()):
        self.path = Path(path)
        self.part = self.path.with_name(self.path.name + ".part")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.rec = RecordingStream(APPLICATION_ID, recording_id=f"{name}-{time.time_ns()}", send_properties=False)
        rerun_bindings.save(path=str(self.part), default_blueprint=_blueprint_storage(layout, plant, timeline, signals),
                            recording=self.rec.to_native(), write_footer=True)
        self.rec.send_recording_name(name)
        self.rec.send_recording_start_time_nanos(time.time_ns())
        self.rec.send_property("config", rr.AnyValues(**flatten(config)))  # type: ignore[arg-type]
        self.rec.send_property("versions", rr.AnyValues(**versions))  # type: ignore[arg-type]
        self.timeline = timeline  # "episode" for the online learners
        self._series: dict[str, tuple[list[int], list[float]]] = {}
        self._images: dict[str, tuple[list[int], list[bytes], list]] = {}  # entity → iterates, RGB bytes, formats
        self._texts: dict[str, tuple[list[int], list[str]]] = {}  # entity → iterates, markdown
        self._static_logged: set[str] = set()
        self._last_flush = time.monotonic()
        self.closed = False

    # -- per-iterate scalars --------------------------------------------------------
    def scalar(self, name: str, k: int, value: float | None) -> None:
        """value at iterate k (None: no value there, e.g. a settling time never reached)."""
        if value is None:
            return
        ks, vs = self._series.setdefault(name, ([], []))
        ks.append(int(k))
        vs.append(float(value))
        if time.monotonic() - self._last_flush > FLUSH_EVERY_S:
            self.flush()

    def log_iterate(self, it) -> None:
        self.scalar("convergence/delta", it.k, it.delta)
        if it.delta > 0:
            self.scalar("convergence/log10_delta", it.k, np.log10(it.delta))
        for name, value in it.diagnostics.items():
            self.scalar(f"diagnostics/{name}", it.k, value)
            if name in LOG_DIAGNOSTICS and value is not None and value > 0:
                self.scalar(f"diagnostics/log10_{name}", it.k, np.log10(value))

    def image(self, name: str, k: int, rgb: np.ndarray) -> None:
        """An RGB uint8 image (h, w, 3) at iterate k, buffered like the scalars (one send_columns per entity)."""
        ks, buffers, formats = self._images.setdefault(name, ([], [], []))
        ks.append(int(k))
        buffers.append(np.ascontiguousarray(rgb, np.uint8).tobytes())
        formats.append(rr.components.ImageFormat(width=rgb.shape[1], height=rgb.shape[0], color_model="RGB",
                                                 channel_datatype="U8"))

    def flush(self) -> None:
        for name, (ks, vs) in self._series.items():
            if ks:
                self.rec.send_columns(name, indexes=[rr.TimeColumn(self.timeline, sequence=ks)],
                                      columns=rr.Scalars.columns(scalars=vs))
                ks.clear()
                vs.clear()
        for name, (ks, buffers, formats) in self._images.items():
            if ks:
                self.rec.send_columns(name, indexes=[rr.TimeColumn(self.timeline, sequence=ks)],
                                      columns=rr.Image.columns(buffer=buffers, format=formats))
                for column in (ks, buffers, formats):
                    column.clear()
        for name, (ks, texts) in self._texts.items():
            if ks:
                self.rec.send_columns(name, indexes=[rr.TimeColumn(self.timeline, sequence=ks)],
                                      columns=rr.TextDocument.columns(text=texts, media_type=[rr.MediaType.MARKDOWN] * len(ks)))
                ks.clear()
                texts.clear()
        self._last_flush = time.monotonic()

    # -- surfaces -------------------------------------------------------------------
    def log_surfaces(self, k: int, V: np.ndarray, policy: np.ndarray, actions: np.ndarray) -> None:
        """V (n0, n1) and greedy action indices over a 2-D grid, as color images."""
        self.image("surfaces/V", k, to_uint8(viridis(image_of(V))))
        self.image("surfaces/policy", k, to_uint8(action_colors(actions)[image_of(policy)]))
        self.rec.set_time(self.timeline, sequence=int(k))
        self.rec.log("surfaces/V/values", rr.Tensor(image_of(V), dim_names=["state 1", "state 0"]))
        self.rec.reset_time()

    def log_reference(self, k: int, errors: dict[str, float]) -> None:
        """A snapshot's distances to the exact reference (and the sup errors as log₁₀)."""
        for name, value in errors.items():
            self.scalar(f"reference/{name}", k, value)
            if name.startswith("error") and value > 0:
                self.scalar(f"reference/log10_{name}", k, np.log10(value))

    def log_reference_maps(self, k: int, error: np.ndarray, differs: np.ndarray) -> None:
        """|V̂ − V*| (viridis from 0) and where the greedy policy differs from the exact one (dark), as images."""
        self.image("reference/error", k, to_uint8(viridis(image_of(error), 0.0, max(float(error.max()), 1e-12))))
        shade = np.where(image_of(differs), 0.15, 0.95)
        self.image("reference/policy_differs", k, to_uint8(np.repeat(shade[..., None], 3, axis=2)))

    def log_critic_actor(self, k: int, V: np.ndarray, h: np.ndarray, u_low: float, u_high: float) -> None:
        """Actor-critic: the critic V̂ as the V image, the actor's continuous action as the policy image."""
        self.image("surfaces/V", k, to_uint8(viridis(image_of(V))))
        self.image("surfaces/policy", k, to_uint8(viridis(image_of(h), u_low, u_high)))
        self.rec.set_time(self.timeline, sequence=int(k))
        self.rec.log("surfaces/V/values", rr.Tensor(image_of(V), dim_names=["state 1", "state 0"]))
        self.rec.log("surfaces/policy/values", rr.Tensor(image_of(h), dim_names=["state 1", "state 0"]))
        self.rec.reset_time()

    def log_energy_and_torque(self, k: int, energy: np.ndarray, tau: np.ndarray, tau_max: float) -> None:
        """The swing-up baseline on a slice: E − E_top (centred colour scale) and the controller's torque."""
        span = float(np.abs(energy).max()) or 1.0
        self.image("surfaces/energy", k, to_uint8(viridis(image_of(energy), -span, span)))
        self.image("surfaces/policy", k, to_uint8(viridis(image_of(tau), -tau_max, tau_max)))
        self.rec.set_time(self.timeline, sequence=int(k))
        self.rec.log("surfaces/energy/values", rr.Tensor(image_of(energy), dim_names=["state 1", "state 0"]))
        self.rec.log("surfaces/policy/values", rr.Tensor(image_of(tau), dim_names=["state 1", "state 0"]))
        self.rec.reset_time()

    def log_map_axes(self, entity: str, shape: tuple[int, int], names, units, low, high) -> None:
        """The axes of a state-space image (state 0 to the right, state 1 up) in its pixel frame, named just outside
        it (Rerun draws a label under its point): state 0's range under the image, state 1's above. Once per entity."""
        def axis(i, direction):
            unit = f" {units[i]}" if units[i] and units[i] != "–" else ""
            return f"{names[i]}: {float(low[i]):.3g} → {float(high[i]):.3g}{unit} ({direction})"
        if entity in self._static_logged:
            return
        self._static_logged.add(entity)
        h, w = shape
        pad = 0.04 * max(h, w)
        self.rec.log(f"{entity}/axes", rr.Points2D([[w / 2, h + pad], [w / 2, -4 * pad]], radii=0.0,
                                                     colors=[[0, 0, 0]] * 2,
                                                     labels=[axis(0, "left to right"), axis(1, "bottom to top")],
                                                     show_labels=True), static=True)

    def log_action_swatches(self, labels: list[str], rgb: np.ndarray) -> None:
        """What the colours of the greedy-policy image mean: a strip of swatches, each action's colour a cell with
        its name on it. Static, in a view of its own (`surfaces/policy_colours`)."""
        if "surfaces/policy_colours" in self._static_logged:
            return
        self._static_logged.add("surfaces/policy_colours")
        n = len(labels)
        strip = np.repeat(np.repeat(to_uint8(rgb)[None], SWATCH_PX, axis=0), SWATCH_PX, axis=1)  # n cells in a row
        self.rec.log("surfaces/policy_colours", rr.Image(strip), static=True)
        self.rec.log("surfaces/policy_colours/names", rr.Points2D(np.c_[(np.arange(n) + 0.5) * SWATCH_PX,
                                                                        np.full(n, 0.3 * SWATCH_PX)],
                                                                  radii=0.0, colors=[[0, 0, 0]] * n, labels=labels,
                                                                  show_labels=True), static=True)

    def log_legend(self, k: int, markdown: str) -> None:
        """What the surfaces' colours mean at this iterate (their value range, the actions' colours)."""
        self.log_document("surfaces/legend", k, markdown)

    def log_document(self, entity: str, k: int, markdown: str) -> None:
        """A markdown text at iterate k (buffered like the scalars)."""
        ks, texts = self._texts.setdefault(entity, ([], []))
        ks.append(int(k))
        texts.append(markdown)

    def log_table(self, k: int, entity: str, table: np.ndarray, dim_names: list[str]) -> None:
        self.rec.set_time(self.timeline, sequence=int(k))
        self.rec.log(entity, rr.Tensor(np.asarray(table), dim_names=dim_names))
        self.rec.reset_time()

    def log_matrices(self, k: int, P: np.ndarray, K: np.ndarray, eigenvalues: np.ndarray) -> None:
        """P_j, K_j and the closed-loop eigenvalues (as points in the complex plane, with the unit circle)."""
        if k == 1:
            t = np.linspace(0, 2 * np.pi, 129)
            self.rec.log("lqr/eigenvalues/unit_circle", rr.LineStrips2D([np.column_stack([np.cos(t), -np.sin(t)])]),
                         static=True)
        self.rec.set_time(self.timeline, sequence=int(k))
        self.rec.log("lqr/P", rr.Tensor(np.asarray(P), dim_names=["row", "column"]))
        self.rec.log("lqr/K", rr.Tensor(np.asarray(K), dim_names=["input", "state"]))
        z = np.asarray(eigenvalues)
        inside = np.abs(z) < 1
        self.rec.log("lqr/eigenvalues/closed_loop", rr.Points2D(np.column_stack([z.real, -z.imag]), radii=0.03,
                                                                colors=np.where(inside[:, None], [[40, 160, 80]], [[200, 40, 40]])))
        self.rec.reset_time()

    def log_region_of_attraction(self, inside: np.ndarray) -> None:
        """Starts (state 0 along x, state 1 along y) that end in the goal: green, the others red."""
        img = np.where(image_of(inside)[..., None], np.array([60, 170, 90], np.uint8), np.array([200, 70, 60], np.uint8))
        self.rec.log("lqr/region_of_attraction", rr.Image(img.astype(np.uint8)), static=True)

    def log_approximation(self, label: str, values: np.ndarray, shape: tuple[int, int], mse: float) -> None:
        """One approximator's fitted surface on the validation grid (function-approximation lesson)."""
        self.rec.log(f"approximation/{label}", rr.Image(to_uint8(viridis(image_of(values.reshape(shape))))), static=True)
        self.rec.log(f"approximation/{label}/mse", rr.TextDocument(f"validation MSE = {mse:.6g}"), static=True)

    # -- rollouts -------------------------------------------------------------------
    def log_rollout(self, rollout, state_names, input_names, system_name: str) -> None:
        for i, name in enumerate(state_names):
            self.log_signal(f"rollout/signals/{name}", rollout.t, rollout.x[:, i], chart=i)
        for i, name in enumerate(input_names):
            self.log_signal(f"rollout/signals/{name}", rollout.t[:-1], rollout.u[:, i], chart=len(state_names) + i)
        self.log_signal("rollout/signals/reward", rollout.t[:-1], rollout.r)
        self._log_plant(rollout, system_name, [rr.TimeColumn("sim_time", duration=rollout.t)])

    def log_signal(self, name: str, t: np.ndarray, values: np.ndarray, chart: int | None = None) -> None:
        """One more series of a rollout on its sim_time timeline; with `chart` (its colour's index), also as a
        static bar chart against t, which the viewer shows on every timeline."""
        values = np.asarray(values, float)
        self.rec.send_columns(name, indexes=[rr.TimeColumn("sim_time", duration=t)],
                              columns=rr.Scalars.columns(scalars=values))
        if chart is not None:
            color = SIGNAL_COLORS[chart % len(SIGNAL_COLORS)]
            self.rec.log(name.replace("rollout/signals/", "rollout/chart/", 1),
                         rr.BarChart(values, abscissa=np.asarray(t, float)[:len(values)], color=color), static=True)

    def _log_plant(self, rollout, system_name: str, times) -> None:
        if system_name == "pendulum":
            alpha = rollout.x[:, 0]  # rotation about the hinge (y axis), 0 = upright
            quat = np.stack([np.zeros_like(alpha), np.sin(alpha / 2), np.zeros_like(alpha), np.cos(alpha / 2)], axis=1)
            self.rec.log("rollout/plant/pendulum/rod", rr.LineStrips3D(np.array([[[0.0, 0.0, 0.0], [0.0, 0.0, 0.042]]]), radii=0.002), static=True)
            self.rec.log("rollout/plant/pendulum/mass", rr.Points3D([[0, 0, 0.042]], radii=0.006), static=True)
            self.rec.send_columns("rollout/plant/pendulum", indexes=times, columns=rr.Transform3D.columns(quaternion=quat))
            tip = 0.042 * np.stack([np.sin(alpha), np.zeros_like(alpha), np.cos(alpha)], axis=1)
            self.rec.log("rollout/plant/path", rr.LineStrips3D([tip], radii=0.0006, colors=[[231, 76, 60]]), static=True)
        elif system_name == "cleaning_robot":
            pos = np.stack([rollout.x[:, 0], np.zeros(len(rollout.t)), np.zeros(len(rollout.t))], axis=1)
            cells = [[[i - 0.5, -0.5, 0], [i + 0.5, 0.5, 0]] for i in range(6)]
            self.rec.log("rollout/plant/cells", rr.Boxes3D(mins=[c[0] for c in cells], sizes=[[1, 1, 0.01]] * 6), static=True)
            self.rec.log("rollout/plant/robot/body", rr.Points3D([[0, 0, 0.2]], radii=0.25), static=True)
            self.rec.send_columns("rollout/plant/robot", indexes=times, columns=rr.Transform3D.columns(translation=pos))
            self.rec.log("rollout/plant/path", rr.LineStrips3D([pos + [0, 0, 0.5]], radii=0.03, colors=[[231, 76, 60]]),
                         static=True)

    def log_evaluation(self, k: int, rollout) -> None:
        self.scalar("convergence/return", k, rollout.discounted_return)

    # -- lifetime -------------------------------------------------------------------
    def close(self, timeout: float = CLOSE_TIMEOUT_S) -> None:
        """Flush, finalize and rename the file; release the stream's threads. Raises RecordingError if the
        file could not be written (its partial file is removed). Idempotent. `timeout`: how long the SDK may take
        (short once the disk is known to be full: its file writer may have died, and then it never answers)."""
        if self.closed:
            return
        self.closed = True
        error = None
        try:
            self.flush()
            self.rec.flush(timeout_sec=timeout)
        except Exception as err:  # the SDK's file writer died, e.g. "File-writer thread shut down prematurely"
            error = err
        finally:
            rec, self.rec = self.rec, None
            if error is not None:
                # Its file writer died (ENOSPC): the SDK's disconnect, and its sweep of orphaned streams when this
                # one is freed, would wait for ever, holding a lock that every later recording of the process
                # waits for. The stream is kept, never disconnected nor finalized, and the SDK's exit flush off.
                rec.__class__ = _DeadStream
                _dead_streams.append(rec)
                rr.unregister_shutdown()
            elif not _released(rec, timeout):
                error = TimeoutError("the recording's file writer did not stop")
        try:
            if error is None and rerun_bindings.check_for_rrd_footer(str(self.part)):
                self.part.replace(self.path)
                return
        except Exception as err:
            error = error or err
        self.part.unlink(missing_ok=True)
        raise RecordingError(f"could not write the recording {self.path}: {_reason(error, self.path.parent)}")

    def discard(self) -> None:
        """Close and delete the recording (a run that never started)."""
        try:
            self.close()
        except RecordingError:
            pass
        self.path.unlink(missing_ok=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def _reason(error: Exception | None, folder: Path) -> str:
    try:
        if shutil.disk_usage(folder).free < 1 << 20:
            return "no space left on the device"
    except OSError:
        pass
    return str(error) if error else "the file is incomplete"


def read_recording(path: Path) -> dict[str, list]:
    """Entity path → list of pyarrow RecordBatches, read with Rerun's own reader (for tests and grading)."""
    from rerun.chunk import RrdReader

    out: dict[str, list] = {}
    for chunk in RrdReader(str(path)).stream().to_chunks():
        out.setdefault(chunk.entity_path, []).append(chunk.to_record_batch())
    return out


def read_blueprint(path: Path) -> dict[str, dict[str, object]]:
    """The recording's default blueprint: entity (/time_panel, /view/<id>, …) → {component: value}, read with
    Rerun's own reader (for tests: which timeline the viewer opens on, which views it shows)."""
    from rerun.chunk import RrdReader

    reader = RrdReader(str(path))
    out: dict[str, dict[str, object]] = {}
    for store in reader.blueprints():
        for chunk in reader.stream(store=store).to_chunks():
            batch = chunk.to_record_batch()
            row = out.setdefault(chunk.entity_path, {})
            for name in batch.schema.names:
                if ":" in name:  # components ("ViewBlueprint:display_name"), not the row id and times
                    row[name] = batch.column(name).to_pylist()[-1][0]
    return out


def read_tensors(path: Path, entity: str, timeline: str = "iteration") -> dict[int, np.ndarray]:
    """A tensor entity of a recording (e.g. /snapshots/theta) as time → array, read with Rerun's own reader."""
    out = {}
    for batch in read_recording(path).get(entity, []):
        for k, cell in zip(batch.column(timeline).cast("int64").to_pylist(), batch.column("Tensor:data")):
            tensor = cell.values[0]
            shape = [int(n) for n in tensor["shape"].as_py()]
            out[k] = np.asarray(tensor["buffer"].value.values.to_numpy(zero_copy_only=False)).reshape(shape)
    return out


class _DeadStream(RecordingStream):
    """A stream whose file writer died: finalizing it would sweep the SDK's orphaned streams, which waits for it."""

    def __del__(self) -> None:
        pass


_dead_streams: list = []  # kept for the life of the process (one per full disk met)


def _released(rec, timeout: float) -> bool:
    """Disconnect a stream and release the SDK's orphaned recordings, within `timeout` seconds. A file writer
    that died mid-write (ENOSPC) leaves the SDK's flush and disconnect waiting for ever: then this thread is left
    behind (one, blocked in the SDK), the run goes on, and the SDK's own flush at exit is taken off, so that the
    process can still end (every recording of the lab is closed by the lab before that)."""
    done = threading.Event()

    def release() -> None:
        try:
            rec.disconnect()
            rerun_bindings.flush_and_cleanup_orphaned_recordings()
        except Exception:
            pass
        finally:
            done.set()

    threading.Thread(target=release, name="lab-recording-release", daemon=True).start()
    if done.wait(timeout):
        return True
    rr.unregister_shutdown()
    return False


def rerun_command() -> str:
    """The `rerun` viewer of the pinned SDK (installed beside this interpreter, else on PATH)."""
    beside = Path(sys.executable).with_name("rerun")
    found = str(beside) if beside.exists() else shutil.which("rerun")
    if found is None:
        raise FileNotFoundError("the `rerun` command of rerun-sdk is not installed (pip install -e .)")
    return found


def web_viewer(path: Path, web_port: int, grpc_port: int, host: str = "127.0.0.1"):
    """Serve one recording to Rerun's web viewer: (the process, the address that opens on the recording).

    The viewer's own page opens on its welcome screen; the address names the recording's gRPC proxy in `?url=`,
    so that a browser opens on the run. Both ports listen on `host` only (Rerun's default is every interface)."""
    import subprocess
    from urllib.parse import quote

    command = [rerun_command(), "--serve-web", "--bind", host, "--web-viewer-port", str(web_port),
               "--port", str(grpc_port), "--hide-welcome-screen", str(path)]
    process = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                               stderr=subprocess.PIPE, start_new_session=True)
    url = f"http://{host}:{web_port}/?url={quote(f'rerun+http://{host}:{grpc_port}/proxy', safe='')}"
    return process, url
