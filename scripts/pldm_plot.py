#!/usr/bin/python3
"""Plots for pldm: `dataset` draws sample trajectories of a Two-Rooms dataset over its layout with its statistics;
`eval` draws an evaluation report's episodes (start, goal, actual path, planned path through the probe);
`latent` draws latent goal-cost maps written by pldm_latent_map; `sweep` draws a pldm_experiment results.json in the
paper's style (success against the knob, mean and standard error over training seeds, seeds as dots); `maze` draws
a pldm_eval report's trials over their layouts; `maze_dmin` plots success against D_min (the paper's OOD
figure) from one or more OOD reports; `curve` plots success against training updates (a learning curve) from
reports of a run's snapshots; `chase` plots success against the chaser's speed and the distance over time from
chase reports (`eval` draws their episodes with the chaser's path).

Datasets are read with numpy alone (the documented format), so this doubles as the Python read example:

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

DEFAULT_GEOMETRY = dict(img_size=65, border_wall_loc=5, wall_x=32, wall_width=3, door_y=10, door_space=4)


def draw_layout(ax, g):
    """Physical collision geometry: free space is the open box (lo, hi); the wall slab spans [wl, wr] outside the door."""
    g = {**DEFAULT_GEOMETRY, **(g or {})}
    size = g["img_size"]
    lo, hi = g["border_wall_loc"] - 1, size - g["border_wall_loc"]
    wl, wr = g["wall_x"] - g["wall_width"] // 2, g["wall_x"] + g["wall_width"] // 2
    db, dt = g["door_y"] - g["door_space"], g["door_y"] + g["door_space"]
    wall = dict(color="0.25", lw=0)
    for r in [((lo - 1, lo - 1), hi - lo + 2, 1), ((lo - 1, hi), hi - lo + 2, 1), ((lo - 1, lo - 1), 1, hi - lo + 2),
              ((hi, lo - 1), 1, hi - lo + 2), ((wl, lo), wr - wl, db - lo), ((wl, dt), wr - wl, hi - dt)]:
        ax.add_patch(Rectangle(*r, **wall))
    ax.set_xlim(-0.5, size - 0.5)
    ax.set_ylim(size - 0.5, -0.5)  # image convention: y grows downward
    ax.set_aspect("equal")
    ax.set_xlabel("x (px)")
    ax.set_ylabel("y (px, image rows)")


def cmd_dataset(args):
    d = np.load(args.dataset)
    meta = json.loads(str(d["metadata"])) if "metadata" in d.files else {}
    stats = None
    if args.stats:
        text = sys.stdin.read() if args.stats == "-" else open(args.stats).read()
        stats = json.loads(text.strip().splitlines()[-1])
    ends = np.flatnonzero(d["terminals"]) + 1
    trajs = list(zip(np.concatenate([[0], ends[:-1]]), ends))
    pick = np.random.default_rng(args.seed).choice(len(trajs), size=min(args.n, len(trajs)), replace=False)
    loc = d["locations"]
    fig, ax = plt.subplots(figsize=(6.4, 6.8), dpi=120)
    draw_layout(ax, meta.get("generator", {}).get("geometry"))
    cmap = plt.get_cmap("tab20")
    for k, i in enumerate(pick):
        s, e = trajs[i]
        xy = loc[s:e]
        ax.plot(xy[:, 0], xy[:, 1], "-", lw=1.0, color=cmap(k % 20), alpha=0.9)
        ax.plot(xy[0, 0], xy[0, 1], "o", ms=3.5, color=cmap(k % 20))
    name = meta.get("generator", {}).get("name", args.dataset)
    title = f"{name}: {len(pick)} of {len(trajs)} trajectories (dots = starts)"
    if stats:
        title += (f"\n{stats['transitions']:,} transitions, door-passing {100 * stats['door_passing_fraction']:.1f} %,"
                  f" mean spread {stats['mean_max_pairwise_distance_px']:.1f} px")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(args.out)
    print(f"wrote {args.out}")


def cmd_eval(args):
    rep = json.load(open(args.report))
    runs = rep.get("runs", [rep])
    episodes = [e for e in runs[0]["episode_results"] if "path" in e]
    if not episodes:
        sys.exit("the report holds no recorded paths (eval.record_paths = 0)")
    cols = min(4, len(episodes))
    rows = (len(episodes) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 3.4 * rows), dpi=110, squeeze=False)
    for ax, e in zip(axes.flat, episodes):
        draw_layout(ax, rep.get("geometry"))
        p = np.asarray(e["path"])
        ax.plot(p[:, 0], p[:, 1], "-", color="tab:blue", lw=1.2, label="actual")
        if e.get("planned_path"):
            q = np.asarray(e["planned_path"])
            ax.plot(q[:, 0], q[:, 1], "--", color="tab:orange", lw=1.0, label="first plan (probe)")
        ax.plot(*e["start"], "o", color="tab:green", ms=5, label="start")
        if e.get("target_path"):  # the chase: the chaser's path, and where it caught the agent
            c = np.asarray(e["target_path"])
            ax.plot(c[:, 0], c[:, 1], "-", color="tab:red", lw=1.0, label="chaser")
            ax.plot(*e["goal"], "s", color="tab:red", ms=4, label="chaser start")
            k = e.get("steps_to_failure", -1)
            if 0 <= k < len(p):
                ax.plot(p[k, 0], p[k, 1], "x", color="black", ms=8, mew=2, label="caught")
        else:
            ax.plot(*e["goal"], "*", color="tab:red", ms=9, label="goal")
        ax.set_title(("success" if e["success"] else "fail") + f", min dist {e['min_distance']:.1f} px", fontsize=8)
        ax.set_xlabel("")
        ax.set_ylabel("")
    for ax in list(axes.flat)[len(episodes):]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=6, loc="lower left")
    fig.suptitle(f"success {100 * rep['success_rate']:.1f} % over {rep['episodes']} episodes, "
                 f"re-plan median {rep['replan_ms_median']:.1f} ms", fontsize=10)
    fig.tight_layout()
    fig.savefig(args.out)
    print(f"wrote {args.out}")


def cmd_latent(args):
    fig, axes = plt.subplots(1, len(args.csv), figsize=(4.6 * len(args.csv), 4.4), dpi=110, squeeze=False)
    for ax, path, label in zip(axes.flat, args.csv, args.labels or args.csv):
        header = open(path).readline()
        d = np.loadtxt(path, delimiter=",", comments="#")
        lo = int(header.split("y = ")[1].split("..")[0])
        hi = lo + d.shape[0] - 1
        goal = [float(v) for v in header.rsplit("goal ", 1)[1].split()]
        im = ax.imshow(d, extent=(lo - 0.5, hi + 0.5, hi + 0.5, lo - 0.5), cmap="viridis")
        ax.plot(*goal, "r*", ms=10)
        ax.set_title(f"{label}: latent goal cost", fontsize=9)
        ax.set_xlabel("x (px)")
        ax.set_ylabel("y (px)")
        fig.colorbar(im, ax=ax, shrink=0.8)
    fig.tight_layout()
    fig.savefig(args.out)
    print(f"wrote {args.out}")


def _paper_value(text):
    """The paper's number for a point ("97.8 +- 0.7", "~80") as a float percentage, or None."""
    try:
        return float(str(text).replace("~", "").split("+-")[0].split("±")[0].strip())
    except ValueError:
        return None


