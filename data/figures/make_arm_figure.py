#!/usr/bin/python3
"""Compose data/figures/arm.png from the program's previews: the first view of the first four
poses of two `generate --views` runs, the stub forearm (top row) and the long arm (bottom).
Usage: make_arm_figure.py STUB_RUN LONG_RUN OUT.png"""
import sys
from PIL import Image

stub, longer, out = sys.argv[1:4]
rows = []
for run in (stub, longer):
    rows.append([Image.open(f"{run}/previews/{i:06d}.png").convert("RGB") for i in range(4)])
w, h = rows[0][0].size
sheet = Image.new("RGB", (4 * w + 3 * 4, 2 * h + 4), (0, 0, 0))
for r, row in enumerate(rows):
    for c, im in enumerate(row):
        sheet.paste(im, (c * (w + 4), r * (h + 4)))
sheet.save(out)
