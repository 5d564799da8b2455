#!/usr/bin/env python3
"""Makes the built-in image maps and the maze's scenario (Python 3 standard library only).

    python3 assets/maps/make_maps.py

writes, beside this script, `maze.png` + `maze.yaml` (a map_server pair: a 50 m x 50 m maze of
10 x 10 cells of 5 m, 1000 x 1000 pixels at 0.05 m) and `office.png` (a 30 m x 16 m floor plan,
600 x 320 pixels at 0.05 m: a corridor split by a wall with a 1.3 m doorway, offices and a hall), and
`../scenarios/maze.toml`, whose path is the maze's solution from its lower-left cell to its
upper-right one. Black pixels are walls (occupied), white ones free, as map_server reads them with
`negate: 0`. The output is the same on every run (the maze's seed is fixed).
"""

import os
import random
import struct
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))
RES = 0.05  # m per pixel
FREE, WALL = 255, 0


class Canvas:
    """A grey image addressed in world metres from its lower-left corner (y up)."""

    def __init__(self, width_m, height_m):
        self.w = round(width_m / RES)
        self.h = round(height_m / RES)
        self.px = bytearray([FREE]) * (self.w * self.h)

    def box(self, x0, y0, x1, y1, value=WALL):
        """Fills the world rectangle [x0, x1] x [y0, y1] (m), clipped to the image."""
        c0, c1 = max(0, round(x0 / RES)), min(self.w, round(x1 / RES))
        r0, r1 = max(0, round(y0 / RES)), min(self.h, round(y1 / RES))
        for r in range(r0, r1):
            row = (self.h - 1 - r) * self.w  # image row 0 is the top
            self.px[row + c0:row + c1] = bytes([value]) * (c1 - c0)

    def write_png(self, path):
        raw = b"".join(b"\x00" + bytes(self.px[y * self.w:(y + 1) * self.w]) for y in range(self.h))

        def chunk(kind, data):
            return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

        header = struct.pack(">IIBBBBB", self.w, self.h, 8, 0, 0, 0, 0)  # 8-bit grey
        png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")
        with open(path, "wb") as f:
            f.write(png)