def _paper_by_method(text):
    """{method: value} of a per-method paper entry ("CRL 89.3, PLDM 97.8"), else {}."""
    out = {}
    for item in str(text).split(","):
        words = item.split()
        if len(words) == 2 and not words[0][0].isdigit():
            v = _paper_value(words[1])
            if v is not None:
                out[words[0].lower()] = v
    return out


def cmd_sweep(args):
    r = json.load(open(args.results))
    # One line per method; a results.json of an older sweep has only `points` (PLDM's).
    methods = r.get("methods") or [{"name": "pldm", "points": r["points"]}]
    methods = [m for m in methods if m["points"]]
    if not methods:
        sys.exit("results.json holds no finished points")
    fig, ax = plt.subplots(figsize=(5.2, 3.8), dpi=120)
    for k, meth in enumerate(methods):
        pts, color = meth["points"], f"C{k}"
        name = "PLDM" if meth["name"] == "pldm" else meth["name"]
        x = np.array([p["x"] for p in pts], dtype=float)
        m = np.array([100 * p["success_mean"] for p in pts])
        e = np.array([100 * p["success_stderr"] for p in pts])
        ax.errorbar(x, m, yerr=e, fmt="o-", color=color, capsize=3, label=f"{name} here ({len(r['seeds'])} seeds)")
        for p in pts:
            ax.plot([p["x"]] * len(p["runs"]), [100 * q["success_rate"] for q in p["runs"]], ".", color=color,
                    alpha=0.35)
    pts = methods[0]["points"]
    per_method = any(_paper_by_method(p.get("paper", "")) for p in pts)
    if per_method:  # the paper's value of each method, as open squares in its colour
        for k, meth in enumerate(methods):
            vals = [(p["x"], _paper_by_method(p.get("paper", "")).get(meth["name"])) for p in meth["points"]]
            vals = [v for v in vals if v[1] is not None]
            if vals:
                ax.plot(*zip(*vals), "s", color=f"C{k}", mfc="none", ms=8,
                        label="paper" if k == 0 else None)
    paper = [(p["x"], _paper_value(p["paper"])) for p in pts if "paper" in p and _paper_value(p["paper"]) is not None]
    if paper and not per_method:
        ax.plot(*zip(*paper), "s--", color="C3", mfc="none", label="PLDM, paper")
    if r.get("log_x"):
        ax.set_xscale("log")
    x = np.array([p["x"] for p in pts], dtype=float)
    ax.set_xticks(x)
    ax.set_xticklabels([p["label"] for p in pts], rotation=30 if len(pts) > 5 else 0)
    ax.set_ylim(-3, 103)
    ax.set_xlabel(r.get("knob", "knob"))
    ax.set_ylabel("success rate (%)")
    ax.set_title(r.get("name", ""), fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out)
    print(f"wrote {args.out}")


