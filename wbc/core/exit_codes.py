"""The exit codes of the ``wbc`` command, in one place."""

EXIT_OK = 0
"""The command did what it was asked."""

EXIT_BAD_INPUT = 2
"""Bad input: the message names the file, the place inside it and the cause."""

EXIT_SAFETY_STOP = 3
"""A run ended in a safety stop (its outputs are written, the reason is in ``metrics.json``)."""

EXIT_RUNS_FAILED = 4
"""A multi-run command finished, but some runs raised or were lost (their rows say why)."""

EXIT_INTERRUPTED = 130
"""Interrupted (Ctrl-C)."""

EXIT_BROKEN_PIPE = 141
"""The standard output was closed early (``wbc list | head -1``): the shell's code for a writer
ended by SIGPIPE (128 + 13), reached quietly, without a traceback."""
