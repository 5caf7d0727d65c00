"""A tool's ``main(argv)`` called in the test's process, as its command line would be run.

Spawning ``python -m kite_gu.apps.X`` costs about 2.5 s of imports (numpy, scipy, numba,
matplotlib) before the tool does anything; a refusal or a repeat needs none of that. Each tool's
``python -m`` entry point is still run as a process by one of its tests.
"""

from __future__ import annotations

import contextlib
import io
import subprocess
from collections.abc import Callable, Sequence


def run_main(main: Callable[[list[str]], int], args: Sequence[str]) -> subprocess.CompletedProcess:
    """``main(args)`` with its stdout and stderr captured, as a ``CompletedProcess``: the exit
    code is what ``main`` returned or the ``SystemExit`` it raised (argparse's refusals)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(list(args))
        except SystemExit as exc:
            code = exc.code
    return subprocess.CompletedProcess(list(args), code, out.getvalue(), err.getvalue())