def draw_maze(ax, key):
    """A PointMaze layout key (rows joined by a backslash) in qpos coordinates: wall cell (i, j) spans
    qpos x in [i - 0.7, i + 0.3] (row i) and y in [j - 0.7, j + 0.3] (column j), because of d4rl's 1.2 body offset."""
    rows = key.split("\\")
    for i, row in enumerate(rows):
        for j, ch in enumerate(row):
            if ch == "#":
                ax.add_patch(Rectangle((i - 0.7, j - 0.7), 1.0, 1.0, color="0.3", lw=0))
    ax.set_xlim(-0.7, len(rows) - 0.7)
    ax.set_ylim(-0.7, len(rows[0]) - 0.7)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


def one_run(rep):
    """The run of a report: pldm_eval keeps one per checkpoint under `runs`; the other tools write one at the top.
    Reports written before the reports were unified call episodes `trials`."""
    run = rep["runs"][0] if "runs" in rep else rep
    run.setdefault("episode_results", run.get("trial_results", []))
    run.setdefault("episodes", run.get("trials", len(run["episode_results"])))
    return run


def cmd_maze(args):
    rep = one_run(json.load(open(args.report)))
    trials = [t for t in rep["episode_results"] if "path" in t]
    if not trials:
        sys.exit("the report holds no recorded paths (eval.record_paths = 0)")
    rng = np.random.default_rng(args.seed)
    if len(trials) > args.n:
        trials = [trials[i] for i in sorted(rng.choice(len(trials), size=args.n, replace=False))]
    cols = min(4, len(trials))
    rows = (len(trials) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(2.6 * cols, 2.8 * rows), dpi=110, squeeze=False)
    for ax, t in zip(axes.flat, trials):
        draw_maze(ax, t["layout"])
        p = np.asarray(t["path"])
        ax.plot(p[:, 0], p[:, 1], "-", color="tab:blue" if t["success"] else "tab:purple", lw=1.2)
        ax.plot(*t["start"], "o", color="tab:green", ms=5)
        ax.add_patch(plt.Circle(tuple(t["goal"]), 0.5, fill=False, color="tab:red", lw=0.8))
        ax.plot(*t["goal"], "*", color="tab:red", ms=8)
        ax.set_title(f"{t['group']} (D_min {t['ood_distance']}): " + ("success" if t["success"] else "fail"), fontsize=7)
    for ax in list(axes.flat)[len(trials):]:
        ax.axis("off")
    if "oracle" in rep:  # pldm_eval --planner-model simulator: true-simulator rollouts, no latency figures
        how = f"oracle MPPI, {rep['oracle']['cost']} cost"
    else:
        how = f"re-plan {rep['single_env_replan_ms_median']:.0f} ms (1 env, {rep['threads']} thread)"
    fig.suptitle(f"success {100 * rep['success_rate']:.1f} % ({rep['successes']}/{rep['episodes']}), {how}", fontsize=9)
    fig.tight_layout()
    fig.savefig(args.out)
    print(f"wrote {args.out}")


