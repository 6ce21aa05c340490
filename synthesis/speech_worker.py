"""The voice's own speech, generated and vocoded in a worker process while the face is rendered.

``say`` renders the face's frames in the interpreter while the speech is generated. WORLD's
synthesis releases the interpreter's lock, but the rest of the speech does not: the trees' state
means for every frame, MLPG with global variance over 40 mel-cepstral dimensions (Gauss-Newton
steps of NumPy work), and the voiced/unvoiced decisions, about 0.1 s for an 11-second sentence.
In a thread that time is taken from the renderer; in a process of its own it runs on the other
core.

The worker is forked (it starts in milliseconds and shares the model's memory), as the standard
library's own process pools are on Linux; everything it runs is imported before the fork, so it
never needs a lock that another thread of the parent might have held. A spawned interpreter is
never used: it would import the caller's main script again, and a script without a ``__main__``
guard would run itself. Where processes cannot be forked (another platform, a sandbox), or the
worker dies, the speech is generated in a thread instead: slower, never lost. A worker ends with
the process that forked it, however that one ends.
"""

from __future__ import annotations

import multiprocessing
import os
import threading
import time
from concurrent.futures import Future, ThreadPoolExecutor
from concurrent.futures.process import BrokenProcessPool, ProcessPoolExecutor

import numpy as np

from synthesis.acoustics.world import synthesise
from synthesis.hmm.acoustic import generate_speech
from synthesis.hmm.generation import expand

_model = None  # the worker process's speech model, installed by _install
PARENT_CHECK_SECONDS = 0.5


def model_speech(model, plan, lam: np.ndarray, gv: bool, total: int) -> np.ndarray:
    """``total`` samples of the voice's own speech on ``plan``.

    Parameters
    ----------
    model : synthesis.hmm.acoustic.SpeechModel
    plan : synthesis.hmm.generation.StatePlan
        The state durations the face was generated on (lips and speech share them).
    lam : ndarray of shape (n_clusters,)
        The expression's CAT weights.
    gv : bool
        Generate with the voice's global-variance models.
    total : int
        Samples to return: the speech cut or padded with silence to the clip's length.

    Returns
    -------
    ndarray of shape (total,), int16 at ``synthesis.acoustics.world.SAMPLE_RATE``
    """
    state_means = {name: expand(stream, plan, lam) for name, stream in model.streams.items()}
    wave = synthesise(generate_speech(model, state_means, lam, plan.speech(), gv))
    audio = np.zeros(total, np.int16)
    audio[: min(total, len(wave))] = wave[:total]
    return audio


def _install(model, parent: int) -> None:
    global _model
    _model = model
    threading.Thread(target=_outlive_no_parent, args=(parent,), name="vtts-parent-watch", daemon=True).start()


def _outlive_no_parent(parent: int) -> None:
    """End the worker once the process that started it has gone. A parent that ends normally
    stops its workers at exit; one killed or ended by ``os._exit`` (a forked job) cannot, and its
    worker would otherwise wait for work for ever: the worker holds its queue's pipe open itself."""
    while os.getppid() == parent:
        time.sleep(PARENT_CHECK_SECONDS)
    os._exit(0)


def _speak(plan, lam, gv, total) -> np.ndarray:
    return model_speech(_model, plan, lam, gv, total)


def _ready() -> int:
    return os.getpid()


class SpeechWorker:
    """One worker process that speaks with one voice's speech model.

    Parameters
    ----------
    model : synthesis.hmm.acoustic.SpeechModel
    """

    def __init__(self, model):
        self.model = model
        self._pool: ProcessPoolExecutor | None = None
        self._owner = None  # the process that started the pool (a forked child needs its own)
        self._thread: ThreadPoolExecutor | None = None

    def start(self) -> None:
        """Start the worker now (it forks in milliseconds), so that the first sentence does not
        wait for it; does nothing if it is running."""
        if self._pool is not None and self._owner == os.getpid():
            return
        self._pool, self._owner = None, os.getpid()
        if "fork" not in multiprocessing.get_all_start_methods():
            return  # speech goes to the thread
        import pyworld  # noqa: F401 - imported once here, before the fork: the worker imports nothing

        try:
            pool = ProcessPoolExecutor(
                max_workers=1,
                mp_context=multiprocessing.get_context("fork"),
                initializer=_install,
                initargs=(self.model, os.getpid()),
            )
            pool.submit(_ready)  # starts the process without waiting for it
        except (OSError, ValueError):
            return  # no processes here (a sandbox): speech goes to the thread
        self._pool = pool

    def submit(self, plan, lam: np.ndarray, gv: bool, total: int) -> Future:
        """The speech of ``plan`` (:func:`model_speech`), as a future."""
        self.start()
        if self._pool is not None:
            try:
                process_future = self._pool.submit(_speak, plan, lam, gv, total)
            except (BrokenProcessPool, RuntimeError):
                self._pool = None
            else:
                return self._with_fallback(process_future, plan, lam, gv, total)
        return self._in_thread(plan, lam, gv, total)

    def _in_thread(self, plan, lam, gv, total) -> Future:
        if self._thread is None or self._owner != os.getpid():
            self._thread = ThreadPoolExecutor(max_workers=1, thread_name_prefix="vtts-model-speech")
        return self._thread.submit(model_speech, self.model, plan, lam, gv, total)

    def _with_fallback(self, process_future: Future, plan, lam, gv, total) -> Future:
        """``process_future``, or the same speech from the thread if the worker died."""
        result: Future = Future()

        def settle(done: Future) -> None:
            error = done.exception()
            if isinstance(error, BrokenProcessPool):
                self._pool = None
                retry = self._in_thread(plan, lam, gv, total)
                retry.add_done_callback(lambda again: _copy(again, result))
            else:
                _copy(done, result)

        process_future.add_done_callback(settle)
        return result

    def close(self) -> None:
        """Stop the worker (it is stopped at exit anyway)."""
        if self._pool is not None and self._owner == os.getpid():
            self._pool.shutdown(wait=False, cancel_futures=True)
        self._pool = None


def _copy(source: Future, target: Future) -> None:
    error = source.exception()
    if error is not None:
        target.set_exception(error)
    else:
        target.set_result(source.result())
