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
from concurrent.futures import Future

import numpy as np

from synthesis.acoustics.world import synthesise
from synthesis.hmm.acoustic import generate_speech
from synthesis.hmm.generation import expand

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


def _serve(model, requests, parent_end, parent: int) -> None:
    """The worker's loop: a request (plan, lam, gv, total) in, ("ok", audio) or ("error", the
    exception) out, until the parent closes its end of the pipe or goes."""
    parent_end.close()  # the fork's copy of the parent's end: the pipe ends when the parent's does
    threading.Thread(target=_outlive_no_parent, args=(parent,), name="vtts-parent-watch", daemon=True).start()
    while True:
        try:
            plan, lam, gv, total = requests.recv()
        except (EOFError, OSError):
            return
        try:
            reply = ("ok", model_speech(model, plan, lam, gv, total))
        except Exception as error:  # handed to the caller's future, which raises it
            reply = ("error", error)
        try:
            requests.send(reply)
        except (OSError, ValueError):
            return


def _outlive_no_parent(parent: int) -> None:
    """End the worker once the process that started it has gone. A parent that ends normally
    closes its end of the pipe and stops its worker at exit; one killed or ended by ``os._exit``
    (a forked job) cannot, and a worker must never outlive it."""
    while os.getppid() == parent:
        time.sleep(PARENT_CHECK_SECONDS)
    os._exit(0)


class SpeechWorker:
    """One worker process that speaks with one voice's speech model.

    A plain forked process with one pipe, rather than a ``ProcessPoolExecutor``: Python 3.11's
    pool can print an ignored ``OSError: [Errno 9] Bad file descriptor`` at interpreter exit (its
    exit hook wakes a manager thread that has already closed its pipe), one ``say`` in six under
    load. Requests are taken one at a time, in order.

    Parameters
    ----------
    model : synthesis.hmm.acoustic.SpeechModel
    """

    def __init__(self, model):
        self.model = model
        self._process = None
        self._connection = None
        self._owner = None  # the process that started the worker (a forked child needs its own)
        self._lock = threading.Lock()  # one request on the pipe at a time

    @property
    def pid(self) -> int | None:
        """The worker process's id while it runs in this process's charge, else ``None``."""
        if self._process is not None and self._owner == os.getpid() and self._process.is_alive():
            return self._process.pid
        return None

    def start(self) -> None:
        """Start the worker now (it forks in milliseconds), so that the first sentence does not
        wait for it; does nothing if it is running."""
        if self.pid is not None:
            return
        self._process = self._connection = None
        self._owner = os.getpid()
        if "fork" not in multiprocessing.get_all_start_methods():
            return  # speech goes to a thread
        import pyworld  # noqa: F401 - imported once here, before the fork: the worker imports nothing

        context = multiprocessing.get_context("fork")
        try:
            parent_end, child_end = context.Pipe()
            process = context.Process(
                target=_serve,
                args=(self.model, child_end, parent_end, os.getpid()),
                name="vtts-speech-worker",
                daemon=True,  # stopped by multiprocessing's exit handler
            )
            process.start()
        except (OSError, ValueError, AssertionError):
            # No processes here (a sandbox), or this is a daemonic process (a multiprocessing
            # pool's worker), which may not have children: speech goes to a thread.
            return
        child_end.close()
        self._process, self._connection = process, parent_end

    def submit(self, plan, lam: np.ndarray, gv: bool, total: int) -> Future:
        """The speech of ``plan`` (:func:`model_speech`), as a future; from the worker, or from
        this process if there is none or it dies on the way."""
        self.start()
        future: Future = Future()
        connection = self._connection

        def exchange() -> None:
            try:
                if connection is None:
                    raise EOFError("no worker process")
                with self._lock:
                    connection.send((plan, lam, gv, total))
                    status, value = connection.recv()
            except (EOFError, OSError):
                self._process = self._connection = None  # gone: the next sentence starts another
                status, value = _here(self.model, plan, lam, gv, total)
            if status == "ok":
                future.set_result(value)
            else:
                future.set_exception(value)

        threading.Thread(target=exchange, name="vtts-model-speech", daemon=True).start()
        return future

    def close(self) -> None:
        """Stop the worker (it is stopped at exit anyway)."""
        if self._connection is not None and self._owner == os.getpid():
            self._connection.close()
            self._process.join(timeout=5)
        self._process = self._connection = None


def _here(model, plan, lam, gv, total) -> tuple[str, object]:
    try:
        return "ok", model_speech(model, plan, lam, gv, total)
    except Exception as error:  # the caller's future raises it
        return "error", error
