"""Voices: an AAM plus CAT-HMMs of its parameters and of state durations; and the Synthesizer that
turns text and expression weights into video with speech.

A voice is a directory: ``voice.json`` (format, version, inventory, training facts), ``aam.npz``
(the face model) and ``cat.npz`` (trees, cluster means, variances, weights, from version 2 the
global-variance model, and from version 3 the acoustic streams of speech with theirs). No pickle
anywhere. docs/synthesis.md (Voices) describes the files.
"""

from __future__ import annotations

import json
import os
import zipfile
from collections.abc import Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path

import numpy as np

from synthesis import EMOTIONS, __version__
from synthesis.aam import AAM, load_model, save_model
from synthesis.errors import ArgumentError, ModelFileError, UsageError
from synthesis.files import check_format, check_new_directory, staged_directory
from synthesis.hmm.acoustic import GV_STREAMS, STREAMS, SpeechModel
from synthesis.hmm.cat import CATStream
from synthesis.hmm.features import MODEL_RATE, to_video_rate
from synthesis.hmm.gv import GlobalVariance
from synthesis.hmm.tree import Tree
from synthesis.lip_closure import keep_closures
from synthesis.progress import Progress
from synthesis.speech_worker import SpeechWorker

VOICE_FORMAT = "vtts-voice"
# 2: the AAM stream's global-variance model (version 1 voices load without it)
# 3: the acoustic streams (versions 1 and 2 load as video-only voices, which speak with an engine)
VOICE_VERSION = 3
LEAD_IN = 0.2
ENGINES = ("model", "festival", "espeak")


@dataclass
class Voice:
    aam: AAM
    stream: CATStream
    duration: CATStream
    inventory: tuple[str, ...]
    fps: float
    info: dict = field(default_factory=dict)
    gv: GlobalVariance | None = None  # of the AAM stream; None for a voice from before version 2
    speech: SpeechModel | None = None  # the acoustic streams; None for a video-only voice
    directory: Path | None = None  # where it was loaded from or saved to; None for one only in memory


def _stream_arrays(stream: CATStream, prefix: str) -> tuple[dict, dict]:
    arrays = {f"{prefix}_weights": stream.weights_}
    for s in range(stream.n_states):
        arrays[f"{prefix}_s{s}_variances"] = stream.variances_[s]
        for k in range(stream.n_clusters):
            arrays.update(stream.trees_[s][k].as_arrays(f"{prefix}_s{s}_c{k}"))
            arrays[f"{prefix}_s{s}_c{k}_means"] = stream.means_[s][k]
    meta = {
        "n_states": stream.n_states,
        "n_emotions": stream.n_emotions,
        "log_likelihood": stream.log_likelihood_,
    }
    return arrays, meta


def _stream_from(arrays: dict, meta: dict, prefix: str) -> CATStream:
    stream = CATStream(meta["n_states"], meta["n_emotions"])
    stream.weights_ = arrays[f"{prefix}_weights"]
    stream.log_likelihood_ = meta["log_likelihood"]
    stream.trees_, stream.means_, stream.variances_ = [], [], []
    for s in range(stream.n_states):
        stream.variances_.append(arrays[f"{prefix}_s{s}_variances"])
        stream.trees_.append([Tree.from_arrays(arrays, f"{prefix}_s{s}_c{k}") for k in range(stream.n_clusters)])
        stream.means_.append([arrays[f"{prefix}_s{s}_c{k}_means"] for k in range(stream.n_clusters)])
    return stream


