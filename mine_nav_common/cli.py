"""The project's command lines: errors first, on one line, with the valid choices and the nearest.

``ArgumentParser`` is argparse's, but an error prints ``PROG: error: ...`` first (with "did you mean
X?" when a choice was mistyped), then one line of usage pointing at ``--help``, and exits 2; help
shows each option's default. ``nearest`` gives the closest valid choice for the tools' own checks.
"""

from __future__ import annotations

import argparse
import difflib
import re
import sys
from collections.abc import Iterable
from typing import NoReturn


def nearest(value: str, choices: Iterable[str]) -> str:
    """``' (did you mean X?)'`` for the closest of ``choices`` to ``value``, or ``''``."""
    close = difflib.get_close_matches(str(value), [str(c) for c in choices], n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _plain(text: str) -> str:
    """The docstrings' ``literal`` markup as `literal`."""
    return re.sub(r"``([^`]+)``", r"\1", text)


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Defaults shown (but None, and where the help names its own); the docstrings' ``literal``
    markup shown as `literal`."""

    def _get_help_string(self, action: argparse.Action) -> str:
        if action.default is None or "(default" in (action.help or ""):
            text = action.help or ""
        else:
            text = super()._get_help_string(action) or ""
        return _plain(text)

    def _format_text(self, text: str) -> str:
        return super()._format_text(_plain(text))


class ArgumentParser(argparse.ArgumentParser):
    """argparse's parser with the errors first and "did you mean" for mistyped choices."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:
        match = re.search(r"invalid choice: '([^']*)' \(choose from (.*)\)", message)
        if match:
            choices = re.findall(r"'([^']*)'|(\S+?)(?:,|$)", match.group(2))
            message += nearest(match.group(1), [a or b for a, b in choices])
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        sys.stderr.write(f"usage: {self.prog} ... ({self.prog} --help lists the options)\n")
        sys.exit(2)
