"""Festival with its HMM voice ``cmu_us_slt_arctic_hts``: US English speech and its segment times.

Festival is the text front-end and synthesizer of HTS's own English recipes, and this voice (a US
English female speaker, Debian's ``festvox-us-slt-hts``) is far easier to follow than espeak-ng's
formant synthesis: pocketsphinx's word error rate on the default corpus's held-out recordings
fell from 89.6% to 27.1% when the actor moved to it (docs/corpus-format.md).

One festival process stays resident (``festival --pipe``) and synthesises every utterance that
the process asks for, so the interpreter and the voice load once. Each request writes the wave to
a private temporary file and prints the segments on standard output, then a sentinel line; the
segment times are the HMM engine's own state durations, so phones and audio agree to the sample.

A second resident process speaks with a timing voice (``HtsVoice.timing_only``: the same duration
model, nothing else to generate): ``timing`` gives a sentence's phones in about a fifth of the
time that ``speak`` takes, so ``say`` can plan and render the face from them while the first
process speaks the sentence on the other core.

Festival's phones (the CMU/radio set) are mapped onto the project's inventory, espeak-ng's
mnemonics (``synthesis.frontend.phones``), with a primary-stress mark on the nucleus of each
stressed syllable, as espeak-ng writes it; the rest of the pipeline does not know which engine
spoke.
"""

from __future__ import annotations

import atexit
import os
import shutil
import subprocess
import tempfile
import threading
import wave
from collections import OrderedDict
from pathlib import Path

import numpy as np

from synthesis.errors import UsageError
from synthesis.frontend.espeak import Phone, SpeechResult, merge_pauses
from synthesis.frontend.htsvoice import HtsStyle, HtsVoice

VOICE = "cmu_us_slt_arctic_hts"
VOICE_DIR = Path("/usr/share/festival/voices/us") / VOICE
VOICE_FILE = VOICE_DIR / "hts" / f"{VOICE}.htsvoice"
SAMPLE_RATE = 22050  # what the rest of the pipeline (and espeak-ng) uses
INSTALL_HINT = "install Debian's festival and its HMM voice: apt-get install festival festvox-us-slt-hts"
SENTINEL = "VTTS-DONE"

# Festival's US English phones -> espeak-ng mnemonics of the project's inventory.
PHONE_MAP = {
    "pau": "_",
    "aa": "A:",
    "ae": "a",
    "ah": "V",
    "ao": "O:",
    "aw": "aU",
    "ax": "@",
    "axr": "3",
    "ay": "aI",
    "b": "b",
    "ch": "tS",
    "d": "d",
    "dh": "D",
    "eh": "E",
    "el": "@L",
    "em": "m",
    "en": "n",
    "er": "3:",
    "ey": "eI",
    "f": "f",
    "g": "g",
    "hh": "h",
    "ih": "I",
    "iy": "i:",
    "jh": "dZ",
    "k": "k",
    "l": "l",
    "m": "m",
    "n": "n",
    "ng": "N",
    "ow": "oU",
    "oy": "OI",
    "p": "p",
    "r": "r",
    "s": "s",
    "sh": "S",
    "t": "t",
    "th": "T",
    "uh": "U",
    "uw": "u:",
    "v": "v",
    "w": "w",
    "y": "j",
    "z": "z",
    "zh": "Z",
}
VOWELS = {"aa", "ae", "ah", "ao", "aw", "ax", "axr", "ay", "eh", "el", "er", "ey", "ih", "iy", "ow", "oy", "uh", "uw"}

# Prints one line per segment: name, end time, syllable stress, position in syllable, syllable's
# position in word (a segment starts a word when both positions are 0). ``vtts_phones`` prints the
# same rows from festival's front end alone (text analysis to post-lexical rules, the modules
# SynthText runs before the HMM engine, which times the segments but never adds or drops one), with
# 0 for every end time. The module keeps the
# loaded model until ``current-voice`` changes name, so each restyled voice file has a name of
# its own; the first of each option in hts_engine_params wins, so ours go in front.
_DEFINITIONS = f"""
(voice_{VOICE})
(define (vtts_speak text speed voicefile voicename wavefile)
  (set! hts_engine_params
    (cons (list "-m" voicefile) (cons (list "-r" speed) {VOICE}::hts_engine_params)))
  (set! current-voice voicename)
  (set! utt (SynthText text))
  (utt.save.wave utt wavefile 'riff)
  (mapcar
    (lambda (s)
      (format t "SEG %s %f %s %s %s\\n" (item.name s) (item.feat s "end")
        (item.feat s "R:SylStructure.parent.stress") (item.feat s "pos_in_syl")
        (item.feat s "R:SylStructure.parent.R:Syllable.pos_in_word")))
    (utt.relation.items utt 'Segment))
  t)
(define (vtts_phones text)
  (let ((utt (eval (list 'Utterance 'Text text))))
    (Initialize utt) (Text utt) (Token_POS utt) (Token utt) (POS utt) (Phrasify utt)
    (Word utt) (Pauses utt) (Intonation utt) (PostLex utt)
    (mapcar
      (lambda (s)
        (format t "SEG %s 0 %s %s %s\\n" (item.name s)
          (item.feat s "R:SylStructure.parent.stress") (item.feat s "pos_in_syl")
          (item.feat s "R:SylStructure.parent.R:Syllable.pos_in_word")))
      (utt.relation.items utt 'Segment))
    t))
(format t "{SENTINEL}\\n")
"""


