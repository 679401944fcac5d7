"""The Lab tab's "Run" folder: play or pause, one step, reset, keep, pin, the speed, the readouts and the status."""

from collections.abc import Callable

from lab.ui.pacing import SPEEDS
from lab.ui.readouts import RunReadouts
from lab.ui.views import ORDER


class RunPanel:
    """The run's buttons and what the page says of it. Each button's press is posted to the tab's owner thread as
    `on[name](value)`: play, step, reset, keep (the box's value), pin, speed (the dropdown's value)."""

    def __init__(self, gui, guard, post: Callable, on: dict[str, Callable]):
        with gui.add_folder("Run", order=ORDER["Run"]):
            self.play_button = gui.add_button("Pause", hint="pause or resume the algorithm")
            self.step_button = gui.add_button("Step", hint="one iterate (pauses)")
            self.reset_button = gui.add_button("Reset", hint="start the run again from scratch")
            self.keep_box = gui.add_checkbox("keep this run", False, hint="exempt this run's recording from the "
                                             "disk budget (over it, the oldest recordings not kept are deleted)")
            self.pin_button = gui.add_button("Pin this run", hint="keep this run beside the next ones: its curves "
                                             "dashed in the plots, its maps to compare with (under View)")
            self.pinned_text = gui.add_html("")
            self.speed_box = gui.add_dropdown("speed (iterations/s)", options=SPEEDS, initial_value="max",
                                              hint="how fast the algorithm runs, so that you can watch it converge")
            self.readouts = RunReadouts(gui)
            self.status = gui.add_markdown("")
        for name, handle in (("play", self.play_button), ("step", self.step_button), ("reset", self.reset_button),
                             ("keep", self.keep_box), ("pin", self.pin_button), ("speed", self.speed_box)):
            guard.on_update(handle, self._poster(post, on[name]))

    @staticmethod
    def _poster(post: Callable, fn: Callable):
        def on_update(event) -> None:  # viser thread: the value read now, the work done by the owner thread
            value = getattr(event.target, "value", None)
            post(lambda: fn(value))
        return on_update

    def show_playing(self, playing: bool) -> None:
        """The play button says what a press does."""
        self.play_button.label = "Pause" if playing else "Play"
