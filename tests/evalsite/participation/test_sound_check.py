"""The sound check's recordings ("The number is three.", festival's voice) say their numbers, to a
recogniser that is not ours (pocketsphinx)."""

import subprocess
from pathlib import Path

import numpy as np
import pytest

from evalsite.participation.views import SOUND_CHECK_DIGITS

SOUND = Path(__file__).resolve().parents[3] / "evalsite" / "participation" / "static" / "participation" / "sound"
WORDS = {3: "three", 5: "five", 8: "eight"}


@pytest.mark.parametrize("digit", SOUND_CHECK_DIGITS)
def test_each_recording_says_its_number(digit):
    import imageio_ffmpeg

    from synthesis.recognition import Recogniser

    path = SOUND / f"{digit}.m4a"
    assert path.stat().st_size < 20_000  # small enough to load at once on a phone
    command = [imageio_ffmpeg.get_ffmpeg_exe(), "-nostdin", "-loglevel", "error", "-i", str(path)]
    pcm = subprocess.run(
        [*command, "-f", "s16le", "-ac", "1", "-ar", "16000", "-"], check=True, capture_output=True
    ).stdout
    audio = np.frombuffer(pcm, np.int16)
    assert 0.8 < len(audio) / 16000 < 3.0
    assert Recogniser().transcribe(audio, 16000).split() == ["the", "number", "is", WORDS[digit]]
