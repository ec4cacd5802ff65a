"""``cdpr-bag-repair BAG``: rebuild the summary, footer and metadata.yaml of a bag whose recorder died."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from cdpr_bringup_scripts.bag_io import repair_bag


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point."""
    parser = argparse.ArgumentParser(prog='cdpr-bag-repair', description=__doc__)
    parser.add_argument('bag', type=Path, help='bag directory')
    args = parser.parse_args(argv)
    try:
        report = repair_bag(args.bag)
    except (FileNotFoundError, OSError) as exc:
        print(f'cdpr-bag-repair: error: {exc}', file=sys.stderr)
        return 2
    print(json.dumps(report, indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
