"""espeak-ng through ctypes: speech audio and sample-accurate phone events.

The library comes from the ``espeakng-loader`` wheel (libespeak-ng 1.52 with its data), so no
system package is needed. It is initialised once per process in synchronous mode with phoneme
events on; every call to :func:`speak` then collects the audio chunks and the
``espeakEVENT_PHONEME`` events that the synthesis callback receives.

espeak-ng's wave generator carries state from one utterance to the next (glottal phase, pitch
flutter), which neither re-initialising nor reseeding resets: the same text gives a few samples
more or less depending on what was said before. So that one text always gives one waveform, each
utterance is synthesised in a forked child of the process, which inherits the freshly initialised,
never-used engine, and sends the result back through a pipe. Calls are serialised with a lock.
"""

from __future__ import annotations

import ctypes
import json
import os
import struct
import threading
from dataclasses import dataclass

import numpy as np

from synthesis.errors import UsageError

# speak_lib.h
AUDIO_OUTPUT_SYNCHRONOUS = 2
INITIALIZE_PHONEME_EVENTS = 0x0001
POS_CHARACTER = 1
CHARS_UTF8 = 1
ENDPAUSE = 0x1000
EVENT_LIST_TERMINATED = 0
EVENT_WORD = 1
EVENT_END = 5
EVENT_MSG_TERMINATED = 6
EVENT_PHONEME = 7
PARAM_RATE, PARAM_VOLUME, PARAM_PITCH, PARAM_RANGE, PARAM_WORDGAP = 1, 2, 3, 4, 7


class _EventId(ctypes.Union):
    _fields_ = [("number", ctypes.c_int), ("name", ctypes.c_char_p), ("string", ctypes.c_char * 8)]


class _Event(ctypes.Structure):
    _fields_ = [
        ("type", ctypes.c_int),
        ("unique_identifier", ctypes.c_uint),
        ("text_position", ctypes.c_int),
        ("length", ctypes.c_int),
        ("audio_position", ctypes.c_int),
        ("sample", ctypes.c_int),
        ("user_data", ctypes.c_void_p),
        ("id", _EventId),
    ]


_CALLBACK = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.POINTER(ctypes.c_short), ctypes.c_int, ctypes.POINTER(_Event))


@dataclass(frozen=True)
class Prosody:
    """espeak-ng's prosody controls, in its own units.

    rate: words per minute (80-450); pitch: base pitch 0-100 (50 normal); range: pitch range 0-100
    (50 normal, 0 monotone); volume: 0-200 (100 normal); word_gap: pause between words in 10 ms.
    """

    rate: int = 165
    pitch: int = 50
    range: int = 50
    volume: int = 100
    word_gap: int = 0

    def __post_init__(self):
        limits = {
            "rate": (80, 450),
            "pitch": (0, 100),
            "range": (0, 100),
            "volume": (0, 200),
            "word_gap": (0, 100),
        }
        for name, (low, high) in limits.items():
            value = getattr(self, name)
            if not low <= value <= high:
                raise ValueError(f"{name}={value} must be within [{low}, {high}]")


@dataclass(frozen=True)
class Phone:
    """One phone of espeak-ng's output: its name and its span in samples."""

    name: str
    start: int
    end: int
    word_index: int


@dataclass(frozen=True)
class SpeechResult:
    """Synthesised speech.

    Attributes
    ----------
    audio : ndarray of shape (n_samples,), int16
    sample_rate : int
    phones : list of Phone
        Contiguous, covering the whole audio from 0 to n_samples; pauses are ``"_"``.
    """

    audio: np.ndarray
    sample_rate: int
    phones: list[Phone]

    @property
    def duration(self) -> float:
        return len(self.audio) / self.sample_rate


