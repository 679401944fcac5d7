"""The cleaning robot's Q table and its walk along six cells."""


import numpy as np

from lab.ui.views.base import ORDER, View


class CleaningRobotView(View):
    """The lecture's Q table, one row per iteration, and the robot walking its greedy policy on 6 cells."""

    scene_box = ((-3.0, -0.65, 0.0), (3.0, 0.5, 0.7))
    every_iterate = True  # the Q table has a row per iterate
    session_plots = ("delta",)
    caption_height = 0.1

    def __init__(self, session, lesson, config):
        super().__init__(session, lesson, config)
        gui = self.client.gui
        with gui.add_folder("Q table", order=ORDER["lesson"]) as folder:
            self.gui.append(folder)
            self.table = gui.add_html("")
        s = self.client.scene
        for i in range(6):
            color = (120, 200, 120) if i == 5 else (120, 160, 220) if i == 0 else (210, 210, 210)
            self.put(s.add_box(f"/robot/cell{i}", color=color, dimensions=(0.9, 0.9, 0.05), position=(i - 2.5, 0, 0)))
            self.caption(f"/captions/cell{i}", f"x = {i}" + (" (goal)" if i == 5 else " (dock)" if i == 0 else ""),
                         (i - 2.5, -0.52, 0))
        self.robot = self.put(s.add_icosphere("/robot/body", radius=0.25, color=(230, 120, 40), position=(0, 0, 0.35)))
        self.caption("/captions/robot", "arrows: the greedy action of Q_ℓ in each cell", (0, -0.85, 0))
        self.thetas = []
        self.start = float(config.evaluation.initial_state[0])
        self.x, self.t_step = self.start, 0.0

    def on_run(self, run) -> None:
        super().on_run(run)
        self.thetas = [np.zeros((6, 2))]
        self.x = self.start
        self._draw_table()
        self._draw_arrows(self.thetas[0])

    def on_iterate(self, it) -> None:
        self.thetas.append(it.theta)
        self._draw_table()
        self._draw_arrows(it.theta)

    def _draw_arrows(self, q: np.ndarray) -> None:
        """The greedy action in each interior cell as an arrow (ties point both ways); none in the terminal cells."""
        segments = []
        for x in range(1, 5):
            c = x - 2.5
            for direction in (-1, 1):
                if q[x, int(direction > 0)] >= q[x, int(direction < 0)]:
                    tip = c + 0.32 * direction
                    segments += [[(c - 0.25 * direction, 0, 0.04), (tip, 0, 0.04)],
                                 [(tip, 0, 0.04), (tip - 0.12 * direction, 0.1, 0.04)],
                                 [(tip, 0, 0.04), (tip - 0.12 * direction, -0.1, 0.04)]]
        self.put(self.client.scene.add_line_segments("/robot/policy", np.array(segments, np.float32), colors=(30, 30, 30),
                                                     thickness=4, thickness_units="screen"))

    def _draw_table(self) -> None:
        rows = "".join(
            f"<tr><td>{ell}</td>" + "".join(f"<td>{q[x, 0]:.4g}; {q[x, 1]:.4g}</td>" for x in range(6)) + "</tr>"
            for ell, q in enumerate(self.thetas))
        head = "<tr><th>ℓ</th>" + "".join(f"<th>x={x}</th>" for x in range(6)) + "</tr>"
        if self.run is not None:
            self.drawn = f"run {self.run.recording.parent.name.rsplit('-', 1)[-1]} · iteration {len(self.thetas) - 1}"
        self.table.content = (f'<div style="font-size:11px">Q<sub>ℓ</sub>(x, left); Q<sub>ℓ</sub>(x, right)'
                              f'<table id="q-table" style="border-collapse:collapse" cellpadding="3">{head}{rows}</table></div>')

    def frame(self, dt: float) -> None:
        if self.run is None or self.run.last is None or not self.session.animate_default:
            return
        self.t_step += dt
        if self.t_step < 0.5:
            return
        self.t_step = 0.0
        q = self.run.exp.q_function(self.run.last.theta)
        if self.x in (0.0, 5.0):
            self.x = self.start
        else:
            self.x = float(self.run.exp.system.step(np.array([[self.x]]), q.policy(np.array([[self.x]])))[0, 0])
        self.robot.position = (self.x - 2.5, 0, 0.35)
