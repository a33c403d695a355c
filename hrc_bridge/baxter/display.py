"""Baxter's head display (``baxter_display``): both arms' states and the last utterance as an image.

As the original's ``baxter_display`` node: a 1024x600 bgr8 image for ``/robot/xdisplay``, the
right arm's panel on the left half of the screen and the left arm's on the right half (as seen by a
person facing the robot), red for ERROR/RECOVER/KILLED, green for DONE/START, and the last
utterance of ``/svox_tts/speech_output`` at the bottom for ``onscreen_duration`` seconds (16 in the
modular launch).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

WIDTH, HEIGHT = 1024, 600
RED = (40, 40, 200)
GREEN = (60, 160, 60)
GREY = (90, 90, 90)
BLUE = (150, 100, 40)


def state_colour(state: str) -> tuple[int, int, int]:
    """Panel colour (BGR) of an ArmState.state."""
    if state in ("ERROR", "RECOVER", "KILLED"):
        return RED
    if state in ("DONE", "START"):
        return GREEN
    if state == "WORKING":
        return BLUE
    return GREY


@dataclass
class Display:
    """The display's model: the arm states and the last utterance; ``render()`` draws it."""

    onscreen_duration: float = 16.0
    arms: dict[str, tuple[str, str, str]] = field(
        default_factory=lambda: {"left": ("START", "", ""), "right": ("START", "", "")}
    )
    speech: str = ""
    speech_time: float = -1e9

    def set_state(self, arm: str, state: str, action: str, obj: str) -> None:
        self.arms[arm] = (state, action, obj)

    def say(self, text: str, now: float) -> None:
        self.speech, self.speech_time = text, now

    def render(self, now: float) -> np.ndarray:
        """The 1024x600 BGR image at simulated time ``now``."""
        img = np.full((HEIGHT, WIDTH, 3), 30, np.uint8)
        panel_h = HEIGHT - 120
        for arm, x0 in (("right", 0), ("left", WIDTH // 2)):
            state, action, obj = self.arms[arm]
            cv2.rectangle(img, (x0 + 10, 10), (x0 + WIDTH // 2 - 10, panel_h), state_colour(state), -1)
            lines = [arm.upper() + " ARM", state, action, obj]
            for i, text in enumerate(lines):
                scale = 1.4 if i == 0 else 1.1
                cv2.putText(
                    img,
                    text,
                    (x0 + 30, 70 + i * 80),
                    cv2.FONT_HERSHEY_SIMPLEX,
                    scale,
                    (255, 255, 255),
                    2,
                    cv2.LINE_AA,
                )
        if self.speech and now - self.speech_time <= self.onscreen_duration:
            cv2.putText(
                img,
                self.speech[:60],
                (20, HEIGHT - 45),
                cv2.FONT_HERSHEY_SIMPLEX,
                1.1,
                (255, 255, 255),
                2,
                cv2.LINE_AA,
            )
        return img
