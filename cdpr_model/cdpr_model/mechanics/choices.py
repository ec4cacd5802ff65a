"""Named choices (modes, laws, models): a string checked against its ``StrEnum``, with a clear error."""

from __future__ import annotations

from enum import StrEnum
from typing import TypeVar

__all__ = ['parse_choice']

E = TypeVar('E', bound=StrEnum)


def parse_choice(kind: type[E], value: str, what: str) -> E:
    """``value`` as a member of ``kind``.

    Args:
        kind: the enum of the choices.
        value: the name given.
        what: what the choice is, for the error ('cable law').

    Returns:
        The member.

    Raises:
        ValueError: an unknown name, naming the known ones.
    """
    try:
        return kind(value)
    except ValueError:
        raise ValueError(f'unknown {what} {value!r}; known: {", ".join(kind)}') from None
