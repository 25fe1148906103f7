#!/usr/bin/python3
"""Plot sample trajectories of a pldm Two-Rooms dataset over its layout, with the dataset's statistics.

Reads the .npz with numpy alone (the documented format), so it doubles as the Python read example:

    d = numpy.load("good.npz")
    locations, actions, terminals = d["locations"], d["actions"], d["terminals"]
"""
import argparse
import json
import sys

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402


def trajectories(d):
    ends = np.flatnonzero(d["terminals"]) + 1
    starts = np.concatenate([[0], ends[:-1]])
    return [(s, e) for s, e in zip(starts, ends)]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dataset")
    ap.add_argument("--out", required=True, help="output PNG")
    ap.add_argument("--stats", help="JSON file (or '-') with pldm_dataset_stats output to print in the title")
    ap.add_argument("-n", type=int, default=24, help="trajectories to draw")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    d = np.load(args.dataset)
    meta = json.loads(str(d["metadata"])) if "metadata" in d.files else {}
    g = meta.get("generator", {}).get("geometry", {})
    size = g.get("img_size", 65)
    lo = g.get("border_wall_loc", 5) - 1
    hi = size - g.get("border_wall_loc", 5)
    wl = g.get("wall_x", 32) - g.get("wall_width", 3) // 2
    wr = g.get("wall_x", 32) + g.get("wall_width", 3) // 2
    db = g.get("door_y", 10) - g.get("door_space", 4)
    dt = g.get("door_y", 10) + g.get("door_space", 4)

    stats = None
    if args.stats:
        text = sys.stdin.read() if args.stats == "-" else open(args.stats).read()
        stats = json.loads(text.strip().splitlines()[-1])

    trajs = trajectories(d)
    rng = np.random.default_rng(args.seed)
    pick = rng.choice(len(trajs), size=min(args.n, len(trajs)), replace=False)
    loc = d["locations"]

    fig, ax = plt.subplots(figsize=(6.4, 6.8), dpi=120)
    # Physical collision geometry: free space is the open box (lo, hi); the wall slab spans [wl, wr] outside the door.
    wall = dict(color="0.25", lw=0)
    ax.add_patch(Rectangle((lo - 1, lo - 1), hi - lo + 2, 1, **wall))
    ax.add_patch(Rectangle((lo - 1, hi), hi - lo + 2, 1, **wall))
    ax.add_patch(Rectangle((lo - 1, lo - 1), 1, hi - lo + 2, **wall))
    ax.add_patch(Rectangle((hi, lo - 1), 1, hi - lo + 2, **wall))
    ax.add_patch(Rectangle((wl, lo), wr - wl, db - lo, **wall))
    ax.add_patch(Rectangle((wl, dt), wr - wl, hi - dt, **wall))
    cmap = plt.get_cmap("tab20")
    for k, i in enumerate(pick):
        s, e = trajs[i]
        xy = loc[s:e]
        ax.plot(xy[:, 0], xy[:, 1], "-", lw=1.0, color=cmap(k % 20), alpha=0.9)
        ax.plot(xy[0, 0], xy[0, 1], "o", ms=3.5, color=cmap(k % 20))
    ax.set_xlim(-0.5, size - 0.5)
    ax.set_ylim(size - 0.5, -0.5)  # image convention: y grows downward
    ax.set_aspect("equal")
    ax.set_xlabel("x (px)")
    ax.set_ylabel("y (px, image rows)")
    name = meta.get("generator", {}).get("name", args.dataset)
    title = f"{name}: {len(pick)} of {len(trajs)} trajectories (dots = starts)"
    if stats:
        title += (f"\n{stats['transitions']:,} transitions, door-passing {100 * stats['door_passing_fraction']:.1f} %,"
                  f" mean spread {stats['mean_max_pairwise_distance_px']:.1f} px")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
