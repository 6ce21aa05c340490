"""The voice's own speech from its worker process: the same samples as in the interpreter, and
none lost when the process dies."""

import os
import signal
import time
from pathlib import Path

import numpy as np
import pytest

from synthesis.frontend import festival
from synthesis.voice import Synthesizer

TEXT = "Thick fog rolled over the hills before dawn."


def worker_pids(synthesizer) -> list[int]:
    pid = synthesizer.speech_worker.pid
    return [pid] if pid is not None else []


def test_the_worker_process_speaks_the_samples_the_interpreter_would(small_voice, monkeypatch):
    synthesizer = Synthesizer(small_voice)
    spoken = synthesizer.synthesize(TEXT, {"afraid": 0.6, "sad": 0.4})
    audio = spoken.audio
    (pid,) = worker_pids(synthesizer)
    assert pid != os.getpid()

    from synthesis.speech_worker import SpeechWorker

    monkeypatch.setattr(SpeechWorker, "start", lambda self: None)  # no process: generated here
    reference = Synthesizer(small_voice).synthesize(TEXT, {"afraid": 0.6, "sad": 0.4})
    np.testing.assert_array_equal(reference.params, spoken.params)
    np.testing.assert_array_equal(reference.audio, audio)
    assert np.abs(audio.astype(float)).max() > 1000  # speech, not silence


def test_a_worker_that_dies_loses_no_speech(small_voice):
    """Killed between two sentences: the next one is spoken in a thread, the one after by a new
    worker; every sentence has its samples."""
    synthesizer = Synthesizer(small_voice)
    first = synthesizer.synthesize(TEXT, {"happy": 1.0}).audio
    (pid,) = worker_pids(synthesizer)
    os.kill(pid, signal.SIGKILL)
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:  # until the pool has seen its process die
        try:
            os.waitpid(pid, os.WNOHANG)
        except ChildProcessError:
            break
        time.sleep(0.05)
    again = synthesizer.synthesize(TEXT, {"happy": 1.0}).audio
    np.testing.assert_array_equal(again, first)
    after = synthesizer.synthesize(TEXT, {"happy": 1.0}).audio
    np.testing.assert_array_equal(after, first)
    assert worker_pids(synthesizer) and pid not in worker_pids(synthesizer)


def test_a_forked_child_speaks_with_a_worker_of_its_own(small_voice, tmp_path):
    """A forked job (django-tasks, a process pool) gets its own worker, which ends when the job
    ends by ``os._exit`` (which stops no worker) rather than waiting for work for ever."""
    synthesizer = Synthesizer(small_voice)
    parent = synthesizer.synthesize(TEXT, {"tender": 1.0}).audio
    (parent_worker,) = worker_pids(synthesizer)
    out = tmp_path / "child.npy"
    child = os.fork()
    if child == 0:  # pragma: no cover - the child's exit status is the assertion
        try:
            audio = synthesizer.synthesize(TEXT, {"tender": 1.0}).audio
            (own,) = worker_pids(synthesizer)
            np.save(out, audio)
            (tmp_path / "worker").write_text(str(own))
            os._exit(0 if own != parent_worker else 3)
        except BaseException:
            os._exit(4)
    _, status = os.waitpid(child, 0)
    assert os.waitstatus_to_exitcode(status) == 0
    np.testing.assert_array_equal(np.load(out), parent)
    orphan = int((tmp_path / "worker").read_text())
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and _alive(orphan):
        time.sleep(0.1)
    assert not _alive(orphan)
    assert worker_pids(synthesizer) == [parent_worker]  # the parent's own is untouched


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"  # a zombie has ended; its new parent reaps it


@pytest.mark.skipif(not festival.available(), reason="festival is not installed")
@pytest.mark.parametrize(
    "text",
    [
        "The boat was moored by the old stone bridge.",
        "Well, it's 5 o'clock: are you coming, or not?",
        'He said "no" twice, then left.',
    ],
)
def test_festival_s_untimed_phones_are_its_timed_ones(text):
    """The front end alone gives the phones, words and stress that the timing voice gives at any
    speed (the HMM engine only times them)."""
    untimed = [(p.name, p.word_index) for p in festival.phones(text).phones]
    for speed in (0.8, 1.0, 1.2):
        assert [(p.name, p.word_index) for p in festival.timing(text, speed=speed).phones] == untimed
    assert any(name.startswith("'") for name, _ in untimed)


def test_an_error_in_the_worker_is_raised_by_the_clip_and_the_worker_goes_on(small_voice):
    synthesizer = Synthesizer(small_voice)
    good = synthesizer.synthesize(TEXT, {"angry": 1.0}).audio
    (pid,) = worker_pids(synthesizer)
    with pytest.raises(AttributeError):
        synthesizer.speech_worker.submit(None, np.ones(7), True, 100).result(30)  # no plan
    assert worker_pids(synthesizer) == [pid]
    np.testing.assert_array_equal(synthesizer.synthesize(TEXT, {"angry": 1.0}).audio, good)


def test_a_pool_worker_which_may_not_have_children_speaks_in_a_thread(small_voice):
    """multiprocessing's daemonic pool workers may not start processes: the speech is generated
    in the worker's own thread instead, the same samples."""
    import multiprocessing

    reference = Synthesizer(small_voice).synthesize(TEXT, {"neutral": 1.0}).audio
    with multiprocessing.get_context("fork").Pool(1) as pool:
        audio, had_worker = pool.apply(_speak_in_pool, (str(small_voice),))
    assert not had_worker
    np.testing.assert_array_equal(audio, reference)


def _speak_in_pool(voice: str):
    synthesizer = Synthesizer(voice)
    audio = synthesizer.synthesize(TEXT, {"neutral": 1.0}).audio
    return audio, synthesizer.speech_worker.pid is not None