def save_voice(voice: Voice, directory: Path) -> None:
    """Write a voice directory atomically (a temporary directory beside it, then a rename); the
    voice then knows it as its ``directory``."""
    with staged_directory(Path(directory)) as temporary:
        save_model(voice.aam, temporary / "aam.npz")
        stream_arrays, stream_meta = _stream_arrays(voice.stream, "aam")
        duration_arrays, duration_meta = _stream_arrays(voice.duration, "dur")
        gv_arrays = {}
        if voice.gv is not None:
            gv_arrays = _gv_arrays(voice.gv, "gv")
        speech_arrays, speech_meta = {}, None
        if voice.speech is not None:
            speech_meta = {"streams": {}, "gv": sorted(voice.speech.gv)}
            for name, stream in voice.speech.streams.items():
                arrays, speech_meta["streams"][name] = _stream_arrays(stream, name)
                speech_arrays.update(arrays)
            for name, model in voice.speech.gv.items():
                speech_arrays.update(_gv_arrays(model, f"{name}_gv"))
            speech_meta.update(_speech_layout())
        np.savez(temporary / "cat.npz", **stream_arrays, **duration_arrays, **gv_arrays, **speech_arrays)
        meta = {
            "format": VOICE_FORMAT,
            "version": VOICE_VERSION,
            "written_by": f"synthesis {__version__}",
            "emotions": list(EMOTIONS),
            "inventory": list(voice.inventory),
            "fps": voice.fps,
            "model_rate": MODEL_RATE,
            "stream": stream_meta,
            "duration": duration_meta,
            "gv": voice.gv is not None,
            "speech": speech_meta,
            "info": voice.info,
        }
        (temporary / "voice.json").write_text(json.dumps(meta, indent=1) + "\n")
    voice.directory = Path(directory)


def _gv_arrays(model: GlobalVariance, prefix: str) -> dict[str, np.ndarray]:
    arrays = {f"{prefix}_cluster_log_means": model.cluster_log_means, f"{prefix}_log_variances": model.log_variances}
    if model.whole_utterance is not None:
        arrays[f"{prefix}_whole_utterance"] = model.whole_utterance
    return arrays


def _gv_from(arrays: dict, prefix: str) -> GlobalVariance:
    # A voice from before the whole-utterance dimensions has none: all over the speech frames.
    whole = arrays.get(f"{prefix}_whole_utterance")
    return GlobalVariance(
        arrays[f"{prefix}_cluster_log_means"],
        arrays[f"{prefix}_log_variances"],
        None if whole is None else np.asarray(whole, bool),
    )


def _speech_layout() -> dict:
    """What the acoustic streams' dimensions mean: a voice from another layout is refused."""
    from synthesis.acoustics.world import BAND_EDGES, MCEP_ORDER, SAMPLE_RATE

    return {"sample_rate": SAMPLE_RATE, "mcep_order": MCEP_ORDER, "band_edges": list(BAND_EDGES)}


def _speech_from(arrays: dict, meta: dict, source: Path) -> SpeechModel:
    streams = {name: _stream_from(arrays, meta["streams"][name], name) for name in STREAMS}
    gv = {name: _gv_from(arrays, f"{name}_gv") for name in meta["gv"]}
    expected = {"mcep": 3 * meta["mcep_order"], "lf0": 3, "vuv": 1, "bap": 3 * (len(meta["band_edges"]) - 1)}
    for name, stream in streams.items():
        if stream.means_[0][0].shape[1] != expected[name]:
            raise ModelFileError(f"{source}: its {name} stream has the wrong number of dimensions: retrain the voice")
    for name, model in gv.items():
        dims = expected[name] // 3
        if model.cluster_log_means.shape != (streams[name].n_clusters, dims) or model.log_variances.shape != (dims,):
            raise ModelFileError(f"{source}: the {name} stream's GV model does not fit it: retrain the voice")
    return SpeechModel(streams, gv)


