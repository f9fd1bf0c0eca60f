"""Command-line interface: ``autopilot <command> ...`` (also ``python -m autopilot``).

Each command lives in its own module of this package exposing ``add_parser(subparsers)`` and ``run(args) -> int``.
User errors (:class:`autopilot.errors.UserInputError`, bad flags) print one line on stderr and exit with code 2.
"""

from __future__ import annotations

import os

# Every matrix the commands factor or multiply is tiny (<= 14 states): a multi-threaded BLAS only adds thread
# wake-ups, and on a loaded machine those dominate (a 5x5 expm measured 25 ms against 0.03 ms single-threaded).
# Before numpy loads; a user's own setting wins.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import importlib  # noqa: E402
import sys  # noqa: E402
from collections.abc import Sequence  # noqa: E402
from pathlib import Path  # noqa: E402

from autopilot.errors import UserInputError  # noqa: E402

COMMANDS: dict[str, str] = {
    "analyze": "decoupling analysis of the paper's ideal aircraft (Theorem 1, zero dynamics)",
    "paper": "reproduce the paper's Fig. 2-3 study on its 5-DOF real aircraft",
    "identify": "identify the paper's stability derivatives from JSBSim trim linearizations",
    "fly": "fly a scripted flight on JSBSim with the decoupling autopilot",
    "compare": "the same flight with this autopilot, a classical baseline and the stock JSBSim autopilot",
    "campaign": "fly a campaign of seeded, perturbed flights in parallel; table, percentiles, histograms",
    "fleet": "turn90 and climb on every fixed-wing JSBSim aircraft at its cruise; table, verdicts, plot",
    "margins": "stability margins of the closed loop at every actuator (python-control), verified by flight",
}
"""Command -> one-line help, in the order ``--help`` lists them; the command's code is ``autopilot.cli.<command>``
(``add_parser(subparsers)``, ``run(args) -> int``), imported only when that command is asked for (start-up time:
``paper`` pulls scipy.signal, ``analyze`` sympy; ``autopilot --help`` and ``fly`` need neither)."""


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line (no usage dump) with exit code 2."""

    def error(self, message: str) -> None:  # noqa: D401 - argparse API
        self.exit(2, f"{self.prog}: error: {message}\n")


def out_folder(text: str) -> Path:
    """argparse type of a command's ``--out`` folder: an empty string (an unset shell variable) is refused rather
    than taken as the current folder."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"{text!r} is empty; allowed: a folder path")
    return Path(text)


def _chosen(argv: Sequence[str]) -> str | None:
    """The command named in ``argv`` (the top-level parser takes no option with a value, so: the first word)."""
    for word in argv:
        if word == "--":
            return None
        if not word.startswith("-"):
            return word if word in COMMANDS else None
    return None


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The parser; only the command named in ``argv`` is imported (``None``: every command, e.g. for docs)."""
    parser = _Parser(prog="autopilot",
                     description="Asseo flight-path decoupling autopilot hosted on JSBSim.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    chosen = _chosen(argv) if argv is not None else None
    for name, help_text in COMMANDS.items():
        if argv is None or name == chosen:
            module = importlib.import_module(f"autopilot.cli.{name}")
            sp = module.add_parser(sub)
            sp.set_defaults(_run=module.run)
        else:
            sub.add_parser(name, help=help_text)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    program = argv is None  # the program itself (console script, python -m), not a call from Python
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    try:
        return int(args._run(args) or 0)
    except UserInputError as exc:
        print(f"autopilot {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # an output folder that cannot be written, a file that vanished: the user's to fix
        where = f" {exc.filename!r}" if getattr(exc, "filename", None) else ""
        print(f"autopilot {args.command}: error: cannot use{where}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"autopilot {args.command}: interrupted", file=sys.stderr)
        return 130
    finally:
        if program:  # its output is written, only the exit is left
            _ignore_interrupts()


def _ignore_interrupts() -> None:
    """SIGINT/SIGTERM are moot once a command has returned: interpreter teardown takes ~1-2 s (module
    finalization), and a second Ctrl-C there would only replace the command's exit code by a signal death."""
    import signal

    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, signal.SIG_IGN)
