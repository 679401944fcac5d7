"""Controls built from the lesson's exposed config fields: bounds, steps and hints come from pydantic.

Each control calls `on_change(key, value)` with the whole value of its config field (a list
for the grid, the actions and the Q weights). A message line under each control shows what
was wrong with the last value typed there. Number boxes are text boxes read by the server
(`parse_number`): the browser's own number input rewrites "1e-5" and "1e308".
"""

from collections.abc import Callable
from typing import Any, get_args, get_origin

from lab.lessons import page_range
from lab.spec.config import choices, field_paths
from lab.ui.inputs import Guard, parse_number

LABELS = {
    "gamma": "γ (discount)",
    "actions": "actions",
    "samples": "samples",
    "seed": "seed",
    "algorithm.tol": "tolerance",
    "algorithm.ridge": "ridge λ",
    "approximator.width": "RBF width",
    "approximator.k": "LLR neighbours k",
    "approximator.hidden": "MLP hidden neurons",
    "reward.r": "R (input weight)",
    "algorithm.max_iter": "episodes",
    "online.alpha": "α (step size)",
    "online.alpha_decay": "α decay per episode",
    "online.epsilon": "ε (exploration)",
    "online.epsilon_decay": "ε decay per episode",
    "online.episode_s": "episode length (s)",
    "online.replay": "experience replay",
    "evaluation.reference": "compare with the exact Q*",
    "study.max_points": "max points",
    "online.start": "episodes start",
    "reward.type": "reward design",
    "algorithm.name": "method",
    "swing_up.max_torque": "baseline motor |τ| ≤ (N m)",
    "swing_up.k_e": "energy gain k_e",
    "swing_up.catch": "LQR catch level",
    "evaluation.initial_state": "start",
    "online.epsilon_min": "ε floor (exploration)",
    "online.replay_batch": "transitions replayed per step",
    "comparison.t_f": "horizon t_f (s)",
    "mpc.horizon": "horizon N (steps)",
    "mpc.lqr_after": "LQR after N_c free steps",
    "mpc.terminal": "terminal ingredient",
    "mpc.terminal_box": "terminal set half-width",
    "mpc.u_max": "input bound |u| ≤",
    "mpc.x_max": "state bound |x_i| ≤",
    "network.batch": "mini-batch (transitions)",
    "network.epochs": "epochs per refit",
    "network.epsilon_steps": "ε decay (steps)",
    "network.hints": "hint-to-goal patterns",
    "network.lr": "learning rate",
    "network.target_every": "target network update (steps)",
    "nmpc.horizon": "horizon N (control periods)",
    "nmpc.period": "control period T_c (s)",
    "nmpc.terminal": "terminal cost",
    "pid.anti_windup": "anti-windup",
    "pid.derivative_filter": "derivative filter τ_f (s)",
    "pid.disturbance": "constant load on the input",
    "pid.duration_s": "step response length (s)",
    "pid.kd": "K_d (derivative gain)",
    "pid.ki": "K_i (integral gain)",
    "pid.kp": "K_p (proportional gain)",
    "pid.setpoint": "setpoint",
    "reward.q": "Q (state weights)",
    "rl_mpc.episodes": "episodes per fit",
    "rl_mpc.epsilon": "goal box ε (sparse reward)",
    "rl_mpc.horizon": "horizon N of nominal MPC",
    "rl_mpc.iterations": "fits of V_θ",
    "rl_mpc.model_mass": "model's masses (× true)",
    "rl_mpc.model_stiffness": "model's springs (× true)",
    "rl_mpc.noise": "exploration noise σ",
    "rl_mpc.refit_all": "refit on every episode so far",
    "rl_mpc.relabel": "hindsight goals per transition",
    "approximator.grid": "grid",
}
# Plain words that may stand as their own label (a key's last part that is already English).
PLAIN_WORDS = {"actions", "samples", "seed", "grid", "setpoint"}


def _is_int(info) -> bool:
    ann = info.annotation
    return ann is int or (get_origin(ann) is list and get_args(ann) == (int,))


