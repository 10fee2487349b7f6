"""Plan a grasp on your own depth image (the same as ``rtg plan``), e.g.::

    python scripts/plan_grasp.py --depth depth.png --color color.png --intrinsics camera.intr --out out/plan
"""

from __future__ import annotations

import sys

from rtg.cli import main

if __name__ == "__main__":
    raise SystemExit(main(["plan", *sys.argv[1:]]))