class _Engine:
    """The process-wide espeak-ng instance."""

    def __init__(self):
        import espeakng_loader

        self.lib = ctypes.CDLL(espeakng_loader.get_library_path())
        data_path = espeakng_loader.get_data_path()
        # espeak_Initialize wants the directory that *contains* espeak-ng-data.
        parent = str(data_path).rsplit("/espeak-ng-data", 1)[0]
        self.lib.espeak_Initialize.restype = ctypes.c_int
        rate = self.lib.espeak_Initialize(AUDIO_OUTPUT_SYNCHRONOUS, 100, parent.encode(), INITIALIZE_PHONEME_EVENTS)
        if rate <= 0:
            raise RuntimeError(f"espeak-ng failed to initialise with data at {data_path}")
        self.sample_rate = rate
        self._chunks: list[np.ndarray] = []
        self._events: list[tuple[int, int, str, int]] = []
        self._callback = _CALLBACK(self._on_audio)  # kept alive: espeak-ng holds the pointer
        self.lib.espeak_SetSynthCallback(self._callback)
        self.lib.espeak_SetVoiceByName.argtypes = [ctypes.c_char_p]
        self.lib.espeak_Synth.argtypes = [
            ctypes.c_char_p,
            ctypes.c_size_t,
            ctypes.c_uint,
            ctypes.c_int,
            ctypes.c_uint,
            ctypes.c_uint,
            ctypes.c_void_p,
            ctypes.c_void_p,
        ]
        self.lib.espeak_Synth.restype = ctypes.c_int
        self.voice = None

    def _on_audio(self, wav, n_samples, events):
        offset = sum(len(c) for c in self._chunks)
        if wav and n_samples > 0:
            self._chunks.append(np.ctypeslib.as_array(wav, shape=(n_samples,)).copy())
        index = 0
        while events[index].type != EVENT_LIST_TERMINATED:
            event = events[index]
            if event.type in (EVENT_PHONEME, EVENT_WORD, EVENT_END):
                name = event.id.string.decode("utf-8", "replace") if event.type == EVENT_PHONEME else ""
                # audio_position is in ms from the start of the message: convert to samples, and keep
                # the sample offset of the chunk as a floor so events never precede their audio.
                position = max(round(event.audio_position * self.sample_rate / 1000), 0)
                self._events.append((event.type, position, name, offset))
            index += 1
        return 0

    def synthesise(self, text: str, voice: str, prosody: Prosody) -> SpeechResult:
        if voice != self.voice:
            if self.lib.espeak_SetVoiceByName(voice.encode()) != 0:
                raise UsageError(f"espeak-ng has no voice {voice!r}: try 'en-us' or 'en'")
            self.voice = voice
        for parameter, value in (
            (PARAM_RATE, prosody.rate),
            (PARAM_PITCH, prosody.pitch),
            (PARAM_RANGE, prosody.range),
            (PARAM_VOLUME, prosody.volume),
            (PARAM_WORDGAP, prosody.word_gap),
        ):
            self.lib.espeak_SetParameter(parameter, int(value), 0)
        self._chunks, self._events = [], []
        encoded = text.encode("utf-8") + b"\0"
        status = self.lib.espeak_Synth(encoded, len(encoded), 0, POS_CHARACTER, 0, CHARS_UTF8, None, None)
        if status != 0:
            raise RuntimeError(f"espeak_Synth failed with status {status}")
        audio = np.concatenate(self._chunks) if self._chunks else np.zeros(0, np.int16)
        return SpeechResult(audio.astype(np.int16), self.sample_rate, _phones(self._events, len(audio)))


def _phones(events: list[tuple[int, int, str, int]], n_samples: int) -> list[Phone]:
    """Turn phoneme events (onsets) into contiguous phone spans; gaps become pauses."""
    onsets: list[tuple[int, str, int]] = []
    word = -1
    for kind, position, name, _ in events:
        if kind == EVENT_WORD:
            word += 1
        elif kind == EVENT_PHONEME and name:
            onsets.append((min(position, n_samples), name, max(word, 0)))
        elif kind == EVENT_END:
            onsets.append((min(position, n_samples), "_", max(word, 0)))
    onsets.sort(key=lambda item: item[0])
    phones: list[Phone] = []
    cursor = 0
    for index, (start, name, word_index) in enumerate(onsets):
        end = onsets[index + 1][0] if index + 1 < len(onsets) else n_samples
        if start > cursor:
            phones.append(Phone("_", cursor, start, word_index))
        if end > start:
            phones.append(Phone(name, start, end, word_index))
        cursor = max(cursor, end)
    if cursor < n_samples:
        phones.append(Phone("_", cursor, n_samples, word))
    return merge_pauses(phones)