def binomial_se(rate, episodes):
    """The standard error of a success rate measured on `episodes` episodes."""
    return float(np.sqrt(max(rate * (1 - rate), 1e-12) / episodes))


def success_line(ax, pts, label):
    """One line of success rates (%) from (x, rate, episodes) points, the binomial standard error as error bars."""
    pts = sorted(pts)
    x = [p[0] for p in pts]
    y = [100 * p[1] for p in pts]
    e = [100 * binomial_se(p[1], p[2]) for p in pts]
    ax.errorbar(x, y, yerr=e, marker="o", capsize=3, label=label)


def finish_success_plot(fig, ax, xlabel, out, xlabel_size=None):
    """The shared axes of the success-rate plots, then the PNG."""
    ax.set_xlabel(xlabel, fontsize=xlabel_size)
    ax.set_ylabel("success rate (%)")
    ax.set_ylim(-3, 103)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out)
    print(f"wrote {out}")


def cmd_maze_dmin(args):
    fig, ax = plt.subplots(figsize=(5.2, 3.6), dpi=120)
    for path, label in zip(args.reports, args.labels or args.reports):
        rep = one_run(json.load(open(path)))
        pts = []
        for name, g in rep["groups"].items():
            if name == "train" or name.startswith("dmin_"):
                pts.append((0 if name == "train" else int(name.split("_")[1]), g["success_rate"], g.get("episodes", g.get("trials"))))
        if not pts:
            sys.exit(f"{path}: no train / dmin_N groups (evaluate with config/point_maze/eval/mpc_ood.yaml)")
        success_line(ax, pts, label)
    finish_success_plot(fig, ax, "D_min: edit distance to the nearest training layout (0 = training)", args.out,
                        xlabel_size=9)


def cmd_curve(args):
    """Success against training updates: one line per --series LABEL REPORT..., each report a pldm_eval of one
    snapshot (run.keep_every), with the binomial standard error of its episodes as error bars."""
    fig, ax = plt.subplots(figsize=(6, 3.6))
    for series in args.series:
        label, paths = series[0], series[1:]
        pts = []
        for path in paths:
            rep = one_run(json.load(open(path)))
            if rep.get("training_step") is None:
                sys.exit(f"{path}: the report has no training_step (a pldm_eval report of one checkpoint is needed)")
            pts.append((rep["training_step"], rep["success_rate"], rep["episodes"]))
        success_line(ax, pts, label)
    if args.title:
        ax.set_title(args.title, fontsize=9)
    finish_success_plot(fig, ax, "training updates", args.out)


