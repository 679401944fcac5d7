"""The page's camera: a lesson's scene framed to fill the canvas; the plant animated in real time."""

import numpy as np
import pytest

from lab.ui.views.plant_scene import SampleClock


@pytest.mark.parametrize("canvas", [(1440 - 384, 900), (1920 - 384, 1080)])
def test_the_camera_frames_a_lessons_row_of_objects_across_most_of_the_canvas(canvas):
    """The plant, the surface and the map in a row (the default scene box): the box's corners reach 96 % of the
    way to the canvas edge and the objects' outer edges, at the row's depth, more than 75 %."""
    from lab.ui import scene as sc
    from lab.ui.views.base import View

    aspect = canvas[0] / canvas[1]
    low, high = View.scene_box
    position, look_at = sc.framing(low, high, sc.FRAMING_FOV, aspect)
    corners = np.array(np.meshgrid(*zip(low, high), indexing="ij")).reshape(3, -1).T
    assert abs(float(np.abs(sc.project(corners, position, look_at, sc.FRAMING_FOV, aspect)).max()) - sc.FILL) < 1e-6
    edges = sc.project([[-1.9, 0.0, 0.0], [1.9, 0.0, 0.0]], position, look_at, sc.FRAMING_FOV, aspect)[:, 0]
    assert edges[1] - edges[0] > 2 * 0.75, edges


def test_a_trail_is_cut_at_its_maps_edges():
    from lab.ui import scene as sc

    seg = np.array([[[0.0, 0.0], [0.2, 0.1]],     # inside: kept whole
                    [[0.0, 0.0], [1.0, 0.0]],     # leaves through the right edge: cut at x = 0.5
                    [[-1.0, 0.25], [1.0, 0.25]],  # crosses the map: cut at both edges
                    [[0.7, 0.7], [0.9, -0.9]],    # outside: dropped
                    [[0.6, 0.0], [0.6, 0.3]]])    # parallel to an edge, outside it: dropped
    cut, keep = sc.clip_segments(seg)
    assert keep.tolist() == [True, True, True, False, False]
    np.testing.assert_allclose(cut[:3], [[[0, 0], [0.2, 0.1]], [[0, 0], [0.5, 0]], [[-0.5, 0.25], [0.5, 0.25]]])


def test_a_plant_whose_sample_is_longer_than_a_frame_moves_in_real_time():
    """20 frames of 0.05 s are one second: 5 of the acrobot's 0.2-s samples (rounding each frame's 0.25 gave none,
    and one a frame gave 20), 50 of the cart-pole's 0.02-s ones (2.5 a frame, not 2), 100 at 2× speed."""
    for sample_s, speed, due in ((0.2, 1.0, 5), (0.02, 1.0, 50), (0.02, 2.0, 100), (0.005, 0.25, 50)):
        clock = SampleClock()
        steps = [clock.due(0.05, sample_s, speed) for _ in range(20)]
        assert sum(steps) == due, (sample_s, speed, steps)
    clock = SampleClock(most=100)
    assert clock.due(10.0, 0.005) == 100 and clock.owed == 0.0  # a stalled frame skips ahead, it owes nothing
