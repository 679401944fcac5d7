"""The tab's camera: the view's objects framed in the canvas the browser has, and framed again when it resizes."""

from lab.ui import scene as sc

RESIZE_REFRAMED = 0.02  # a canvas whose aspect moved by this fraction is framed again


class CameraFraming:
    """Frames a view's `framed_box` for the client's canvas (its aspect, `scene.FRAMING_FOV`)."""

    def __init__(self, client):
        self.client = client
        self.pending = False  # framed for a default canvas: frame again once the browser reports its camera
        self.aspect = sc.DEFAULT_ASPECT  # the aspect the camera was last framed for

    def frame(self, view) -> None:
        """Frame the view's objects in the canvas the browser has (its aspect); until the browser has reported its
        camera, frame for a default canvas and again once it has."""
        camera = self.client.camera
        try:
            aspect = camera.aspect
            camera.fov = sc.FRAMING_FOV
        except AssertionError:  # viser: the client has not sent its camera yet
            aspect, self.pending = sc.DEFAULT_ASPECT, True
        self.aspect = aspect
        low, high = view.framed_box
        camera.position, camera.look_at = sc.framing(low, high, sc.FRAMING_FOV, aspect, view.elevation)
        camera.up_direction = (0.0, 0.0, 1.0)

    def reported(self, view) -> None:
        """The browser moved its camera: the first report, or a canvas resized by more than 2 %, is framed again
        (an orbit or a zoom by the learner changes no aspect and is left alone). A docked chart panel that comes or
        goes resizes the canvas in steps; a coarser threshold left the last step unframed (0.895 of the way)."""
        if view is None:
            return
        if self.pending or abs(self.client.camera.aspect - self.aspect) > RESIZE_REFRAMED * self.aspect:
            self.pending = False
            self.frame(view)
