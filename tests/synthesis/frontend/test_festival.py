"""festival's HMM voice as the actor's voice: phones that cover the audio and match it, the
project's phone names, speaking rate and model-level F0 styles measured by an independent pitch
tracker (WORLD's DIO, not festival), and refusals."""

import numpy as np
import pytest

from synthesis.errors import UsageError
from synthesis.frontend import festival
from synthesis.frontend.htsvoice import HtsStyle
from synthesis.frontend.phones import DIPHTHONGS, PHONE_CLASS, normalise_phone

pytestmark = pytest.mark.skipif(not festival.available(), reason=festival.INSTALL_HINT)


def semitones(speech) -> np.ndarray:
    """log-F0 of the voiced frames in semitones, by WORLD's DIO + StoneMask."""
    import pyworld

    x = speech.audio.astype(np.float64)
    f0, times = pyworld.dio(x, speech.sample_rate, f0_floor=70, f0_ceil=500)
    f0 = pyworld.stonemask(x, f0, times, speech.sample_rate)
    return 12 * np.log2(f0[f0 > 0])


def test_phones_are_contiguous_cover_the_audio_and_use_the_project_inventory():
    result = festival.speak("The boat was moored by the old stone bridge.")
    assert result.sample_rate == 22050 and result.audio.dtype == np.int16
    assert result.phones[0].start == 0 and result.phones[-1].end == len(result.audio)
    for before, after in zip(result.phones, result.phones[1:], strict=False):
        assert before.end == after.start and after.end > after.start
    for phone in result.phones:
        base = normalise_phone(phone.name)
        assert base in PHONE_CLASS or base in DIPHTHONGS, phone.name
    names = [normalise_phone(p.name) for p in result.phones]
    assert names.count("b") == 3 and "m" in names  # boat, by, bridge; moored and names[0] == names[-1] == "pau"
    # nine words, numbered in order; "boat" carries primary stress on its vowel
    words = [p.word_index for p in result.phones if p.name != "_"]
    assert words == sorted(words) and sorted(set(words)) == list(range(9))
    assert "'oU" in [p.name for p in result.phones if p.word_index == 1]


def test_segment_times_match_the_waveform():
    """Pauses are near silent and the vowel after /f/ is far louder than it: the HMM engine's state
    durations are the times in the audio."""
    result = festival.speak("Five brave violinists.")

    def rms(phone):
        return np.sqrt(np.mean(result.audio[phone.start : phone.end].astype(float) ** 2))

    fricative, vowel = result.phones[1], result.phones[2]
    assert (fricative.name, vowel.name) == ("f", "'aI")
    assert rms(vowel) > 3 * rms(fricative)
    speech = [rms(p) for p in result.phones if p.name != "_"]
    assert rms(result.phones[0]) < 0.05 * np.mean(speech)


def test_speed_scales_the_duration():
    normal = festival.speak("Please put the empty bottles back in the basket.")
    slow = festival.speak("Please put the empty bottles back in the basket.", speed=0.8)
    assert slow.duration / normal.duration == pytest.approx(1 / 0.8, rel=0.1)


def spread(values: np.ndarray) -> float:
    """10th to 90th percentile: a pitch range that a few octave errors of the tracker do not move."""
    return float(np.subtract(*np.percentile(values, [90, 10])))


def test_model_styles_move_f0_as_asked():
    text = "The view from the valley was wide and very lovely."
    plain = semitones(festival.speak(text))
    raised = semitones(festival.speak(text, style=HtsStyle(f0_shift=4.0)))
    narrow = semitones(festival.speak(text, style=HtsStyle(f0_range=0.5)))
    wide = semitones(festival.speak(text, style=HtsStyle(f0_range=1.5)))
    assert np.median(raised) - np.median(plain) == pytest.approx(4.0, abs=0.5)
    assert spread(narrow) / spread(plain) == pytest.approx(0.5, abs=0.12)
    assert spread(wide) / spread(plain) == pytest.approx(1.5, abs=0.15)
    # and back to the voice's own model afterwards: the resident process switches voices
    festival._recent.clear()
    assert np.median(semitones(festival.speak(text))) == pytest.approx(np.median(plain), abs=0.05)


def test_repeated_requests_are_served_from_memory_and_cannot_be_changed():
    text = "Thick fog rolled over the hills before dawn."
    first = festival.speak(text, speed=1.05)
    assert festival.speak(text, speed=1.05) is first
    assert festival.speak(text, speed=1.1) is not first
    with pytest.raises(ValueError, match="read-only"):
        first.audio[0] = 1


def test_quotes_and_backslashes_reach_festival_as_text():
    result = festival.speak('He said "no" \\ twice.')
    assert len({p.word_index for p in result.phones if p.name != "_"}) >= 3


