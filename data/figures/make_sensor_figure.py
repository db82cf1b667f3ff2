#!/usr/bin/python3
"""Compose data/figures/sensors.png from the program's previews: the depth halves of
`generate --poses data/gestures.csv --camera data/figures/sensor_camera.json --preview
--sensor NAME` runs, clean (ideal) then each sensor, for the gestures `fist` and `three`, each
cropped to the hand and enlarged 2x (nearest neighbour: the pixels as written). Usage:
make_sensor_figure.py RUN_PREFIX OUT.png, where RUN_PREFIX_<sensor> are the runs."""
import sys
from PIL import Image

prefix, out = sys.argv[1], sys.argv[2]
order = ["open", "fist", "point", "pinch", "ok", "v", "thumbs_up", "call_me", "rock", "three"]
sensors = sys.argv[3:] or ["ideal", "kinect-v1", "kinect-azure", "realsense-d435", "nguyen"]
crops = {"fist": (60, 120, 240, 300), "three": (40, 20, 250, 300)}
rows = []
for gesture, box in crops.items():
    row = []
    for s in sensors:
        im = Image.open(f"{prefix}_{s}/previews/{order.index(gesture):06d}.png").convert("RGB")
        w, h = im.size
        depth = im.crop((w // 2, 0, w, h)).crop(box)
        row.append(depth.resize((depth.width * 2, depth.height * 2), Image.NEAREST))
    rows.append(row)
width = max(sum(i.width for i in row) + 4 * (len(row) - 1) for row in rows)
height = sum(row[0].height for row in rows) + 4 * (len(rows) - 1)
sheet = Image.new("RGB", (width, height), (0, 0, 0))
y = 0
for row in rows:
    x = 0
    for i in row:
        sheet.paste(i, (x, y))
        x += i.width + 4
    y += row[0].height + 4
sheet.save(out, optimize=True)
