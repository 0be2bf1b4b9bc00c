"""Typed reading of one TOML profile, with errors that name the file and the key.

tomllib gives plain dicts; this wraps one table so that each value is fetched with its
type and range checked, and so that a key nobody asked for (usually a typo) is an error
rather than a silently ignored setting.
"""

from __future__ import annotations

from typing import Any

from ...errors import ProfileError

_MISSING: Any = object()


class Table:
    """One TOML table of a profile file; ``prefix`` is its dotted path for messages."""

    def __init__(self, data: dict[str, Any], source: str, prefix: str = "") -> None:
        self._data = data
        self._source = source
        self._prefix = prefix
        self._used: set[str] = set()

    def error(self, key: str, problem: str) -> ProfileError:
        """A ProfileError naming this file and ``key``."""
        return ProfileError(f"{self._source}: key '{self._prefix}{key}' {problem}")

    def _get(self, key: str, default: Any) -> Any:
        self._used.add(key)
        if key in self._data:
            return self._data[key]
        if default is _MISSING:
            raise self.error(key, "is missing")
        return default

    def number(
        self,
        key: str,
        default: float = _MISSING,
        *,
        minimum: float | None = None,
        maximum: float | None = None,
        above: float | None = None,
    ) -> float:
        """A float (TOML integers accepted) within the given bounds."""
        value = self._get(key, default)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(key, f"must be a number, got {value!r}")
        value = float(value)
        if minimum is not None and value < minimum:
            raise self.error(key, f"must be at least {minimum:g}, got {value:g}")
        if maximum is not None and value > maximum:
            raise self.error(key, f"must be at most {maximum:g}, got {value:g}")
        if above is not None and not value > above:
            raise self.error(key, f"must be above {above:g}, got {value:g}")
        return value

    def integer(self, key: str, default: int = _MISSING, *, minimum: int | None = None) -> int:
        """An integer, at least ``minimum``."""
        value = self._get(key, default)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(key, f"must be an integer, got {value!r}")
        if minimum is not None and value < minimum:
            raise self.error(key, f"must be at least {minimum}, got {value}")
        return value

    def boolean(self, key: str, default: bool = _MISSING) -> bool:
        """``true`` or ``false``."""
        value = self._get(key, default)
        if not isinstance(value, bool):
            raise self.error(key, f"must be true or false, got {value!r}")
        return value

    def string(self, key: str, default: str = _MISSING, *, choices: tuple[str, ...] = ()) -> str:
        """A string, one of ``choices`` when given."""
        value = self._get(key, default)
        if not isinstance(value, str):
            raise self.error(key, f"must be a string, got {value!r}")
        if choices and value not in choices:
            raise self.error(key, f"must be one of {', '.join(choices)}; got {value!r}")
        return value

    def numbers(self, key: str, default: list[float] = _MISSING, *, above: float | None = None) -> tuple[float, ...]:
        """An array of numbers, each above ``above`` when given."""
        value = self._get(key, default)
        if not isinstance(value, list) or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value):
            raise self.error(key, f"must be an array of numbers, got {value!r}")
        if above is not None and any(not v > above for v in value):
            raise self.error(key, f"values must all be above {above:g}, got {value!r}")
        return tuple(float(v) for v in value)

    def strings(self, key: str, default: list[str] = _MISSING) -> tuple[str, ...]:
        """An array of strings."""
        value = self._get(key, default)
        if not isinstance(value, list) or any(not isinstance(v, str) for v in value):
            raise self.error(key, f"must be an array of strings, got {value!r}")
        return tuple(value)

    def table(self, key: str, *, required: bool = False) -> "Table":
        """A sub-table; an empty one when absent and not ``required``."""
        value = self._get(key, _MISSING if required else {})
        if not isinstance(value, dict):
            raise self.error(key, f"must be a table ([{self._prefix}{key}]), got {value!r}")
        return Table(value, self._source, f"{self._prefix}{key}.")

    def has(self, key: str) -> bool:
        """Whether the file sets ``key`` (without marking it read)."""
        return key in self._data

    def finish(self) -> None:
        """Raise on keys that were never read: they are typos or belong elsewhere."""
        unknown = sorted(set(self._data) - self._used)
        if unknown:
            known = ", ".join(sorted(self._used))
            raise self.error(unknown[0], f"is not a known key here (known: {known})")