def cmd_chase(args):
    """The paper's chase figure from chase reports (pldm_eval with config/two_rooms/eval/chase.yaml): success against
    the chaser's speed, one line per --series LABEL REPORT... (one report per speed and training seed: several at a
    speed give the mean and its standard error over them, one its binomial error); and the mean distance to the
    chaser over the episode at --distance-speed (averaged over the series' reports at that speed)."""
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 3.8), dpi=120)
    for series in args.series:
        label, paths = series[0], series[1:]
        by_speed, curves = {}, []
        for path in paths:
            rep = one_run(json.load(open(path)))
            if rep.get("objective") != "avoid":
                sys.exit(f"{path}: not a chase report (objective {rep.get('objective')})")
            speed = rep["eval"]["chaser_speed"]
            by_speed.setdefault(speed, []).append((rep["success_rate"], rep["episodes"]))
            if abs(speed - args.distance_speed) < 1e-9:
                curves.append(rep["mean_distance_by_step"])
        x = sorted(by_speed)
        y, err = [], []
        for v in x:
            rates = [r for r, _ in by_speed[v]]
            mean = float(np.mean(rates))
            if len(rates) > 1:
                e = float(np.std(rates, ddof=1) / np.sqrt(len(rates)))
            else:
                e = binomial_se(mean, by_speed[v][0][1])
            y.append(100 * mean)
            err.append(100 * e)
        left.errorbar(x, y, yerr=err, marker="o", capsize=3, label=label)
        if curves:
            right.plot(range(len(curves[0])), np.mean(np.asarray(curves), axis=0), label=label)
    if args.title:
        fig.suptitle(args.title, fontsize=9)
    right.set_title(f"chaser speed {args.distance_speed:g} px per step", fontsize=9)
    right.set_xlabel("step")
    right.set_ylabel("mean distance to the chaser (px)")
    right.grid(alpha=0.3)
    right.legend(fontsize=8)
    finish_success_plot(fig, left, "chaser speed (px per step)", args.out)


# Each subcommand: (name, help, its own arguments as (flags, add_argument keywords), the function). Every one also
# takes --out, the PNG to write.
SUBCOMMANDS = [
    ("dataset", "sample trajectories of a dataset",
     [(["dataset"], {}),
      (["--stats"], {"help": "JSON file (or '-') with pldm_dataset_stats output to print in the title"}),
      (["-n"], {"type": int, "default": 24, "help": "trajectories to draw"}),
      (["--seed"], {"type": int, "default": 0})], "cmd_dataset"),
    ("eval", "episodes of a pldm_eval report", [(["report"], {})], "cmd_eval"),
    ("latent", "latent goal-cost maps written by pldm_latent_map",
     [(["csv"], {"nargs": "+"}), (["--labels"], {"nargs": "*"})], "cmd_latent"),
    ("sweep", "a pldm_experiment results.json: success against the knob", [(["results"], {})], "cmd_sweep"),
    ("maze", "trials of a pldm_eval report over their layouts",
     [(["report"], {}), (["-n"], {"type": int, "default": 12, "help": "trials to draw (a seeded sample)"}),
      (["--seed"], {"type": int, "default": 0})], "cmd_maze"),
    ("curve", "success against training updates from pldm_eval reports of snapshots (a learning curve)",
     [(["--series"], {"nargs": "+", "action": "append", "required": True, "metavar": "LABEL_THEN_REPORTS",
                      "help": "a label, then the reports of its snapshots (repeat per line)"}),
      (["--title"], {"default": ""})], "cmd_curve"),
    ("chase", "success against the chaser's speed, and the distance over time, from chase reports",
     [(["--series"], {"nargs": "+", "action": "append", "required": True, "metavar": "LABEL_THEN_REPORTS",
                      "help": "a label, then its reports, one per chaser speed (repeat per line)"}),
      (["--distance-speed"], {"type": float, "default": 1.0, "help": "the speed whose distance curve is drawn"}),
      (["--title"], {"default": ""})], "cmd_chase"),
    ("maze_dmin", "success against D_min from pldm_eval OOD reports",
     [(["reports"], {"nargs": "+"}), (["--labels"], {"nargs": "*"})], "cmd_maze_dmin"),
]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    for name, help_text, arguments, fn in SUBCOMMANDS:
        p = sub.add_parser(name, help=help_text)
        for flags, kwargs in arguments:
            p.add_argument(*flags, **kwargs)
        p.add_argument("--out", required=True, help="output PNG")
        p.set_defaults(fn=globals()[fn])
    args = ap.parse_args()
    args.fn(args)


if __name__ == "__main__":
    main()