def load_voice(directory: Path) -> Voice:
    directory = Path(directory)
    meta_path = directory / "voice.json"
    if not meta_path.is_file():
        raise UsageError(f"{str(directory)!r} is not a voice: it has no voice.json (train one with train)")
    try:
        meta = json.loads(meta_path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise ModelFileError(f"{meta_path} is damaged ({error}): retrain the voice") from error
    check_format(
        meta,
        source=meta_path,
        expected=VOICE_FORMAT,
        versions={1, 2, VOICE_VERSION},
        what="a voice",
        remedy="retrain the voice",
    )
    check_voice_meta(meta, meta_path)
    aam = load_model(directory / "aam.npz")
    try:
        with np.load(directory / "cat.npz", allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
        stream = _stream_from(arrays, meta["stream"], "aam")
        duration = _stream_from(arrays, meta["duration"], "dur")
        gv = _gv_from(arrays, "gv") if meta.get("gv") else None
        speech = _speech_from(arrays, meta["speech"], directory / "cat.npz") if meta.get("speech") else None
    except (OSError, zipfile.BadZipFile, KeyError, ValueError, TypeError) as error:
        raise ModelFileError(
            f"{directory / 'cat.npz'} is damaged or incomplete ({error}): retrain the voice"
        ) from error
    if stream.means_[0][0].shape[1] != 2 * aam.n_modes:
        raise ModelFileError(
            f"{directory}: the HMMs model {stream.means_[0][0].shape[1] // 2} parameters but the AAM has {aam.n_modes}"
        )
    if gv is not None and (
        gv.cluster_log_means.shape != (stream.n_clusters, aam.n_modes)
        or gv.log_variances.shape != (aam.n_modes,)
        or (gv.whole_utterance is not None and gv.whole_utterance.shape != (aam.n_modes,))
        or not (np.all(np.isfinite(gv.cluster_log_means)) and np.all(gv.log_variances > 0))
    ):
        raise ModelFileError(f"{directory / 'cat.npz'}: its global-variance model does not fit the voice: retrain it")
    info = dict(meta.get("info") or {})
    return Voice(aam, stream, duration, tuple(meta["inventory"]), float(meta["fps"]), info, gv, speech, directory)


def check_voice_meta(meta: dict, source: Path) -> None:
    """Refuse a voice.json whose fields are missing or of the wrong type or range, naming the field."""
    from synthesis.fields import FieldChecker

    check = FieldChecker(source, "retrain the voice")
    if check.strings(meta, "emotions") != list(EMOTIONS) or check.get(meta, "model_rate", (int, float)) != MODEL_RATE:
        raise check.fail("emotions/model_rate", "are of a voice trained for other emotions or another frame rate")
    if not check.strings(meta, "inventory"):
        raise check.fail("inventory", "is empty")
    check.number(meta, "fps", 1, 120)
    for name in ("stream", "duration"):
        stream = check.mapping(check.get(meta, name, dict), name)
        check.number(stream, "n_states", 1, 20, f"{name}.", integer=True)
        check.number(stream, "n_emotions", len(EMOTIONS), len(EMOTIONS), f"{name}.", integer=True)
        check.get(stream, "log_likelihood", list, f"{name}.")  # per training round
    check.get(meta, "info", dict, optional=True)
    # Whether cat.npz holds a GV model: every voice from version 2 says so; version 1 had none.
    check.get(meta, "gv", bool, optional=meta.get("version") == 1)
    # The acoustic streams: a mapping from version 3 (null for a video-only voice); none before.
    speech = check.get(meta, "speech", dict, optional=True)
    if meta.get("version", 0) >= 3 and "speech" not in meta:
        raise check.fail("speech", "is missing (null for a voice without speech streams)")
    if speech is not None:
        streams = check.mapping(check.get(speech, "streams", dict, "speech."), "speech.streams")
        for name in STREAMS:
            stream = check.mapping(check.get(streams, name, dict, "speech.streams."), f"speech.streams.{name}")
            check.number(stream, "n_states", 1, 20, f"speech.streams.{name}.", integer=True)
            check.number(stream, "n_emotions", len(EMOTIONS), len(EMOTIONS), f"speech.streams.{name}.", integer=True)
            check.get(stream, "log_likelihood", list, f"speech.streams.{name}.")
        gv_names = check.strings(speech, "gv", "speech.")
        if not set(gv_names) <= set(GV_STREAMS):
            raise check.fail("speech.gv", f"names streams without a GV model (only {', '.join(GV_STREAMS)} have one)")
        layout = _speech_layout()
        if (
            check.get(speech, "sample_rate", int, "speech.") != layout["sample_rate"]
            or check.get(speech, "mcep_order", int, "speech.") != layout["mcep_order"]
            or check.get(speech, "band_edges", list, "speech.") != layout["band_edges"]
        ):
            raise check.fail("speech", "is of another vocoder layout (sample rate, mel-cepstrum order or bands)")


@dataclass
class Synthesis:
    """One synthesised clip: parameters per video frame, the audio, and the frames on demand.

    ``audio_source`` is the audio, or a future of it while the voice is still speaking (festival's
    HMM voice speaks on the other core while the frames are rendered); ``audio`` waits for it.
    """

    params: np.ndarray  # (n_frames, n_modes)
    audio_source: np.ndarray | Future  # (n_samples,) int16, n_frames / fps seconds
    sample_rate: int
    fps: float
    phones: list
    size: int
    aam: AAM

    @property
    def audio(self) -> np.ndarray:
        """ndarray of shape (n_samples,), int16: the clip's audio, once the voice has spoken it."""
        if isinstance(self.audio_source, Future):
            self.audio_source = self.audio_source.result()
        return self.audio_source

    @property
    def audio_pending(self) -> bool:
        """Whether the voice is still speaking (``audio`` would wait)."""
        return isinstance(self.audio_source, Future) and not self.audio_source.done()

    @property
    def n_frames(self) -> int:
        return len(self.params)

    def frames(self) -> Iterator[np.ndarray]:
        """Rendered frames in order, one at a time (a clip never has to fit in memory)."""
        yield from self.aam.render_frames(self.params, self.size)

    def landmarks(self) -> np.ndarray:
        """Model-frame landmarks of every frame: (n_frames, V, 2)."""
        return np.stack([self.aam.decode(p)[0] for p in self.params])


class Synthesizer:
    """Load a voice once; synthesise many clips.

    Parameters
    ----------
    voice : Voice or path to a voice directory
    """

    def __init__(self, voice: Voice | Path | str):
        self.voice = voice if isinstance(voice, Voice) else load_voice(Path(voice))
        # The voice's own speech is generated in a process of its own, started with the first clip.
        self.speech_worker = SpeechWorker(self.voice.speech) if self.voice.speech is not None else None
        if front_end(self.voice) == "festival":
            from synthesis.frontend import festival

            # festival loads while the first sentence is analysed; a voice with its own speech asks
            # it for phones only
            festival.prestart(speech=self.voice.speech is None)

    def speaker(self, vector: np.ndarray, engine: str):
        """The sentence-to-speech function of ``engine`` in the expression ``vector``: festival's
        voice with the emotion's delivery, or ``None`` (espeak-ng with ``prosody_for``)."""
        if engine != "festival":
            return None
        from synthesis.actor.speech import actor_speech

        return lambda sentence: actor_speech(sentence, vector, "festival")

    def timer(self, vector: np.ndarray, timed: bool = True):
        """The sentence-to-phones function of this voice's front end that returns silence in
        place of speech, or ``None`` when the front end is quick enough to speak (espeak-ng).

        ``timed``: the phones with festival's timing (its timing voice, a fifth of the time of its
        speech); otherwise untimed, from its text analysis alone (a fifth again), for phones that
        the voice's own duration model times.
        """
        if front_end(self.voice) != "festival":
            return None
        from synthesis.actor.speech import actor_phones, actor_timing

        if not timed:
            return actor_phones
        return lambda sentence: actor_timing(sentence, vector)

    def synthesize(
        self,
        text: str,
        weights: dict[str, float] | np.ndarray,
        *,
        durations: str = "audio",
        speech: bool = True,
        gv: bool = True,
        engine: str | None = None,
        fps: float | None = None,
        size: int | None = None,
    ) -> Synthesis:
        """Parameters and speech for ``text`` in the expression ``weights``.

        Parameters
        ----------
        weights : dict of emotion name to weight, or ndarray of shape (6,)
        durations : {"audio", "model", "front-end"}
            Phone durations from the speech (the voice's duration model for its own speech, festival's
            or espeak-ng's for theirs; lips and audio agree); from the voice's duration model
            whatever speaks (asked for explicitly: video timed this way with an engine's speech is
            not the AV clip's picture); or from the front end's timing whoever speaks (festival's or
            espeak-ng's phone times, the timing the default actor's recordings have, so that the
            voice's own speech of a corpus sentence lasts as long as its recording: the study
            stimuli's timing, ``evalsite.studies.jobs``). Face and speech share the phones' and
            states' durations in every case.
        speech : bool
            Whether the clip has sound. ``False`` keeps the speech's timing (with
            ``durations="audio"``) but leaves the audio silent, so a video-only stimulus is frame for
            frame the picture of its AV counterpart, and no engine is run for it.
        gv : bool
            Generate with the voice's global-variance models, when it has them (the lips' closures
            kept, ``synthesis.lip_closure``); ``False`` is plain MLPG, smoother than the recordings.
        engine : {"model", "festival", "espeak"}, optional
            Who speaks: the voice's own acoustic streams (``"model"``, the default for a voice that has
            them), festival's HMM voice with the emotion's delivery (the default actor's recording
            voice, the default for its video-only voices) or espeak-ng with the emotion's prosody.
        """
        from synthesis.actor.expression import prosody_for
        from synthesis.frontend.analysis import analyse
        from synthesis.hmm.generation import (
            expression_lambda,
            generate_trajectory,
            phone_frames_from_times,
            plan_states,
        )

        vector = expression_vector(weights)
        if durations not in ("audio", "model", "front-end"):
            raise UsageError(f"durations={durations!r} must be 'audio', 'model' or 'front-end'")
        voice = self.voice
        engine = check_engine(voice, engine)
        check_trained(voice, vector)
        lam = expression_lambda(vector, voice.stream.weights_)
        prosody, speaker = prosody_for(vector), self.speaker(vector, engine)
        by_model = durations == "model" or (engine == "model" and durations == "audio")
        timer = self.timer(vector, timed=not by_model) if engine == "model" or speaker is not None else None
        # Festival's voice takes most of the time from text to clip: its timing voice gives the
        # phones first, and the voice speaks in the background while the face is generated and
        # rendered (video without audio does not wait for it at all). The model's own speech needs
        # only the phones and their contexts.
        utterance = analyse(text, prosody, lead_in=LEAD_IN, speak=timer or speaker)
        spoken = None
        if speaker is not None and timer is not None and durations != "model" and speech:
            spoken = _background().submit(analyse, text, prosody, lead_in=LEAD_IN, speak=speaker)
        frames = None if by_model else phone_frames_from_times(utterance.phones, utterance.duration)
        asked = voice.stream.asked_questions()
        if engine == "model":
            asked = np.union1d(asked, voice.speech.asked_questions())
        plan = plan_states(voice.duration, voice.inventory, utterance.contexts, frames, lam, asked)
        fps = fps or voice.fps
        # With an engine's timings the clip covers the whole speech, in whole frames, as a recording
        # of it does (record-corpus): rounding to model frames first could drop the last video frame,
        # and a clip one frame shorter than the recording of its sentence told the systems apart.
        seconds = sum(plan.phone_frames) / MODEL_RATE if by_model else utterance.duration
        n_frames = max(int(np.ceil(seconds * fps - 1e-9)), 1)
        size = size or int(voice.aam.backdrop_.shape[0])
        model_speech = None
        if engine == "model":
            # The speech needs only the plan: the worker starts on it now, on the other core, while
            # the face's trajectory is generated here (before, that core idled until it was).
            model_speech = self._model_speech(plan, utterance.phones, lam, gv, speech, n_frames / fps)
        static, _ = generate_trajectory(
            voice.stream,
            voice.duration,
            voice.inventory,
            utterance.contexts,
            None,
            lam,
            voice.gv if gv else None,
            partial(keep_closures, voice.aam),
            plan,
        )
        params = to_video_rate(static, fps, n_frames) * voice.aam.mode_sd_
        if model_speech is not None:
            audio, sample_rate, phones = model_speech
            return Synthesis(params, audio, sample_rate, fps, phones, size, voice.aam)
        total = int(round(n_frames / fps * utterance.sample_rate))
        if spoken is not None:
            # Queued behind the speech on the same worker, so it only waits for a finished future.
            audio = _background().submit(lambda: _clip_audio(spoken.result(), total, utterance.phones))
        else:
            audible = durations != "model" and speech
            audio = _clip_audio(utterance if audible else None, total, utterance.phones)
        return Synthesis(params, audio, utterance.sample_rate, fps, utterance.phones, size, voice.aam)

    def _model_speech(self, plan, spoken_phones, lam, gv: bool, speech: bool, seconds: float):
        """The voice's own speech on the face's plan, started in the worker process
        (``synthesis.speech_worker``): (a future of the audio, or silence; its sample rate; the
        phones timed by the plan)."""
        from synthesis.acoustics.world import SAMPLE_RATE
        from synthesis.frontend.labels import TimedPhone

        edges = np.concatenate([[0], np.cumsum(plan.phone_frames)]) / MODEL_RATE
        phones = [
            TimedPhone(phone.name, float(edges[i]), float(edges[i + 1]), phone.word)
            for i, phone in enumerate(spoken_phones)
        ]
        total = int(round(seconds * SAMPLE_RATE))
        audio = self.speech_worker.submit(plan, lam, gv, total) if speech else np.zeros(total, np.int16)
        return audio, SAMPLE_RATE, phones


_pool: tuple[int, ThreadPoolExecutor] | None = None


def _background() -> ThreadPoolExecutor:
    """One worker thread for festival's speech, which goes on while the face is rendered (a forked
    child gets its own: threads do not survive a fork)."""
    global _pool
    if _pool is None or _pool[0] != os.getpid():
        _pool = (os.getpid(), ThreadPoolExecutor(max_workers=1, thread_name_prefix="vtts-speech"))
    return _pool[1]


def _clip_audio(spoken, total: int, phones: list) -> np.ndarray:
    """The clip's audio, ``total`` samples: the utterance's speech cut or padded with silence
    (all silence for ``spoken=None``). Speech spoken after its timing was planned must have
    exactly the planned phones, or lips and sound would drift apart."""
    audio = np.zeros(total, np.int16)
    if spoken is None:
        return audio
    if spoken.phones != phones:
        raise RuntimeError(
            "festival's voice spoke other phones than its timing voice gave: lips and audio would disagree"
        )
    audio[: min(total, len(spoken.audio))] = spoken.audio[:total]
    return audio


def front_end(voice: Voice) -> str:
    """Whose phones and timing the voice learned: ``"festival"`` for a voice trained on a corpus
    that festival spoke (the default actor's), so that its phone set and contexts are festival's;
    ``"espeak"`` for the others (imported recordings, whose labels come from an alignment, and
    voices from before the field)."""
    return voice.info.get("speech", "espeak")


def default_engine(voice: Voice) -> str:
    """The voice's own speech when it has acoustic streams, else the engine its corpus spoke with."""
    return "model" if voice.speech is not None else front_end(voice)


def check_engine(voice: Voice, engine: str | None) -> str:
    """``engine`` (or the voice's default) if this voice can speak with it; ``UsageError`` if not."""
    engine = default_engine(voice) if engine is None else engine
    if engine not in ENGINES:
        raise UsageError(f"speech engine {engine!r}: choose from {', '.join(ENGINES)}")
    if engine == "model" and voice.speech is None:
        raise UsageError(
            "this voice has no speech streams (trained with --streams video, or before version 3): "
            f"speak with {front_end(voice)}, or train it again with --streams av"
        )
    if engine != "model" and engine != front_end(voice):
        # The voice's phone set and contexts are its front end's: another engine's phones would
        # not be the ones its trees were grown on, nor its lips timed to them.
        raise UsageError(
            f"speech engine {engine!r}: this voice learned {front_end(voice)}'s phones; speak with "
            f"{' or '.join(e for e in ('model', front_end(voice)) if e != 'model' or voice.speech is not None)}"
        )
    return engine


def expression_vector(weights: dict[str, float] | np.ndarray) -> np.ndarray:
    """Expression weights as a vector (6,), checked: ``UsageError`` naming a bad weight."""
    from synthesis.actor.expression import check_weight, emotion_vector

    try:
        if isinstance(weights, dict):
            return emotion_vector(weights)
        vector = np.asarray(weights, float)
        if vector.shape != (len(EMOTIONS),):
            raise ValueError(f"weights of shape {vector.shape}: give one per emotion ({len(EMOTIONS)})")
        for name, value in zip(EMOTIONS, vector, strict=True):
            check_weight(name, float(value))
        return vector
    except ValueError as error:
        raise UsageError(str(error)) from error


def check_trained(voice: Voice, vector: np.ndarray) -> None:
    """Refuse weight on an emotion the voice has no training sentences in: its cluster was never
    estimated from data (an imported corpus need not cover all six)."""
    trained = voice.info.get("emotions_trained", list(EMOTIONS))  # voices from before this field: all six
    untrained = [e for e, w in zip(EMOTIONS, vector, strict=True) if w != 0 and e not in trained]
    if untrained:
        raise UsageError(
            f"the voice has no training sentences in {', '.join(untrained)}: give weight only to "
            f"{', '.join(trained)}, or add recordings in those emotions and train again"
        )


def check_speech_source(source: Voice, corpus_dir: Path, streams: str, realign: int) -> None:
    """Refuse, with what to do, a voice whose acoustic streams another voice cannot share: one
    without them, of another corpus, or whose states were re-aligned (its boundaries, hence its
    streams, would differ from equal shares), or a voice asked to train without speech."""
    if streams != "av":
        raise ArgumentError("speech_from", "given", "needs streams av: a video-only voice has no speech to take")
    if source.speech is None:
        raise UsageError("the voice given for its speech has no speech streams of its own: train it with --streams av")
    if realign or source.info.get("realign", 0):
        raise UsageError("a voice's speech can be shared only without re-alignment (--realign 0 for both voices)")
    theirs = Path(str(source.info.get("corpus", ""))).resolve()
    if theirs != Path(corpus_dir).resolve():
        raise UsageError(
            f"the voice given for its speech was trained on {theirs}, not {Path(corpus_dir).resolve()}: "
            "share speech only between voices of one corpus"
        )


def train_voice(
    corpus_dir: Path,
    aam_path: Path | AAM,
    output: Path,
    *,
    realign: int = 0,
    mdl_factor: float = 2.0,
    streams: str = "av",
    speech_from: Voice | Path | str | None = None,
    progress: Progress | None = None,
) -> Voice:
    """Train a voice from a corpus and an AAM and write it to ``output`` (a new directory).

    ``streams="av"`` trains the acoustic streams from the corpus's audio beside the face's
    (clips whose audio is missing, silent, clipped or shorter than their labels are left out of
    them and named in ``info["speech_notes"]``); ``"video"`` trains the face alone, which then
    speaks with an engine. ``speech_from`` takes the acoustic streams of a voice trained on the
    same corpus instead of training them again: they depend on the audio and the phones' state
    boundaries, not on the AAM, so four voices of one corpus (the demo's) need them trained once
    (``check_speech_source``). ``progress`` is told the number of steps (sentences encoded, then
    tree-growing rounds) and each one done."""
    import time

    from synthesis.corpus import Corpus
    from synthesis.hmm.acoustic import STREAMS
    from synthesis.hmm.training import (
        N_STATES,
        align_states,
        alignment_rounds,
        fit_global_variance,
        prepare,
        speech_problems,
        train_speech,
        train_streams,
    )

    output = Path(output)
    check_new_directory(output)
    if realign < 0:
        raise ArgumentError("realign", realign, "must be >= 0")
    if mdl_factor <= 0:
        raise ArgumentError("mdl_factor", mdl_factor, "must be > 0")
    if streams not in ("av", "video"):
        raise ArgumentError("streams", streams, "must be av or video")
    corpus = Corpus.open(corpus_dir)
    source = None
    if speech_from is not None:
        source = speech_from if isinstance(speech_from, Voice) else load_voice(Path(speech_from))
        check_speech_source(source, corpus_dir, streams, realign)
    aam = aam_path if isinstance(aam_path, AAM) else load_model(aam_path)
    missing = [g for g in aam.groups_ if g not in corpus.groups]
    if missing or max(aam.point_index_) >= corpus.index["n_points"]:
        raise UsageError(f"the AAM's points do not match the corpus's ({', '.join(missing) or 'point count'})")
    start = time.perf_counter()
    sentences = corpus.clips("speech", "train")
    # A corpus without usable audio is refused before the work starts.
    learn_speech = streams == "av" and source is None
    problems = speech_problems(corpus, sentences) if learn_speech else {}
    tick = None
    if progress is not None:
        speech_rounds = len(STREAMS) if learn_speech else 0
        rounds = alignment_rounds(realign, learn_speech) + 1 + speech_rounds
        progress.start(len(sentences) + N_STATES * rounds)
        tick = progress.tick
    data = prepare(corpus, aam, tick, speech=learn_speech, problems=problems)
    if source is not None and (source.info.get("phones") != len(data.phones) or source.inventory != data.inventory):
        raise UsageError(
            f"the voice whose speech was given was trained on other phones than {corpus_dir} has now "
            f"({source.info.get('phones')} against {len(data.phones)}): train the speech anew (no --speech-from)"
        )
    boundaries = align_states(data, realign, mdl_factor=mdl_factor, progress=tick)
    stream, duration, _ = train_streams(data, mdl_factor=mdl_factor, progress=tick, boundaries=boundaries)
    # The head's pose sways through pauses as through speech: its GV is taken over every frame.
    gv = fit_global_variance(stream, data, np.isin(np.arange(aam.n_modes), aam.pose_modes))
    speech = None
    if learn_speech:
        speech = train_speech(data, boundaries, progress=tick)
    elif source is not None:
        speech = source.speech
        data.speech_notes = list(source.info.get("speech_notes", []))
    info = {
        "corpus": str(corpus_dir),
        "aam_kind": aam.kind,
        "sentences": len(sentences),
        "phones": len(data.phones),
        "leaves": stream.n_leaves(),
        "duration_leaves": duration.n_leaves(),
        "streams": streams,
        "speech_leaves": speech.n_leaves() if speech is not None else 0,
        "speech_sentences": len(data.speech) if source is None else source.info.get("speech_sentences", 0),
        "speech_notes": data.speech_notes,
        "realign": realign,
        "mdl_factor": mdl_factor,
        "seconds": time.perf_counter() - start,
        "lambdas": stream.weights_.round(4).tolist(),
        "emotions_trained": [e for e in EMOTIONS if any(c["emotion"] == e for c in sentences)],
        # The voice speaks as its corpus was spoken (phone set, timing, voice): see speech_engine.
        "speech": "festival" if corpus.index.get("speech", "").startswith("festival") else "espeak",
    }
    if source is not None:
        # The voice the streams came from, by its directory (None for a voice never saved).
        info["speech_from"] = str(source.directory) if source.directory is not None else None
    voice = Voice(aam, stream, duration, data.inventory, corpus.fps, info, gv, speech)
    save_voice(voice, output)
    return voice