def available() -> bool:
    """Whether festival and the voice are installed."""
    return shutil.which("festival") is not None and VOICE_DIR.is_dir()


class _Festival:
    """A resident festival process: the full voice (its restyled copies with it), or with
    ``timing=True`` only the timing voice."""

    def __init__(self, timing: bool = False):
        if not available():
            raise UsageError(f"festival's voice {VOICE} is not installed: {INSTALL_HINT}")
        self.scratch = Path(tempfile.mkdtemp(prefix="vtts-festival-"))
        # Festival's standard output is a block-buffered pipe here; line buffering (coreutils'
        # stdbuf) lets each sentinel through as soon as it is printed.
        command = ["festival", "--pipe"]
        if shutil.which("stdbuf"):
            command = ["stdbuf", "-oL", *command]
        self.process = subprocess.Popen(
            command,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
            bufsize=1,
        )
        self.owner = os.getpid()
        self.lock = threading.Lock()  # one request at a time on the pipe
        # Requests written whose output (up to their sentinel) has not been read yet: the
        # definitions are written without waiting for festival to load, so a process started
        # early (``prestart``) loads while its caller does other work.
        self._unread = 0
        self._post(_DEFINITIONS)
        self.voice = HtsVoice.load(VOICE_FILE)
        self.styles: dict[HtsStyle, tuple[Path, str]] = {}
        self.timing = timing
        if timing:
            self.timing_voice = (self.scratch / "timing.htsvoice", "vtts_timing")
            self.timing_voice[0].write_bytes(self.voice.timing_only())

    def styled_voice(self, style: HtsStyle) -> tuple[Path, str]:
        """The voice file and voice name for ``style``, written on first use; the timing voice
        whatever the style for a timing process (durations do not depend on it)."""
        if self.timing:
            return self.timing_voice
        style = style.rounded()
        if style == HtsStyle():
            return VOICE_FILE, VOICE
        if style not in self.styles:
            path = self.scratch / f"{style.key}.htsvoice"
            path.write_bytes(self.voice.restyled(style))
            self.styles[style] = (path, f"vtts_{style.key}")
        return self.styles[style]

    def _post(self, commands: str) -> None:
        """Write Scheme commands ending in the sentinel's print, without waiting for them."""
        assert self.process.stdin
        self.process.stdin.write(commands)
        self.process.stdin.flush()
        self._unread += 1

    def _send(self, commands: str) -> list[str]:
        """Write Scheme commands ending in the sentinel's print and return the lines before it
        (the output of requests posted earlier is read and dropped first)."""
        assert self.process.stdout
        self._post(commands)
        lines: list[str] = []
        for line in self.process.stdout:
            if line.strip() == SENTINEL:
                self._unread -= 1
                if self._unread == 0:
                    return lines
                lines = []
            else:
                lines.append(line)
        raise RuntimeError("festival ended unexpectedly (its process closed its output)")

    def synthesise(self, text: str, speed: float, style: HtsStyle) -> tuple[np.ndarray, int, list[list[str]]]:
        wavefile = self.scratch / "utterance.wav"
        wavefile.unlink(missing_ok=True)
        voicefile, name = self.styled_voice(style)
        command = (
            f'(vtts_speak "{_scheme_string(text)}" {speed:.4f} "{voicefile}" \'{name} "{wavefile}")\n'
            f'(format t "{SENTINEL}\\n")\n'
        )
        lines = self._send(command)
        if not wavefile.exists():
            raise RuntimeError(f"festival did not synthesise {text[:40]!r}")
        with wave.open(str(wavefile)) as handle:
            rate = handle.getframerate()
            audio = np.frombuffer(handle.readframes(handle.getnframes()), np.int16)
        return audio, rate, [line.split()[1:] for line in lines if line.startswith("SEG ")]

    def segments(self, text: str) -> list[list[str]]:
        """Festival's segments of ``text`` from its front end, untimed (``vtts_phones``)."""
        lines = self._send(f'(vtts_phones "{_scheme_string(text)}")\n(format t "{SENTINEL}\\n")\n')
        return [line.split()[1:] for line in lines if line.startswith("SEG ")]

    def close(self):
        if self.process.poll() is None:
            self.process.stdin.close()
            try:
                self.process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.process.kill()
        shutil.rmtree(self.scratch, ignore_errors=True)


