"""The ``svox_tts`` node: ``/svox_tts/speech`` (``svox_tts/Speech``) and ``/svox_tts/speech_output``.

Like the original's ScazLab/svox_tts node: ``SAY`` publishes the text on
``/svox_tts/speech_output`` just before "playback" and the call returns when playback is over.
Playback is simulated: it lasts ``speaking_time(text)`` seconds of the *simulated* clock (the time
svox pico takes at its default speed 110 %), so the planner's timing matches the original's without
sound. With ``espeak=True`` and ``espeak-ng`` (or ``espeak``) installed, the text is also spoken
aloud, in the background. ``SET_*``/``GET_*``/``RESET`` keep pitch (55), speed (110) and language
(en-US), the svox defaults.
"""

from __future__ import annotations

import shutil
import subprocess
from collections.abc import Callable
from dataclasses import dataclass, field

SET_LANGUAGE, GET_LANGUAGE, SET_SPEED, GET_SPEED = 1, 11, 2, 22
SET_PITCH, GET_PITCH, GET_SUPPORTED_LANG, SAY, RESET = 3, 33, 4, 5, 6
SUPPORTED_LANGUAGES = ("en-US", "en-GB", "de-DE", "es-ES", "fr-FR", "it-IT")
DEFAULTS = {"pitch": 55, "speed": 110, "language": "en-US"}


def speaking_time(text: str, speed: int = 110) -> float:
    """Seconds svox pico takes to say ``text``: ~14 characters per second at speed 100, plus 0.3 s."""
    return (0.3 + len(text) / 14.0) * 100.0 / max(10, speed)


@dataclass
class Speech:
    """The state and logic of the Speech service, transport-free.

    ``publish(text)`` is called for each utterance; ``wait(seconds)`` blocks for that long in
    simulated time (provided by the process that owns the clock).
    """

    publish: Callable[[str], None]
    wait: Callable[[float], None]
    espeak: bool = False
    settings: dict = field(default_factory=lambda: dict(DEFAULTS))
    spoken: list[str] = field(default_factory=list)

    def handle(self, mode: int, text: str = "", value: int = 0) -> tuple[bool, str, int]:
        """One ``svox_tts/Speech`` call: returns (success, response, value)."""
        s = self.settings
        if mode == SAY:
            self.publish(text)
            self.spoken.append(text)
            self._espeak(text)
            self.wait(speaking_time(text, s["speed"]))
            return True, "", 0
        if mode == SET_LANGUAGE:
            if text not in SUPPORTED_LANGUAGES:
                return False, f"unsupported language '{text}'", 0
            s["language"] = text
            return True, "", 0
        if mode == GET_LANGUAGE:
            return True, s["language"], 0
        if mode == SET_SPEED:
            s["speed"] = int(value)
            return True, "", 0
        if mode == GET_SPEED:
            return True, "", int(s["speed"])
        if mode == SET_PITCH:
            s["pitch"] = int(value)
            return True, "", 0
        if mode == GET_PITCH:
            return True, "", int(s["pitch"])
        if mode == GET_SUPPORTED_LANG:
            return True, ", ".join(SUPPORTED_LANGUAGES), 0
        if mode == RESET:
            self.settings = dict(DEFAULTS)
            return True, "", 0
        return False, f"unknown mode {mode}", 0

    def _espeak(self, text: str) -> None:
        if not self.espeak or not text:
            return
        exe = shutil.which("espeak-ng") or shutil.which("espeak")
        if exe is None:
            return
        speed_wpm = int(175 * self.settings["speed"] / 100)
        subprocess.Popen(  # background: the simulated playback time is what the caller waits for
            [exe, "-s", str(speed_wpm), "-p", str(self.settings["pitch"]), text],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
