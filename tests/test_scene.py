"""The page's camera: a lesson's scene framed to fill the canvas."""

import numpy as np
import pytest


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
