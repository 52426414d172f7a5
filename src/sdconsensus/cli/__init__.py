"""The command line ``sdconsensus`` (the console script is :func:`main`).

Which module owns what:

- :mod:`sdconsensus.cli.parser`: the argument types (each number checked against its
  domain in :mod:`sdconsensus.domains`), the options of each command, the help and its
  examples (:func:`build_parser`);
- :mod:`sdconsensus.cli.commands`: the commands (``cmd_*``), each turning the parsed
  arguments into records through the library, and :func:`run`, which prints them;
- :mod:`sdconsensus.cli.printing`: the tables and one-line answers, the formatting of
  their numbers and the progress bar on stderr.

``python -m sdconsensus.cli`` runs :func:`main` too.
"""

from __future__ import annotations

import math
import os
import sys

from sdconsensus.cli.commands import UsageError, run
from sdconsensus.cli.parser import build_parser
from sdconsensus.domains import DomainError

__all__ = ["UsageError", "build_parser", "main", "run"]


def main(argv=None) -> int:
    """Run the command line on ``argv`` (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status: 0, 2 for a bad argument (one line on stderr), 130 when
        interrupted.  ``--help`` and ``--version`` exit through ``SystemExit``.
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if getattr(args, "max_seconds", 1.0) <= 0 or not math.isfinite(
                getattr(args, "max_seconds", 1.0)):
            raise UsageError("--max-seconds must be a finite number > 0")
        run(args)
        sys.stdout.flush()
    except (UsageError, DomainError) as exc:
        print(f"sdconsensus: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # the reader (head, less) stopped reading: end quietly, as a pipe expects
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except KeyboardInterrupt:
        print("sdconsensus: interrupted", file=sys.stderr)
        return 130
    return 0
