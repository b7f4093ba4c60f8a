"""``python -m bs_segment`` and the ``bs-segment`` command."""

import signal
import sys


def _main(prog="bs-segment"):
    """The command line (:func:`bs_segment.cli.main`); a Ctrl-C while its modules load is the same
    ``error: interrupted`` and status 130 as one during the work (numpy turns a Ctrl-C inside its
    C import into an ImportError: the handler here remembers it)."""
    interrupted = []

    def on_sigint(signum, frame):
        interrupted.append(signum)
        raise KeyboardInterrupt

    old = signal.getsignal(signal.SIGINT)
    if old is signal.default_int_handler:
        signal.signal(signal.SIGINT, on_sigint)
    try:
        from .cli import main as cli_main
    except KeyboardInterrupt:
        interrupted.append(signal.SIGINT)
    except Exception:       # noqa: BLE001 - what a Ctrl-C inside an import becomes (numpy: ImportError;
        if not interrupted:  # a class being made: RuntimeError from __set_name__)
            raise
    finally:
        if old is signal.default_int_handler:
            signal.signal(signal.SIGINT, old)
    if interrupted:
        sys.stderr.write("error: interrupted\n")
        return 130
    return cli_main(prog=prog)


def main(prog="bs-segment"):
    """:func:`_main`, and a Ctrl-C dispatched in the instant the handlers change hands (after the
    modules loaded, before the command's own handling): the same line and 130. ``prog``: the name
    the usage line shows."""
    try:
        return _main(prog)
    except KeyboardInterrupt:
        from . import cli
        if not cli.said_interrupted:
            sys.stderr.write("error: interrupted\n")
        return 130


if __name__ == "__main__":
    sys.exit(main(prog="python -m bs_segment"))