def test_refusals():
    with pytest.raises(UsageError, match="empty"):
        festival.speak("   ")
    with pytest.raises(ValueError, match="speed"):
        festival.speak("Hello.", speed=3.0)


def test_missing_voice_is_refused_with_the_install_command(monkeypatch, tmp_path):
    monkeypatch.setattr(festival, "VOICE_DIR", tmp_path / "absent")
    monkeypatch.setattr(festival, "_processes", {})
    monkeypatch.setattr(festival, "_recent", type(festival._recent)())
    with pytest.raises(UsageError, match="apt-get install festival festvox-us-slt-hts"):
        festival.speak("Hello.")


def test_a_forked_child_gets_a_festival_of_its_own():
    """A server's worker forked after the parent spoke must not talk down the parent's pipes: both
    go on speaking, and get the same speech."""
    import os

    text = "Our new neighbours moved in on a rainy Thursday."
    parent = festival.speak(text)
    read_fd, write_fd = os.pipe()
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child reports through the pipe
        status = 1
        try:
            festival._recent.clear()
            child = festival.speak(text)
            same = np.array_equal(child.audio, parent.audio) and festival._processes["speech"].owner == os.getpid()
            os.write(write_fd, b"same" if same else b"differ")
            status = 0
        finally:
            os._exit(status)
    os.close(write_fd)
    answer = os.read(read_fd, 16)
    os.close(read_fd)
    _, status = os.waitpid(pid, 0)
    assert status == 0 and answer == b"same"
    festival._recent.clear()
    np.testing.assert_array_equal(festival.speak(text).audio, parent.audio)


@pytest.mark.parametrize("speed", [1.0, 0.8, 1.3])
def test_the_timing_voice_gives_the_full_voices_phones_to_the_sample(speed):
    """``timing`` speaks with a voice that keeps only the duration model (a fifth of the time);
    its phones and length are the full voice's, whatever the style, and its audio is silent."""
    text = "Please call Stella and ask her to bring these things with her from the store."
    timed = festival.timing(text, speed=speed)
    for style in (HtsStyle(), HtsStyle(f0_shift=3.0, f0_range=1.4, tilt=0.2)):
        spoken = festival.speak(text, speed=speed, style=style)
        assert timed.phones == spoken.phones
        assert len(timed.audio) == len(spoken.audio)
    assert not timed.audio.any() and not timed.audio.flags.writeable
    assert festival.timing(text, speed=speed) is timed  # kept, as speech is


def test_the_timing_voice_file_keeps_the_duration_model_and_drops_the_rest():
    from synthesis.frontend.htsvoice import HtsVoice

    full = HtsVoice.load(festival.VOICE_FILE)
    timing = HtsVoice(full.timing_only(), festival.VOICE_FILE)
    for name in ("DURATION_PDF", "DURATION_TREE"):
        a, b = full.section(name)
        c, d = timing.section(name)
        assert full.data[a:b] == timing.data[c:d]
    assert int(timing.fields["FRAME_PERIOD"]) / int(timing.fields["SAMPLING_FREQUENCY"]) == pytest.approx(
        int(full.fields["FRAME_PERIOD"]) / int(full.fields["SAMPLING_FREQUENCY"])
    )
    _, lf0 = timing.pdfs("LF0")
    assert lf0.shape == (int(full.fields["NUM_STATES"]), 7) and (lf0[:, -1] == 0).all()  # unvoiced
    assert timing.fields["USE_GV[MCP]"] == "0" and "GV_PDF[MCP]" not in timing.fields
    assert len(timing.data) < 0.2 * len(full.data)


def test_band_limited_resample_keeps_tones_below_the_new_nyquist_and_drops_those_above():
    """Known answers: a 1 kHz tone at 32 kHz is the same tone at 22.05 kHz (against the exact
    sine, and against scipy's polyphase resampler as an independent computation); a 14 kHz tone,
    above the new Nyquist frequency (11.025 kHz), is removed rather than folded down."""
    from scipy.signal import resample_poly

    rate, target = 32000, 22050
    t = np.arange(rate) / rate  # one second
    tone = np.round(10000 * np.sin(2 * np.pi * 1000 * t)).astype(np.int16)
    out = festival.band_limited_resample(tone, rate, target)
    assert len(out) == festival.resampled_length(len(tone), rate, target) == 22050
    exact = 10000 * np.sin(2 * np.pi * 1000 * np.arange(target) / target)
    assert np.abs(out - exact).max() <= 2
    reference = resample_poly(tone.astype(float), 441, 640)
    assert np.abs(out[500:-500] - reference[500:-500]).max() < 40  # 0.4% of the amplitude
    high = np.round(10000 * np.sin(2 * np.pi * 14000 * t)).astype(np.int16)
    assert np.abs(festival.band_limited_resample(high, rate, target)).max() <= 2
    assert festival.resampled_length(1001, rate, target) == 690  # ceil(1001 * 22050 / 32000)
