"""User text made safe for a terminal: names, paths and file contents shown as they are.

A tree's node names, file paths and the contents of bad files reach the terminal in messages.
:func:`printable` shows every character that would act instead of being seen — control
characters (an escape sequence can recolour or clear the screen) and the bidirectional
controls that reorder what follows (``U+202E`` makes ``txt.exe`` read ``exe.txt``) — as a
visible escape, ``\\u202e``, and leaves all other text alone. The command line prints user
text through it and never through rich's markup or emoji codes (``:smile:`` stays as written).
"""

from __future__ import annotations

import re
import unicodedata

_KEEP = frozenset("\n\t")
_BIDI = frozenset("\u061c\u200e\u200f\u202a\u202b\u202c\u202d\u202e\u2066\u2067\u2068\u2069")
_UNSAFE = re.compile(r"[\x00-\x08\x0b-\x1f\x7f-\x9f\u061c\u200b-\u200f\u2028-\u202e"
                     r"\u2060-\u2069\ufeff\ufff9-\ufffb]")


def _code(ch: str) -> str:
    code = ord(ch)
    if code < 0x100:
        return f"\\x{code:02x}"
    return f"\\u{code:04x}" if code < 0x10000 else f"\\U{code:08x}"


def _escape(match: re.Match[str]) -> str:
    return _code(match.group())


def printable(text: str) -> str:
    """``text`` with every control, bidirectional-control and invisible format character shown
    as an escape (``\\x1b``, ``\\u202e``); newlines and tabs stay."""
    if text.isprintable() and not any(ch in _BIDI for ch in text):
        return text
    out = _UNSAFE.sub(_escape, text)
    # anything else unicodedata calls a control or format character
    return "".join(
        ch if ch in _KEEP or unicodedata.category(ch) not in ("Cc", "Cf") else _code(ch)
        for ch in out)
