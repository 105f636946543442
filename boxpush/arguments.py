"""Command-line arguments with one-line errors, for every entry point the docs name: the
command line (`boxpush.cli`), ``python -m boxpush.study.companion`` and the benchmark scripts.

`OneLineParser` is argparse whose error is one line on stderr and exit status 2 (argparse's
own prints the usage first, five lines and more); `count_upto` is an argparse type of an
integer in a range, taking plain ASCII decimals only; `parse_workers` the local worker
processes of every command that runs jobs (at most `MAX_WORKERS`).
"""

from __future__ import annotations

import argparse

from .safeio import short

MAX_WORKERS = 256
"""Largest --workers (local processes)."""


def one_line(e) -> str:
    """An error message on one line (whitespace runs folded)."""
    return " ".join(str(e).split())


class OneLineParser(argparse.ArgumentParser):
    """argparse, but an error is one line on stderr (and status 2), not usage + message."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {one_line(message)} (see --help)\n")


def ascii_int(text: str, default: int) -> int:
    """`text` as a plain decimal integer (ASCII digits only: int() would also take '1_000' or
    Arabic-Indic digits), or `default`."""
    text = text.strip()
    if not (0 < len(text) <= 30 and text.isascii() and text.lstrip("+-").isdigit()):
        return default
    return int(text)


def count_upto(top: int):
    """argparse type: an integer in [1, top]."""

    def parse(text: str) -> int:
        v = ascii_int(text, 0)
        if not 1 <= v <= top:
            raise argparse.ArgumentTypeError(f"must be an integer in [1, {top:,}], got {short(text)}")
        return v

    return parse


parse_workers = count_upto(MAX_WORKERS)
"""argparse type: worker processes, an integer in [1, `MAX_WORKERS`]."""
