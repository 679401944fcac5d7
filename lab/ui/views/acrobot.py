"""The acrobot's reward-design lesson and its classical baseline."""

import html

import numpy as np

from lab.common.colors import to_uint8, viridis
from lab.ui import scene as sc
from lab.ui.views.base import CAPTION_Y, ORDER
from lab.ui.views.html import legend_html
from lab.ui.views.state_space import StateSpaceView


class AcrobotDesignView(StateSpaceView):
    """The reward-design lesson: the acrobot's Q on a slice, MuJoCo under the greedy policy, and a table of every
    design this tab has tried: when the tip first got above the line and how long it stayed there.

    The classical baseline (algorithm energy_swing_up) is shown in the same places: the energy E − E_top as the
    surface, its torque as the map, MuJoCo under it with its stronger motor, and its own row in the table."""

    def __init__(self, session, lesson, config):
        super().__init__(session, lesson, config)
        with self.client.gui.add_folder("Designs tried", order=ORDER["lesson"] + 800) as folder:
            self.gui.append(folder)
            self.table = self.client.gui.add_html("")
        self.tried: dict[tuple, tuple] = {}
        self.recorded = set()

    @property
    def baseline(self) -> bool:
        """The run shows the classical baseline (energy + LQR), not a learned Q-function."""
        return self.config.spec.family.name == "baseline"

    @property
    def surface_name(self) -> str:
        return "E − E_top" if self.baseline else "V = max_u Q"

    def evaluation_rows(self, run, gamma_changed: bool = False) -> list[tuple[str, str, str]]:
        """Where the rollout starts and its return; the lesson's measure of success is above the line (readout_rows)."""
        return [r for r in super().evaluation_rows(run, gamma_changed) if r[1] not in ("readout-success", "readout-ttg")]

    def on_run(self, run) -> None:
        self.config = run.config
        self.system = run.exp.system  # the baseline's plant has a stronger motor
        if self.plant_scene.sim is not None:
            self.plant_scene.sim.set_input_limits(self.system.u_low, self.system.u_high)
        super().on_run(run)
        self._label_surface()
        self.caption("/captions/policy", "energy + LQR: τ(x)" if self.baseline else "greedy policy",
                     (sc.POLICY_ORIGIN[0], CAPTION_Y, 0))

    def surface_options(self, run) -> list[str]:
        return [self.surface_name] if self.baseline else super().surface_options(run)

    def policy_of(self, run):
        return run.exp.controller(run.last) if self.baseline else super().policy_of(run)

    def _draw_surfaces(self, run) -> None:
        if not self.baseline:
            return super()._draw_surfaces(run)
        energy, tau = run.exp.energy_and_torque(run.last, self.cut)
        lo, hi = float(energy.min()), float(energy.max())
        tau_max = float(run.exp.system.max_torque)
        s = self.client.scene
        self.put(s.add_mesh_trimesh("/surface", sc.surface_mesh(energy, lo, hi), position=sc.SURFACE_ORIGIN))
        img = to_uint8(viridis(np.ascontiguousarray(tau.T[::-1]), -tau_max, tau_max))
        self.put(s.add_image("/policy/map", img, render_width=1.0, render_height=1.0, position=sc.POLICY_ORIGIN))
        self.drop("/policy/centers")
        self.legend.content = (legend_html(lo, hi, None, "E − E_top, J") + legend_html(-tau_max, tau_max, None, "τ, N m")
                               + '<div style="font-size:12px">the LQR acts where (x − x_up)ᵀP(x − x_up) &lt; '
                               f'{run.config.swing_up.catch:g}; elsewhere energy pumping with the elbow held by PFL</div>')
        self.drawn = f"run {run.recording.parent.name.rsplit('-', 1)[-1]} · iteration {run.last.k}"

    def frame(self, dt: float) -> None:
        super().frame(dt)
        run = self.run
        if run is None or run.summary is None or id(run) in self.recorded or "above_the_line" not in run.summary:
            return
        self.recorded.add(id(run))
        c, s = run.config, run.summary
        if "swing_up" in s:
            sw = s["swing_up"]
            key: tuple = ("energy + LQR", sw["max_torque"], sw["k_p"], sw["k_d"], sw["k_e"], sw["catch"])
            method = (f"energy + LQR (Spong), |τ| ≤ {sw['max_torque']:g} N m", "–", "–", "–",
                      "never" if sw["caught_at_s"] is None else f"{sw['caught_at_s']:.1f} s")
        else:
            key = (c.reward.type, c.gamma, tuple(c.approximator.grid))
            method = (c.reward.type, f"{c.gamma:g}", "×".join(map(str, c.approximator.grid)), str(s["iterations"]), "–")
        a = s["above_the_line"]
        self.tried[key] = (method, a["first_above_s"], a["time_above_fraction"])
        self._draw_table(key)

    def _draw_table(self, current) -> None:
        rows = []
        for key, ((method, gamma, grid, sweeps, held), first, above) in sorted(self.tried.items(), key=lambda kv: -kv[1][2]):
            style = ' style="font-weight:bold"' if key == current else ""
            cells = (method, gamma, grid, "never" if first is None else f"{first:.1f} s", f"{100 * above:.1f} %", held,
                     sweeps)
            rows.append(f"<tr{style}>" + "".join(f"<td>{html.escape(c)}</td>" for c in cells) + "</tr>")
        head = "".join(f"<th>{h}</th>" for h in ("design", "γ", "grid", "first above the line", "time above",
                                                 "LQR holds from", "sweeps"))
        self.table.content = f'<table id="design-table" style="font-size:11px" cellpadding="2"><tr>{head}</tr>{"".join(rows)}</table>'

    def readout_rows(self) -> list[tuple[str, str, str]]:
        s = self.run.summary if self.run is not None else None
        if not s or "above_the_line" not in s:
            return []
        a = s["above_the_line"]
        first = "never" if a["first_above_s"] is None else f"{a['first_above_s']:.1f} s"
        rows = [("first above the line", "readout-first-above", first),
                ("time above the line", "readout-time-above", f"{100 * a['time_above_fraction']:.1f} %")]
        if "swing_up" in s:
            caught = s["swing_up"]["caught_at_s"]
            rows.append(("LQR holds from", "readout-caught", "never" if caught is None else f"{caught:.1f} s"))
        return rows
