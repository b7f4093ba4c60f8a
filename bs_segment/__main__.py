"""``python -m bs_segment`` and the ``bs-segment`` command."""

import signal
import sys


def main(prog="bs-segment"):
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
    except ImportError:
        if not interrupted:
            raise
    finally:
        if old is signal.default_int_handler:
            signal.signal(signal.SIGINT, old)
    if interrupted:
        sys.stderr.write("error: interrupted\n")
        return 130
    return cli_main(prog=prog)


if __name__ == "__main__":
    sys.exit(main(prog="python -m bs_segment"))
