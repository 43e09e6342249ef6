"""Line numbers of the keys in a TOML document, for error messages.

:mod:`tomllib` parses TOML but forgets where each value came from. :func:`key_lines` makes a
second, lighter pass over a document that ``tomllib`` has already accepted and records the
line on which every table, key and array element starts, keyed by its path:
``("obstacles", 2, "points", 3)`` is the fourth point of the third ``[[obstacles]]`` table.
It does not validate anything: feed it only text that ``tomllib.loads`` accepted.
"""

from __future__ import annotations

Path = tuple[str | int, ...]

_BARE = set("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-")


def format_path(path: Path) -> str:
    """``("obstacles", 2, "radius")`` -> ``"obstacles[2].radius"``."""
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + part
    return out or "(top)"


class _Scanner:
    def __init__(self, text: str) -> None:
        self.text = text
        self.i = 0
        self.line = 1
        self.lines: dict[Path, int] = {}
        self.arrays: dict[Path, int] = {}

    # -- low level ------------------------------------------------------------------
    def peek(self, k: int = 0) -> str:
        j = self.i + k
        return self.text[j] if j < len(self.text) else ""

    def advance(self, k: int = 1) -> None:
        for _ in range(k):
            if self.peek() == "\n":
                self.line += 1
            self.i += 1

    def skip_space(self, newlines: bool) -> None:
        while self.i < len(self.text):
            c = self.peek()
            if c in " \t\r" or (newlines and c == "\n"):
                self.advance()
            elif c == "#":
                while self.i < len(self.text) and self.peek() != "\n":
                    self.advance()
            else:
                return

    def skip_string(self) -> str:
        quote = self.peek()
        triple = self.text.startswith(quote * 3, self.i)
        start = self.i
        self.advance(3 if triple else 1)
        while self.i < len(self.text):
            if quote == '"' and self.peek() == "\\":
                self.advance(2)
                continue
            if triple and self.text.startswith(quote * 3, self.i):
                self.advance(3)
                while self.peek() == quote:  # up to two quotes may end the content
                    self.advance()
                break
            if not triple and self.peek() == quote:
                self.advance()
                break
            self.advance()
        raw = self.text[start : self.i]
        return raw[3:-3] if triple else raw[1:-1]

    def read_key(self) -> list[str]:
        parts: list[str] = []
        while True:
            self.skip_space(newlines=False)
            if self.peek() in "\"'":
                parts.append(self.skip_string())
            else:
                start = self.i
                while self.peek() in _BARE and self.peek():
                    self.advance()
                parts.append(self.text[start : self.i])
            self.skip_space(newlines=False)
            if self.peek() == ".":
                self.advance()
                continue
            return parts

    # -- structure ----------------------------------------------------------------
    def resolve(self, parts: list[str]) -> Path:
        out: list[str | int] = []
        for part in parts:
            out.append(part)
            if tuple(out) in self.arrays:
                out.append(self.arrays[tuple(out)])
        return tuple(out)

    def value(self, path: Path) -> None:
        self.skip_space(newlines=False)
        c = self.peek()
        if c == "[":
            self.advance()
            index = 0
            while True:
                self.skip_space(newlines=True)
                if self.peek() in ("]", ""):
                    self.advance()
                    return
                self.lines.setdefault(path + (index,), self.line)
                self.value(path + (index,))
                self.skip_space(newlines=True)
                if self.peek() == ",":
                    self.advance()
                    index += 1
        elif c == "{":
            self.advance()
            while True:
                self.skip_space(newlines=False)
                if self.peek() in ("}", ""):
                    self.advance()
                    return
                if self.peek() == ",":
                    self.advance()
                    continue
                key = self.read_key()
                self.lines.setdefault(path + tuple(key), self.line)
                if self.peek() == "=":
                    self.advance()
                self.value(path + tuple(key))
        elif c in "\"'":
            self.skip_string()
        else:
            while self.peek() and self.peek() not in ",]}\n#":
                self.advance()

    def run(self) -> dict[Path, int]:
        table: Path = ()
        while True:
            self.skip_space(newlines=True)
            if self.i >= len(self.text):
                return self.lines
            if self.peek() == "[":
                is_array = self.peek(1) == "["
                self.advance(2 if is_array else 1)
                parts = self.read_key()
                self.advance(2 if is_array else 1)
                if is_array:
                    prefix = self.resolve(parts[:-1]) + (parts[-1],)
                    self.arrays[prefix] = self.arrays.get(prefix, -1) + 1
                    self.lines.setdefault(prefix, self.line)
                    table = prefix + (self.arrays[prefix],)
                else:
                    table = self.resolve(parts)
                self.lines.setdefault(table, self.line)
                continue
            key = self.read_key()
            path = table + tuple(key)
            self.lines.setdefault(path, self.line)
            if self.peek() == "=":
                self.advance()
            self.value(path)


def key_lines(text: str) -> dict[Path, int]:
    """Map every table, key and array element of ``text`` to its 1-based line number."""
    return _Scanner(text).run()


def line_of(lines: dict[Path, int], path: Path) -> int:
    """The line of ``path``, or of its nearest recorded ancestor (1 if none)."""
    for k in range(len(path), 0, -1):
        if path[:k] in lines:
            return lines[path[:k]]
    return 1