class ControlView:
    """One config field's widgets plus its message line."""

    def __init__(self, gui, control, value, state_names, on_change: Callable[[str, Any], None], guard: Guard,
                 options: list[str] | None = None):
        self.key = control.key
        info = field_paths()[self.key]
        self.hint = f"{info.description} (setting {self.key})"
        self.on_change = on_change
        self.handles: list = []
        self.sliders: list = []  # the handles that are sliders (viser greys a slider, never the number box beside it)
        self.muted = False
        self.locked = False
        self.label = label = control.label or LABELS.get(self.key, self.key.split(".")[-1])
        lo, hi = control.bounds()
        integer = self.integer = _is_int(info)
        step = control.step or (1 if integer else (hi - lo) / 100 if lo is not None and hi is not None else None)
        cast = int if integer else float
        allowed = page_range(lo, hi)
        if allowed and options is None:  # one source for a bound: the same range in the hint, the slider, the message
            self.hint = f"{self.hint}; on this page {allowed}"
        if options is not None:  # a string field with the plant's own choices (reward.type)
            self.kind = "choice"
            self.handles.append(gui.add_dropdown(label, options=options, initial_value=value, hint=self.hint))
        elif self.key == "actions":
            self.kind = "list-text"
            self.handles.append(gui.add_text(label, ", ".join(f"{a:g}" for a in value), hint=self.hint + " (comma-separated)"))
        elif isinstance(value, list):
            self.kind = "list"
            prefix = "grid" if self.key == "approximator.grid" else "Q" if self.key == "reward.q" else label
            for name, v in zip(state_names, value):
                self.sliders.append(gui.add_slider(f"{prefix} {name}", min=cast(lo), max=cast(hi), step=cast(step),
                                                   initial_value=cast(v), hint=self.hint))
            self.handles += self.sliders
        elif info.annotation is bool:
            self.kind = "flag"
            self.handles.append(gui.add_checkbox(label, bool(value), hint=self.hint))
        elif choices(self.key) is not None:
            self.kind = "choice"
            self.handles.append(gui.add_dropdown(label, options=choices(self.key), initial_value=value,
                                                 hint=self.hint))
        else:
            self.kind = "number"
            if lo is not None and hi is not None and control.widget != "number":
                self.sliders.append(gui.add_slider(label, min=cast(lo), max=cast(hi), step=cast(step),
                                                   initial_value=cast(value), hint=self.hint))
                self.handles += self.sliders
            else:
                # A text box the server reads: the browser's number box rewrites what is typed ("1e-5" → −15).
                self.kind = "number-text"
                self.handles.append(gui.add_text(label, format_number(value), hint=f"{self.hint}; e.g. 0.5, 1e-5"))
        # While the teacher locks it, a slider is replaced by a greyed box with its value, named as locked.
        self.stand_ins = [gui.add_text(f"{h.label}, locked", format_number(h.value), disabled=True, visible=False,
                                       hint="locked by the teacher") for h in self.sliders]
        self.message = gui.add_markdown("", visible=False)
        for h in self.handles:
            guard.on_update(h, self._changed, label, refused=self.show_error)

    def value(self) -> Any:
        if self.kind == "list-text":
            return parse_list(self.handles[0].value)
        if self.kind == "number-text":
            return parse_number(self.handles[0].value, self.integer)
        if self.kind == "list":
            return [h.value for h in self.handles]
        return self.handles[0].value

    def _changed(self, event) -> None:
        if self.muted:
            return
        try:
            value = self.value()
        except ValueError as err:
            self.show_error(f"{self.label}: {err} — the previous run goes on.")
            return
        self.on_change(self.key, value)

    def lock(self, locked: bool) -> None:
        """Greyed out in the page (and refused at the server: lab/ui/inputs.py) while the teacher locks it."""
        for h in self.handles:
            h.disabled = locked
        for slider, box in zip(self.sliders, self.stand_ins):
            box.value = format_number(slider.value)
            box.visible, slider.visible = locked, not locked
        self.locked = locked
        if locked:
            self.show_error(f"{self.label}: locked by the teacher")
        elif self.message.content.endswith("locked by the teacher"):
            self.show_error(None)

    def show_error(self, text: str | None) -> None:
        self.message.content = f"⚠ {text}" if text else ""
        self.message.visible = bool(text)

    def set(self, value) -> None:
        """Set the widgets from Python without re-triggering on_change (viser fires on_update synchronously)."""
        self.muted = True
        try:
            if self.kind == "list-text":
                self.handles[0].value = ", ".join(f"{a:g}" for a in value)
            elif self.kind == "number-text":
                self.handles[0].value = format_number(value)
            elif self.kind == "list":
                for h, v in zip(self.handles, value):
                    h.value = v
            else:
                self.handles[0].value = value
            for slider, box in zip(self.sliders, self.stand_ins):
                box.value = format_number(slider.value)
        finally:
            self.muted = False


def labelled(label: str, key: str, message: str) -> str:
    """A message about a control, named by its label (and its config key, for `lab run --set`):
    "gamma: must lie in …" → "γ (discount) [gamma]: must lie in …"."""
    if message.startswith(key):
        where, _, rest = message.partition(": ")
        return f"{label} [{where}]: {rest}" if rest else f"{label}: {message}"
    return f"{label}: {message}"


def format_number(value) -> str:
    return "" if value is None else f"{value:g}" if isinstance(value, float) else str(value)


def parse_list(text: str) -> list[float]:
    parts = [p for p in text.replace(";", ",").replace("[", "").replace("]", "").split(",") if p.strip()]
    try:
        return [float(parse_number(p)) for p in parts]
    except ValueError:
        raise ValueError(f"{text!r} is not a comma-separated list of numbers (e.g. -3, 0, 3)") from None
