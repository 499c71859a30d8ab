"""Ctrl-C stays KeyboardInterrupt.

chain-io removes a stage's temporary files on every signal that would end
the process, through a watcher thread that then ends the process the way
the signal would have (docs/data-contract.md, "Atomic"): right for the CLI,
but in Python it would turn Ctrl-C (and a notebook's "interrupt kernel")
into the end of the interpreter. So the watcher is started once, at
import, and the handlers Python had (SIGINT's, any the program installed)
are put back: those signals are Python's again, the others (SIGTERM,
SIGHUP, ...) still remove the temporaries before the process ends.

Ctrl-C during a stage takes effect when the stage returns (the Rust code
runs without the GIL and does not stop midway); its temporaries are
removed as on any other error, or the output committed when it finished.
"""
import signal
import tempfile
import threading

from . import _native


def start_watcher_keeping_python_handlers() -> None:
    saved = {}
    main = threading.current_thread() is threading.main_thread()
    if main:
        for s in signal.valid_signals():
            try:
                handler = signal.getsignal(s)
            except (OSError, ValueError):
                continue
            if callable(handler):
                saved[s] = handler
    with tempfile.TemporaryDirectory(prefix="chain-toolkit-") as d:
        _native.start_signal_watcher(d)
    # signal.signal works only in the main thread; imported elsewhere, the
    # watcher keeps SIGINT (as in the CLI).
    for s, handler in saved.items():
        signal.signal(s, handler)
