"""Stop a run at the next safe point when the scheduler asks: SIGTERM, SIGUSR1, SIGUSR2.

Slurm sends SIGTERM on preemption and ``scancel``, and a chosen signal (``--signal``; SIGUSR2
under submitit, SIGUSR1 in many sbatch scripts) some time before the time limit. A handler
here only records the signal; the training loop checks :attr:`StopSignals.received` between
batches, where the networks, optimizers and frame counter agree, writes a checkpoint there
and stops. A second signal exits at once (the workers are killed, the last checkpoint stays).

Under a launcher that installed its own handler first (submitit's requeue handler), that
handler is called once the run has stopped cleanly (:meth:`StopSignals.chain`), so the
launcher still requeues the job, which then continues with ``resume=auto``.

Collector workers are started with these signals ignored (:meth:`StopSignals.ignored`): a
signal sent to the whole job (Slurm signals every process of a step) must not kill the
workers before the trainer has written its checkpoint. TorchRL's shutdown still ends them
(it escalates to SIGKILL).

Ctrl-C (SIGINT) stays a prompt stop, but not inside a batch's update: :func:`interrupt_held`
lets the training loop finish the batch it collected (the update, its frame count, the
evaluation and the log) before ``KeyboardInterrupt`` is raised, so the checkpoint that follows
holds whole updates under the frames they trained on. A second Ctrl-C there exits at once.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator

SIGNALS = tuple(s for s in (signal.SIGTERM, getattr(signal, "SIGUSR1", None), getattr(signal, "SIGUSR2", None))
                if s is not None)


class StopSignals:
    """Record SIGTERM/SIGUSR1/SIGUSR2 while active (a context manager); the second one
    calls ``on_force`` (which should not return) and then exits with 128 + signal."""

    def __init__(self, on_force: Callable[[int], None] | None = None) -> None:
        self.received: int | None = None
        self.previous: dict[int, object] = {}
        self.on_force = on_force

    @property
    def name(self) -> str:
        return signal.Signals(self.received).name if self.received is not None else ""

    def _handle(self, signum: int, frame) -> None:
        if self.received is not None:  # the second signal: now
            if self.on_force is not None:
                self.on_force(signum)
            os._exit(128 + signum)
        self.received = signum
        print(f"\n{signal.Signals(signum).name}: stopping at the next batch with a checkpoint "
              f"(send it again to exit at once)", file=sys.stderr, flush=True)

    def __enter__(self) -> StopSignals:
        if threading.current_thread() is threading.main_thread():  # handlers live there only
            for signum in SIGNALS:
                self.previous[signum] = signal.signal(signum, self._handle)
        return self

    def __exit__(self, *exc) -> None:
        for signum, handler in self.previous.items():  # kept for chain()
            signal.signal(signum, handler)

    def chain(self) -> None:
        """Call the handler that was installed before ours for the signal received (a
        launcher's requeue handler), if it was a Python function; it may exit."""
        handler = self.previous.get(self.received) if self.received is not None else None
        if callable(handler) and handler is not signal.default_int_handler:
            handler(self.received, None)

    @staticmethod
    @contextlib.contextmanager
    def ignored() -> Iterator[None]:
        """Ignore the stop signals while worker processes start: the children inherit
        SIG_IGN across exec, so a signal sent to the whole process group reaches the
        trainer alone. Restored afterwards in this process."""
        if threading.current_thread() is not threading.main_thread():
            yield
            return
        saved = {s: signal.signal(s, signal.SIG_IGN) for s in SIGNALS}
        try:
            yield
        finally:
            for signum, handler in saved.items():
                signal.signal(signum, handler)


@contextlib.contextmanager
def interrupt_held(on_force: Callable[[int], None] | None = None,
                   message: str = "finishing this batch, then a checkpoint") -> Iterator[None]:
    """Hold Ctrl-C (SIGINT) until the block ends, then raise ``KeyboardInterrupt``: the
    block's work is done whole. A second SIGINT inside the block calls ``on_force`` (which
    should not return) and exits with 130 at once. Outside the main thread, or where SIGINT
    is not Python's default handler (ignored, as in a background job, or a launcher's own),
    nothing is changed."""
    if (threading.current_thread() is not threading.main_thread()
            or signal.getsignal(signal.SIGINT) is not signal.default_int_handler):
        yield
        return
    received: list[int] = []

    def handle(signum: int, frame) -> None:
        if received:  # the second Ctrl-C: now
            if on_force is not None:
                on_force(signum)
            os._exit(128 + signum)
        received.append(signum)
        print(f"\nSIGINT: {message} (Ctrl-C again to exit at once)", file=sys.stderr, flush=True)

    signal.signal(signal.SIGINT, handle)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    if received:
        raise KeyboardInterrupt
