#!/usr/bin/python3
"""Trains a small 2-D keypoint regressor on depth synthesized on the fly (CPU, a few minutes).

Each step draws fresh poses from handsynth's prior sampler (random hand shapes, both hands),
renders them from sampled cameras framed on the hand (fit) at 64 x 64 inside the data loader
(handsynth.torch.SynthesizedDataset, no disk in between), and regresses the 21 keypoints'
pixel positions from depth. The loss printed every 25 steps goes down.

    /usr/bin/python3 python/examples/train_keypoints.py --steps 300 --workers 2
"""

import argparse
import time

import torch
from torch import nn
from torch.utils.data import DataLoader

import handsynth
from handsynth.torch import SynthesizedDataset

SIZE = 64


class KeypointNet(nn.Module):
    """Depth (1, 64, 64) -> 21 keypoints (x, y) in [0, 1] image units."""

    def __init__(self):
        super().__init__()

        def block(cin, cout):
            return nn.Sequential(nn.Conv2d(cin, cout, 3, padding=1), nn.BatchNorm2d(cout),
                                 nn.ReLU(inplace=True), nn.MaxPool2d(2))

        self.features = nn.Sequential(block(1, 16), block(16, 32), block(32, 64), block(64, 64))
        self.head = nn.Sequential(nn.Flatten(), nn.Linear(64 * 4 * 4, 256), nn.ReLU(inplace=True),
                                  nn.Linear(256, 42))

    def forward(self, depth):
        return self.head(self.features(depth)).view(-1, 21, 2)


def normalize_depth(depth):
    """Hand depth relative to its nearest point, in decimetres; background 0 -> 1."""
    hand = depth > 0
    big = torch.where(hand, depth, torch.full_like(depth, 1e9))
    near = big.flatten(1).min(dim=1).values.view(-1, 1, 1, 1)
    return torch.where(hand, (depth - near) / 100.0, torch.ones_like(depth))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--batch", type=int, default=32)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--lr", type=float, default=2e-3)
    args = parser.parse_args()

    torch.manual_seed(args.seed)
    data = SynthesizedDataset(
        length=args.steps * args.batch, seed=args.seed, mode="prior",
        sampler={"shapes": "sample", "max_penetration_mm": 0},
        synthesizer={"tess": 6, "backend": "tbb", "hand": "both"},
        render={"views": 1, "camera_setup": "sphere", "fit": 0.8, "height": SIZE,
                "width": SIZE, "camera_seed": args.seed},
        block=args.batch)
    loader = DataLoader(data, batch_size=args.batch, num_workers=args.workers)
    model = KeypointNet()
    opt = torch.optim.Adam(model.parameters(), lr=args.lr)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=args.lr, total_steps=args.steps)
    start = time.time()
    running = None
    for step, batch in enumerate(loader, start=1):
        target = batch["keypoints_2d"] / SIZE  # pixels -> [0, 1]
        ok = torch.isfinite(target).all(dim=-1)  # keypoints in front of the camera
        pred = model(normalize_depth(batch["depth"]))
        loss = ((pred - torch.nan_to_num(target)) ** 2).sum(-1)[ok].mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
        running = loss.item() if running is None else 0.9 * running + 0.1 * loss.item()
        if step % 25 == 0 or step == 1:
            # Mean keypoint error in pixels, from the smoothed squared error.
            print(f"step {step:4d}  loss {running:.5f}  (~{SIZE * running ** 0.5:.1f} px)  "
                  f"{time.time() - start:5.1f} s", flush=True)
        if step >= args.steps:
            break
    print(f"done: {step} steps of {args.batch} synthesized samples in {time.time() - start:.1f} s "
          f"(handsynth {handsynth.__version__})")


if __name__ == "__main__":
    main()
