"""Image observations of a batch of cars, with their last frames stacked per car."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces


class FrameStack:
    """The last ``stack`` frames of each of ``n`` cars along the channel axis, newest last.

    Every call returns a new array: SB3 keeps the previous observation (``model._last_obs``) while the next one is
    built, so a buffer updated in place would change the observations it stores.

    Args:
        n: number of cars.
        shape: ``(channels, height, width)`` of one frame.
        stack: frames kept per car.
    """

    def __init__(self, n: int, shape: tuple[int, int, int], stack: int) -> None:
        self.channels = shape[0]
        self.stack = stack
        self.frames = np.zeros((n, shape[0] * stack, shape[1], shape[2]), dtype=np.uint8)
        #: The observation space of the stacked frames (uint8 0-255, channel first: SB3 takes it as an image).
        self.space = spaces.Box(0, 255, self.frames.shape[1:], dtype=np.uint8)

    def start(self, rows: np.ndarray, frames: np.ndarray) -> np.ndarray:
        """New episodes for cars ``rows``: their stacks filled with ``frames`` ``(len(rows), C, H, W)``, as
        DeepRacer's stacking filter fills its stack at a reset; the others keep theirs."""
        out = self.frames.copy()
        out[rows] = np.tile(frames, (1, self.stack, 1, 1)) if self.stack > 1 else frames
        self.frames = out
        return out

    def push(self, frames: np.ndarray) -> np.ndarray:
        """Every car's newest frame ``(n, C, H, W)`` appended, its oldest dropped."""
        if self.stack == 1:
            self.frames = np.ascontiguousarray(frames)
            return self.frames
        out = np.empty_like(self.frames)
        out[:, : -self.channels] = self.frames[:, self.channels :]
        out[:, -self.channels :] = frames
        self.frames = out
        return out
