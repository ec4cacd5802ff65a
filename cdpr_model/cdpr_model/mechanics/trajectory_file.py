"""Desired-motion files for ``--trajectory``: YAML, SI units.

```yaml
start: [0.299, -0.047, 0.623]        # pose, m (and rad for 6 DOF)
settle: 2.0                           # s at rest before t = 0 (static compensation), default 2
segments:                             # rest-to-rest quintic segments (Eq. 18-19), in order
  - {goal: [0.299, -0.047, 1.123], duration: 1.5, pause: 0.5}   # m; s; s
  - {goal: [0.299, -0.047, 1.623], duration: 1.5, pause: 3.0}
```
"""

from __future__ import annotations

from pathlib import Path

import yaml

from cdpr_model.mechanics.trajectory import SampledTrajectory, Segment, sample_segments


def load_trajectory_file(path: str | Path, dt: float) -> SampledTrajectory:
    """Read a motion file and sample it at dt.

    Args:
        path: YAML file.
        dt: sampling period (the robot's dt_feedforward), s.

    Returns:
        The sampled trajectory.

    Raises:
        ValueError: unreadable file or missing/invalid keys (named in the message).
    """
    try:
        data = yaml.safe_load(Path(path).read_text(encoding='utf-8'))
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f'cannot read trajectory file {path}: {exc}') from exc
    if not isinstance(data, dict) or 'start' not in data or 'segments' not in data:
        raise ValueError(f'trajectory file {path}: needs keys start and segments')
    segs = []
    for i, seg in enumerate(data['segments'] or []):
        if not isinstance(seg, dict) or 'goal' not in seg or 'duration' not in seg:
            raise ValueError(f'trajectory file {path}: segments[{i}] needs goal and duration')
        segs.append(Segment(seg['goal'], float(seg['duration']), float(seg.get('pause', 0.0))))
    return sample_segments(data['start'], segs, dt, float(data.get('settle', 2.0)))
