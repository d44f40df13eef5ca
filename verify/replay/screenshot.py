"""Screenshot of a replay page at one time, e.g. the README's docs/replay.png:

    .venv/bin/python verify/replay/screenshot.py out/reproduce/case_a/replay_paper_vs_optimal.html \
        docs/replay.png --time 0.7 --layout side
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from browser import Browser  # noqa: E402


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("page", type=Path)
    p.add_argument("png", type=Path)
    p.add_argument("--time", type=float, default=0.0, help="time to show, s")
    p.add_argument("--layout", choices=["overlay", "side"], default="overlay")
    p.add_argument("--size", default="1400x900", help="window size, px")
    a = p.parse_args()
    width, height = (int(v) for v in a.size.split("x"))
    with Browser(width, height) as b:
        b.open(a.page.resolve().as_uri(), "window.replay && window.replay.ready")
        b.evaluate(f"(() => {{ const l = document.getElementById('layout'); l.value = '{a.layout}';"
                   " l.dispatchEvent(new Event('change')); })()")
        shown = b.evaluate(f"window.replay.seek({a.time})")
        b.screenshot(a.png)
        if b.errors:
            print(f"page errors: {b.errors}", file=sys.stderr)
            return 1
    print(f"{a.png}: t = {shown} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
