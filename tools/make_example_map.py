"""Write the example occupancy map, ``src/sourceseek/scenarios/maps/lab.{pgm,yaml}`` (the
built-in ``tb3-map`` reads it; ``examples/maps`` links to it), as map_server saves one: a
4 m x 3 m lab at 5 cm a pixel with its walls, a door gap, a cabinet and a table's four legs, and
unknown space outside (``python tools/make_example_map.py``).
"""

from pathlib import Path

import numpy as np
from PIL import Image

OUT = Path(__file__).resolve().parent.parent / "src" / "sourceseek" / "scenarios" / "maps"
RES = 0.05  # m per pixel
FREE, WALL, UNKNOWN = 254, 0, 205  # map_saver's free, occupied and unknown values


def cells(x0: float, y0: float, x1: float, y1: float, rows: int) -> tuple[slice, slice]:
    """Pixels (row slice from the top, column slice) of the box [x0, x1] x [y0, y1] in m."""
    return slice(rows - round(y1 / RES), rows - round(y0 / RES)), slice(
        round(x0 / RES), round(x1 / RES)
    )


def main() -> None:
    width, height = 4.4, 3.4  # the image: the room and 0.2 m of unknown around it
    rows, cols = round(height / RES), round(width / RES)
    img = np.full((rows, cols), UNKNOWN, dtype=np.uint8)
    img[cells(0.2, 0.2, 4.2, 3.2, rows)] = WALL  # the walls' outer edge
    img[cells(0.3, 0.3, 4.1, 3.1, rows)] = FREE  # the floor inside 10 cm walls
    img[cells(4.1, 1.2, 4.2, 2.0, rows)] = FREE  # a door in the east wall (open to unknown)
    img[cells(0.3, 2.5, 1.1, 3.1, rows)] = WALL  # a cabinet in the north-west corner
    for x, y in ((2.5, 0.9), (3.5, 0.9), (2.5, 1.7), (3.5, 1.7)):  # a table's legs
        img[cells(x, y, x + 0.05, y + 0.05, rows)] = WALL
    OUT.mkdir(parents=True, exist_ok=True)
    Image.fromarray(img, mode="L").save(OUT / "lab.pgm")
    (OUT / "lab.yaml").write_text(
        "image: lab.pgm\nmode: trinary\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n"
        "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )


if __name__ == "__main__":
    main()