def merge_pauses(phones: list[Phone]) -> list[Phone]:
    """Adjacent pauses become one, with the first one's start and word."""
    merged: list[Phone] = []
    for phone in phones:
        if merged and phone.name == "_" and merged[-1].name == "_":
            last = merged.pop()
            phone = Phone("_", last.start, phone.end, last.word_index)
        merged.append(phone)
    return merged


_engine: _Engine | None = None
_lock = threading.Lock()
_HEADER = struct.Struct("<Q")


def _read_exactly(fd: int, n: int) -> bytes:
    chunks, remaining = [], n
    while remaining:
        chunk = os.read(fd, min(remaining, 1 << 20))
        if not chunk:
            raise RuntimeError("the espeak-ng child process ended before sending its result")
        chunks.append(chunk)
        remaining -= len(chunk)
    return b"".join(chunks)


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view) :]


def _synthesise_in_child(engine: _Engine, text: str, voice: str, prosody: Prosody) -> SpeechResult:
    """Run one synthesis in a forked child so that the parent's engine never changes state."""
    read_fd, write_fd = os.pipe()
    pid = os.fork()
    if pid == 0:  # child: synthesise, report, exit without running the parent's clean-up
        status = 0
        try:
            os.close(read_fd)
            try:
                result = engine.synthesise(text, voice, prosody)
                meta = {
                    "rate": result.sample_rate,
                    "phones": [[p.name, p.start, p.end, p.word_index] for p in result.phones],
                }
                audio = result.audio.tobytes()
            except UsageError as error:
                meta, audio = {"usage_error": str(error)}, b""
            except Exception as error:  # reported to the parent, which raises it
                meta, audio = {"error": f"{type(error).__name__}: {error}"}, b""
            header = json.dumps(meta).encode()
            _write_all(write_fd, _HEADER.pack(len(header)) + header + _HEADER.pack(len(audio)) + audio)
        except BaseException:
            status = 1
        finally:
            os._exit(status)
    os.close(write_fd)
    try:
        header = _read_exactly(read_fd, _read_size(read_fd))
        meta = json.loads(header)
        audio = np.frombuffer(_read_exactly(read_fd, _read_size(read_fd)), np.int16).copy()
    finally:
        os.close(read_fd)
        os.waitpid(pid, 0)
    if "usage_error" in meta:
        raise UsageError(meta["usage_error"])
    if "error" in meta:
        raise RuntimeError(f"espeak-ng failed: {meta['error']}")
    phones = [Phone(name, start, end, word) for name, start, end, word in meta["phones"]]
    return SpeechResult(audio, meta["rate"], phones)


def _read_size(fd: int) -> int:
    return _HEADER.unpack(_read_exactly(fd, _HEADER.size))[0]


def speak(text: str, *, prosody: Prosody | None = None, voice: str = "en-us") -> SpeechResult:
    """Synthesise ``text`` with espeak-ng.

    Parameters
    ----------
    text : str
        UTF-8 text; must contain something pronounceable.
    prosody : Prosody, optional
        Rate, pitch, range, volume and word gap; espeak-ng's defaults when omitted.
    voice : str
        An espeak-ng voice name.

    Returns
    -------
    SpeechResult
        16-bit mono audio at espeak-ng's sample rate (22050 Hz) and the phones covering it.
    """
    global _engine
    if not text or not text.strip():
        raise UsageError("the text is empty: give a sentence to speak")
    with _lock:
        if _engine is None:
            _engine = _Engine()
        if hasattr(os, "fork"):
            result = _synthesise_in_child(_engine, text, voice, prosody or Prosody())
        else:  # no fork (not Linux/macOS): in-process, and only deterministic per process history
            result = _engine.synthesise(text, voice, prosody or Prosody())
    if not any(p.name != "_" for p in result.phones):
        raise UsageError(f"nothing in {text[:40]!r} can be pronounced: give words, not only symbols")
    return result
