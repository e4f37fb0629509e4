"""Counting a figure's colour in a rendered picture."""

import numpy as np

from skijump.viz.scene import FILMED_RGB, OPTIMAL_RGB


def pixels_near(rgb_image, rgb, tolerance=40):
    """How many pixels lie within ``tolerance`` (per channel) of ``rgb``."""
    diff = np.abs(rgb_image.astype(int) - np.array(rgb)).max(axis=-1)
    return int((diff <= tolerance).sum())


def both_figures_visible(rgb_image, minimum=150):
    return (pixels_near(rgb_image, FILMED_RGB) >= minimum,
            pixels_near(rgb_image, OPTIMAL_RGB) >= minimum)