def _scheme_string(text: str) -> str:
    """``text`` inside a Scheme string literal: one line, backslashes and quotes escaped."""
    return " ".join(text.split()).replace("\\", "\\\\").replace('"', '\\"')


_processes: dict[str, _Festival] = {}  # "speech" and "timing"
_lock = threading.Lock()  # guards _processes and _recent; each process has its own for its pipe
# The same sentence in the same delivery is asked for again and again (the demo gives one sentence
# to four voices; a study's AV and audio stimuli share their speech): the HMM engine is the most
# expensive step of ``say``, and deterministic, so recent results are kept.
RECENT = 64
_recent: OrderedDict[tuple, SpeechResult] = OrderedDict()


def _close():
    for process in _processes.values():
        if process.owner == os.getpid():
            process.close()


atexit.register(_close)


def _resident(role: str) -> _Festival:
    """The process for ``role``, started on first use (and again in a forked child, which must
    not share its parent's pipes, or after the process died)."""
    with _lock:
        process = _processes.get(role)
        if process is None or process.process.poll() is not None or process.owner != os.getpid():
            process = _processes[role] = _Festival(timing=role == "timing")
        return process


def prestart(speech: bool = True) -> None:
    """Start the resident processes now, without waiting for them to load (about a quarter of a
    second each, on the other core), so that the first sentence does not wait for them: the
    timing process (phones, timed or not), and with ``speech`` the one that speaks (not needed
    where a voice speaks with its own acoustic streams). Does nothing where festival is not
    installed: the first request says so."""
    if available():
        for role in ("timing", "speech") if speech else ("timing",):
            _resident(role)


def _cached(key: tuple) -> SpeechResult | None:
    with _lock:
        if key in _recent:
            _recent.move_to_end(key)
            return _recent[key]
    return None


def _remember(key: tuple, result: SpeechResult) -> None:
    with _lock:
        _recent[key] = result
        while len(_recent) > RECENT:
            _recent.popitem(last=False)


def _check_request(text: str, speed: float) -> str:
    if not text or not text.strip():
        raise UsageError("the text is empty: give a sentence to speak")
    if not 0.5 <= speed <= 2:  # NaN fails this too
        raise ValueError(f"speed={speed} must be within [0.5, 2]")
    return " ".join(text.split())


def _request(role: str, text: str, speed: float, style: HtsStyle) -> tuple[int, int, list[list[str]], np.ndarray]:
    """(samples at 22050 Hz, the wave's own rate, segments, wave) from the process for ``role``."""
    process = _resident(role)
    with process.lock:
        audio, rate, segments = process.synthesise(text, speed, style)
    n_samples = resampled_length(len(audio), rate, SAMPLE_RATE)
    return n_samples, rate, segments, audio


def _pronounceable(phones: list[Phone], text: str) -> list[Phone]:
    if not any(p.name != "_" for p in phones):
        raise UsageError(f"nothing in {text[:40]!r} can be pronounced: give words, not only symbols")
    return phones


def speak(text: str, *, speed: float = 1.0, style: HtsStyle | None = None) -> SpeechResult:
    """Synthesise ``text`` with festival's HMM voice.

    Parameters
    ----------
    text : str
        English text; must contain something pronounceable.
    speed : float
        Speaking rate relative to the voice's own (0.5-2; the HMM engine scales its state durations).
    style : HtsStyle, optional
        F0 level and range and spectral tilt, applied to the voice's model (``htsvoice``).

    Returns
    -------
    SpeechResult
        16-bit mono audio at 22050 Hz and the phones covering it, named as espeak-ng names them.
    """
    text = _check_request(text, speed)
    style = (style or HtsStyle()).rounded()
    key = (text, round(float(speed), 4), style)
    cached = _cached(key)
    if cached is not None:
        return cached
    _, rate, segments, audio = _request("speech", text, speed, style)
    audio = band_limited_resample(audio, rate, SAMPLE_RATE)
    phones = _pronounceable(_phones(segments, len(audio)), text)
    audio.flags.writeable = False  # shared by every caller that asks for the same speech
    result = SpeechResult(audio, SAMPLE_RATE, phones)
    _remember(key, result)
    return result


