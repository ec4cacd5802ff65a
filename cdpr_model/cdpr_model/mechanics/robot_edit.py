"""A robot file's text with some values changed, its comments and layout kept (a calibrated robot file)."""

from __future__ import annotations

import re
from dataclasses import dataclass

__all__ = ['KEYS', 'Change', 'edit_robot_text']

# parameter -> (top-level section, key): where a robot file holds each calibrated value
KEYS = {
    'axial_rigidity': ('cable_defaults', 'axial_rigidity'),
    'damping': ('cable_defaults', 'damping'),
    'inertia': ('actuator', 'inertia'),
    'dry_friction': ('actuator', 'dry_friction'),
    'viscous_friction': ('actuator', 'viscous_friction'),
    'mass': ('platform', 'mass'),
    'delay_ticks': ('control', 'delay_ticks'),
}


@dataclass(frozen=True)
class Change:
    """One value to write, and the comment to put after it (without ``#``)."""

    value: float | int
    comment: str


def _section(lines: list[str], name: str) -> tuple[int, int] | None:
    """(first line after ``name:``, end) of a top-level block, or None."""
    start = next((i for i, line in enumerate(lines) if re.match(rf'{name}:\s*(#.*)?$', line)), None)
    if start is None:
        return None
    end = next((i for i in range(start + 1, len(lines)) if re.match(r'\S', lines[i]) and not
                lines[i].startswith('#')), len(lines))
    return start + 1, end


def edit_robot_text(text: str, changes: dict[str, Change]) -> str:
    """``text`` (a robot file) with the values of :data:`KEYS` in ``changes`` replaced or added.

    Raises:
        ValueError: an unknown name, a block in flow style, or a cable with its own value of a cable
            parameter (one value is fitted for every cable).
    """
    lines = text.splitlines()
    for name, change in changes.items():
        if name not in KEYS:
            raise ValueError(f'no robot-file key for {name!r}; known: {sorted(KEYS)}')
        section, key = KEYS[name]
        if section == 'cable_defaults':
            cables = _section(lines, 'cables')
            if cables and any(re.search(rf'\b{key}\s*:', lines[i].split('#')[0]) for i in range(*cables)):
                raise ValueError(f'a cable of this robot file has its own {key}: one value is fitted for '
                                 'every cable, so set it in cable_defaults by hand')
        value = repr(int(change.value)) if name == 'delay_ticks' else repr(float(change.value))
        block = _section(lines, section)
        if block is None:
            if any(re.match(rf'{section}:', line) for line in lines):
                raise ValueError(f'the {section} block is not in block style; edit {key} by hand')
            lines += [f'{section}:', f'  {key}: {value}  # {change.comment}']
            continue
        first, end = block
        pattern = re.compile(rf'(\s+){key}:\s*[^#\s]+\s*(#.*)?$')
        at = next((i for i in range(first, end) if pattern.match(lines[i])), None)
        if at is not None:
            indent = pattern.match(lines[at]).group(1)  # type: ignore[union-attr]  # matched just above
            lines[at] = f'{indent}{key}: {value}  # {change.comment}'
            continue
        body = [i for i in range(first, end) if re.match(r'\s+\S', lines[i])]
        indent = re.match(r'\s+', lines[body[0]]).group(0) if body else '  '  # type: ignore[union-attr]
        lines.insert(body[-1] + 1 if body else first, f'{indent}{key}: {value}  # {change.comment}')
    return '\n'.join(lines) + '\n'
