"""Write ``models/nicol/collision_pairs.json``: the link pairs NICOL's SRDF marks as never in
collision (or adjacent), restricted to the links of the project's model and to pairs that involve
a moving right-arm link. The closed hand is one body (``r_palm``/``l_palm``) in the model, so a
pair with the palm is kept only if the SRDF disables it for the palm and for every finger link.

Reads ``../shared/reference/nicol/NICOL.srdf`` (outside the project); writes names only.
"""

from __future__ import annotations

import json
import os
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SRDF = ROOT.parent / "shared" / "reference" / "nicol" / "NICOL.srdf"
OUT = ROOT / "models" / "nicol" / "collision_pairs.json"

ARM = ["link1", "link2", "link3", "link4", "link5", "link6", "forearm", "palm_axis", "palm"]
MOVING = {f"r_{n}" for n in ARM[1:]}
STATIC = {
    "base_link", "chest_collision_link", "plate_link", "front_left_collision_link",
    "front_right_collision_link", "rear_left_collision_link", "rear_right_collision_link",
    "front_collision_link", "rear_collision_link", "left_collision_link", "right_collision_link",
    "realsense_link", "neck_link", "tilt_link", "face_link", "r_link1",
} | {f"l_{n}" for n in ARM}
FINGERS = [f"{f}{p}" for f in "TIMRL" for p in ("proximal", "middle", "tip", "bumper")]


def main() -> None:
    disabled = set()
    for el in ET.parse(SRDF).getroot().findall("disable_collisions"):
        disabled.add(frozenset((el.get("link1"), el.get("link2"))))

    def never(a: str, b: str) -> bool:
        def expand(link):
            if link in ("r_palm", "l_palm"):
                return [link] + [f"{link[0]}_{f}" for f in FINGERS]
            return [link]
        return all(frozenset((x, y)) in disabled for x in expand(a) for y in expand(b))

    links = sorted(MOVING | STATIC)
    pairs = []
    for i, a in enumerate(links):
        for b in links[i + 1:]:
            if (a in MOVING or b in MOVING) and never(a, b):
                pairs.append(sorted((a, b)))
    doc = {"note": "pairs excluded from collision checking (adjacent or never colliding per NICOL's "
                   "SRDF); written by tools/extract_collision_pairs.py", "pairs": pairs}
    tmp = OUT.with_suffix(".tmp")
    tmp.write_text(json.dumps(doc, indent=1))
    os.replace(tmp, OUT)
    print(f"wrote {len(pairs)} pairs to {OUT}")


if __name__ == "__main__":
    main()