def timing(text: str, *, speed: float = 1.0) -> SpeechResult:
    """The phones ``speak`` gives ``text`` at ``speed``, without its speech.

    Returns
    -------
    SpeechResult
        Silence (zeros) as long as ``speak``'s audio, and the same phones to the sample; the
        style changes the voice's pitch and spectrum, never its timing, so none is asked for.
    """
    text = _check_request(text, speed)
    key = ("timing", text, round(float(speed), 4))
    cached = _cached(key)
    if cached is not None:
        return cached
    n_samples, _, segments, _ = _request("timing", text, speed, HtsStyle())
    silence = np.zeros(n_samples, np.int16)
    silence.flags.writeable = False
    result = SpeechResult(silence, SAMPLE_RATE, _pronounceable(_phones(segments, n_samples), text))
    _remember(key, result)
    return result


# The nominal length of each phone that ``phones`` gives: its phones carry no timing of their own.
NOMINAL_PHONE_SECONDS = 0.1


def phones(text: str) -> SpeechResult:
    """The phones ``speak`` gives ``text``, from festival's front end alone, without their timing.

    For speech that a voice's own duration model times (``say`` with the voice's own speech):
    festival's text analysis takes a fifth of the timing voice's time (0.02 against 0.09 s for an
    11-second sentence), as it leaves out the HMM engine's duration trees.

    Returns
    -------
    SpeechResult
        The same phones, words and stress as ``speak`` at any speed, each ``NOMINAL_PHONE_SECONDS``
        long, and silence as long as they are.
    """
    text = _check_request(text, 1.0)
    key = ("phones", text)
    cached = _cached(key)
    if cached is not None:
        return cached
    process = _resident("timing")
    with process.lock:
        segments = process.segments(text)
    step = int(round(NOMINAL_PHONE_SECONDS * SAMPLE_RATE))
    timed = [[name, str((i + 1) * step / SAMPLE_RATE), *rest] for i, (name, _, *rest) in enumerate(segments)]
    n_samples = len(segments) * step
    silence = np.zeros(n_samples, np.int16)
    silence.flags.writeable = False
    result = SpeechResult(silence, SAMPLE_RATE, _pronounceable(_phones(timed, n_samples), text))
    _remember(key, result)
    return result


def resampled_length(n_samples: int, rate: int, target: int) -> int:
    """Samples that ``n_samples`` at ``rate`` become at ``target``: ceil(n * target / rate)."""
    return -(-n_samples * target // rate)


def band_limited_resample(audio: np.ndarray, rate: int, target: int) -> np.ndarray:
    """``audio`` (ndarray of shape (n,), int16) at ``target`` Hz instead of ``rate``, by cutting or
    padding its spectrum (ideal band limiting; an utterance starts and ends in silence, so the
    transform's periodic ends do not show).

    numpy's FFT rather than scipy's polyphase filter: importing ``scipy.signal`` takes over half a
    second, and it would happen in the thread that speaks while ``say`` renders, taking the
    interpreter's lock from the renderer.

    Returns
    -------
    ndarray of shape (resampled_length(n, rate, target),), int16
    """
    n_out = resampled_length(len(audio), rate, target)
    spectrum = np.fft.rfft(audio.astype(np.float64))
    bins = n_out // 2 + 1
    kept = np.zeros(bins, complex)
    kept[: min(bins, len(spectrum))] = spectrum[:bins]
    if n_out % 2 == 0 and bins <= len(spectrum):
        kept[-1] = 0  # the new Nyquist frequency: no real signal can carry a phase there
    resampled = np.fft.irfft(kept, n_out) * (n_out / max(len(audio), 1))
    return np.clip(np.round(resampled), -32768, 32767).astype(np.int16)


def _phones(segments: list[list[str]], n_samples: int) -> list[Phone]:
    """Contiguous phones in samples from festival's (name, end, stress, pos_in_syl, syl_in_word) rows."""
    phones: list[Phone] = []
    start, word = 0, -1
    for name, end, stress, pos_in_syllable, syllable_in_word in segments:
        stop = min(int(round(float(end) * SAMPLE_RATE)), n_samples)
        mapped = PHONE_MAP.get(name, name)
        if name == "pau":
            mapped = "_"
        else:
            if pos_in_syllable == "0" and syllable_in_word == "0":
                word += 1
            if name in VOWELS and stress == "1":
                mapped = "'" + mapped
        if stop > start:
            phones.append(Phone(mapped, start, stop, max(word, 0) if mapped != "_" else word))
            start = stop
    if start < n_samples:
        phones.append(Phone("_", start, n_samples, word))
    return merge_pauses(phones)
