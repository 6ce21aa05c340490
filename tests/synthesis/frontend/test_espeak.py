import numpy as np
import pytest

from synthesis.errors import UsageError
from synthesis.frontend import Prosody, speak


def test_phones_are_contiguous_and_cover_the_audio():
    result = speak("The boat was moored by the old stone bridge.")
    assert result.sample_rate == 22050
    assert result.audio.dtype == np.int16
    assert result.phones[0].start == 0
    assert result.phones[-1].end == len(result.audio)
    for before, after in zip(result.phones, result.phones[1:], strict=False):
        assert before.end == after.start
        assert after.end > after.start
    names = [p.name.lstrip("',") for p in result.phones]
    # /b/ of "boat" and /b/ of "bridge", /m/ of "moored"
    assert names.count("b") >= 2 and "m" in names


def test_phone_events_line_up_with_the_audio():
    """The first phone starts where the signal starts, and the vowel after /f/ is far louder than it."""
    result = speak("Five brave violinists.")
    first = next(p for p in result.phones if not p.name.startswith("_"))
    envelope = np.abs(result.audio.astype(float))
    onset = int(np.argmax(envelope > 0.01 * envelope.max()))
    assert abs(onset - first.start) < 0.01 * result.sample_rate
    fricative, vowel = result.phones[1], result.phones[2]
    assert (fricative.name, vowel.name) == ("f", "'aI")

    def rms(phone):
        return np.sqrt(np.mean(result.audio[phone.start : phone.end].astype(float) ** 2))

    assert rms(vowel) > 3 * rms(fricative)


def test_slower_rate_gives_longer_speech():
    fast = speak("Please put the empty bottles back.", prosody=Prosody(rate=220))
    slow = speak("Please put the empty bottles back.", prosody=Prosody(rate=110))
    assert slow.duration > 1.5 * fast.duration


def test_pitch_parameter_changes_the_fundamental():
    def f0(audio, rate):
        """Median autocorrelation pitch over the loud 40 ms frames."""
        x = audio.astype(float)
        width = int(0.04 * rate)
        estimates = []
        for start in range(0, len(x) - width, width):
            frame = x[start : start + width]
            if np.abs(frame).max() < 0.3 * np.abs(x).max():
                continue
            frame = frame - frame.mean()
            corr = np.correlate(frame, frame, "full")[width - 1 :]
            low, high = int(rate / 400), int(rate / 50)
            estimates.append(rate / (low + np.argmax(corr[low:high])))
        return float(np.median(estimates))

    low = speak("aaaah", prosody=Prosody(pitch=45))
    high = speak("aaaah", prosody=Prosody(pitch=95))
    assert f0(high.audio, high.sample_rate) > 1.2 * f0(low.audio, low.sample_rate)


def test_non_ascii_text_is_spoken():
    result = speak("Zoë paid €5 for the crêpes.")
    assert result.duration > 1.0
    assert len(result.phones) > 10


@pytest.mark.parametrize("text", ["", "   ", "\n"])
def test_empty_text_is_a_clear_error(text):
    with pytest.raises(UsageError, match="empty"):
        speak(text)


def test_unknown_voice_is_a_clear_error():
    with pytest.raises(UsageError, match="no voice 'xx-nowhere'"):
        speak("hello", voice="xx-nowhere")
    # and the engine still works afterwards
    assert speak("hello").duration > 0.2


@pytest.mark.parametrize("field", ["rate", "pitch", "range", "volume"])
def test_prosody_out_of_range_names_the_field(field):
    with pytest.raises(ValueError, match=field):
        Prosody(**{field: 1000})