def maze():
    n, cell, wall = 10, 5.0, 0.3
    rng = random.Random(22)
    # Depth-first carving: open[(c, r, d)] for the passages between cells.
    seen, passages, stack = {(0, 0)}, set(), [(0, 0)]
    while stack:
        c, r = stack[-1]
        nbrs = [(c + dc, r + dr) for dc, dr in ((1, 0), (-1, 0), (0, 1), (0, -1))
                if 0 <= c + dc < n and 0 <= r + dr < n and (c + dc, r + dr) not in seen]
        if not nbrs:
            stack.pop()
            continue
        nxt = nbrs[rng.randrange(len(nbrs))]
        passages.add(frozenset(((c, r), nxt)))
        seen.add(nxt)
        stack.append(nxt)
    canvas = Canvas(n * cell, n * cell)
    half = wall / 2
    for i in range(n + 1):
        for j in range(n):
            # The wall west of cell (i, j) and the one south of cell (j, i), unless a passage opens it.
            if i in (0, n) or frozenset(((i - 1, j), (i, j))) not in passages:
                canvas.box(i * cell - half, j * cell - half, i * cell + half, (j + 1) * cell + half)
            if i in (0, n) or frozenset(((j, i - 1), (j, i))) not in passages:
                canvas.box(j * cell - half, i * cell - half, (j + 1) * cell + half, i * cell + half)
    canvas.write_png(os.path.join(HERE, "maze.png"))
    with open(os.path.join(HERE, "maze.yaml"), "w") as f:
        f.write("# Made by make_maps.py: a 50 m x 50 m maze, 10 x 10 cells of 5 m.\n")
        f.write("image: maze.png\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n")
        f.write("occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n")
    # The solution, breadth first from the lower-left cell to the upper-right one.
    goal, prev, queue = (n - 1, n - 1), {(0, 0): None}, [(0, 0)]
    for here in queue:
        c, r = here
        for nxt in ((c + 1, r), (c - 1, r), (c, r + 1), (c, r - 1)):
            if nxt not in prev and frozenset((here, nxt)) in passages:
                prev[nxt] = here
                queue.append(nxt)
    cells = [goal]
    while prev[cells[-1]] is not None:
        cells.append(prev[cells[-1]])
    cells.reverse()
    centre = [((c + 0.5) * cell, (r + 0.5) * cell) for c, r in cells]
    # Only the corners: the cells where the direction changes, and the goal.
    path = [p for k, p in enumerate(centre[1:], 1)
            if k == len(centre) - 1 or (centre[k + 1][0] - p[0], centre[k + 1][1] - p[1]) != (p[0] - centre[k - 1][0], p[1] - centre[k - 1][1])]
    (x0, y0), (x1, y1) = centre[0], centre[1]
    dx, dy = (x1 - x0) / cell, (y1 - y0) / cell
    import math
    heading = math.atan2(dy, dx)
    lead = (x0 + dx, y0 + dy)
    f1 = (x0 - 0.5 * dx - dy, y0 - 0.5 * dy + dx)
    f2 = (x0 - 0.5 * dx + dy, y0 - 0.5 * dy - dx)
    fmt = lambda v: f"{v:.4f}".rstrip("0").rstrip(".")
    pts = ", ".join(f"[{fmt(x)}, {fmt(y)}]" for x, y in path)
    with open(os.path.join(HERE, "..", "scenarios", "maze.toml"), "w") as f:
        f.write(f"""# Made by assets/maps/make_maps.py (the path is the maze's solution): edit the script, not this file.
name = "maze"
description = "a 50 m x 50 m maze from an image (map_server YAML + PNG): the formation follows its solution"
duration = 1200.0

[map]
yaml = "../maps/maze.yaml"

[[teams]]
leader = [{fmt(lead[0])}, {fmt(lead[1])}, {fmt(heading)}]
followers = [[{fmt(f1[0])}, {fmt(f1[1])}, {fmt(heading)}], [{fmt(f2[0])}, {fmt(f2[1])}, {fmt(heading)}]]
path = [{pts}]
""")


def office():
    c = Canvas(30.0, 16.0)
    t = 0.2  # wall thickness, m
    # Outer walls.
    c.box(0, 0, 30, t)
    c.box(0, 16 - t, 30, 16)
    c.box(0, 0, t, 16)
    c.box(30 - t, 0, 30, 16)
    # The corridor, y 6.5 to 9.5, between two rows of rooms; doors 1 m wide into each office.
    for y in (6.5 - t, 9.5):
        for x0, x1 in ((0, 3.0), (4.0, 9.0), (10.0, 15.0), (16.0, 21.0), (22.0, 24.0)):
            c.box(x0, y, x1, y + t)
    # The hall, north-east: open to the corridor over 3 m (x 24 to 27), walled beyond.
    c.box(27.0, 9.5, 30, 9.5 + t)
    c.box(27.0, 6.5 - t, 30, 6.5)
    # Office partitions, south and north.
    for x in (6.0, 12.0, 18.0):
        c.box(x, 0, x + t, 6.5 - t)
        c.box(x, 9.5 + t, x + t, 16)
    c.box(24.0, 9.5 + t, 24.0 + t, 16)
    c.box(24.0, 0, 24.0 + t, 6.5 - t)
    # A cross wall in the corridor at x = 13 with a 1.3 m doorway (y 7.35 to 8.65): the formation shrinks.
    c.box(13.0, 6.5, 13.0 + t, 7.35)
    c.box(13.0, 8.65, 13.0 + t, 9.5)
    # Desks in the offices and a table in the hall.
    for x in (1.5, 7.5, 13.5, 19.5):
        c.box(x, 2.0, x + 2.5, 3.0)
        c.box(x, 12.5, x + 2.5, 13.5)
    c.box(27.8, 11.5, 29.3, 12.5)
    c.write_png(os.path.join(HERE, "office.png"))


if __name__ == "__main__":
    maze()
    office()
