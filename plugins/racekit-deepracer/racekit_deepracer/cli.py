"""``racekit-deepracer``: train from a DeepRacer model's files, and the article-vs-racekit report of a sweep.

::

    racekit-deepracer train --model-metadata model_metadata.json --hyperparameters hyperparameters.json \\
        reward=deepracer reward.file=reward_function.py [OVERRIDES...]
    racekit-deepracer report outputs/multirun/DATE/TIME [--out FILE.md]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from racekit.api import ConfigError, RacekitError

#: What every DeepRacer run uses (experiment=deepracer: the car, 15 Hz, DeepRacer's episodes, racekit's LiDAR
#: observation), whatever racekit's own default experiment is.
DEEPRACER_SETUP = ["experiment=deepracer"]


def _train(args: argparse.Namespace) -> int:
    from racekit.api import build_track, load_spec, racekit_main
    from racekit_deepracer.geometry import DeepRacerGeometry
    from racekit_deepracer.importer import overrides_from_files, write_notes

    user = list(args.overrides)
    metadata = Path(args.model_metadata) if args.model_metadata else None
    hyper = Path(args.hyperparameters) if args.hyperparameters else None
    probe = load_spec([*DEEPRACER_SETUP, *_no_hydra(user)])
    imported = overrides_from_files(metadata, hyper, DeepRacerGeometry(build_track(probe)).length)
    run_dirs = [o.split("=", 1)[1] for o in user if o.startswith("hydra.run.dir=")]
    run_dir = Path(run_dirs[-1]) if run_dirs else Path("outputs") / time.strftime("%Y-%m-%d/%H-%M-%S")
    print("racekit-deepracer: imported DeepRacer settings; no exact SB3 equivalent for:")
    for note in imported.notes:
        print(f"  - {note}")
    print(f"  (recorded in {write_notes(run_dir, metadata, hyper, imported)})", flush=True)
    # The run writes the model's files as it used them (RUN_DIR/deepracer/model, /ip); its sim trace is cut into
    # the file's iterations where the reward is one deepracer term the user left at its default.
    per_iteration = [f"reward.episodes_per_iteration={imported.episodes_per_iteration}"]
    deepracer_terms = [c for c in probe.reward.values() if c.type == "deepracer"]
    if len(probe.reward) != 1 or not deepracer_terms or any("episodes_per_iteration" in o for o in user):
        per_iteration = []
    else:
        try:  # a one-term reward given as a mapping names its key reward.NAME.episodes_per_iteration instead
            load_spec([*DEEPRACER_SETUP, *imported.overrides, *per_iteration, *_no_hydra(user)])
        except ConfigError:
            per_iteration = []
    extra = [] if run_dirs else [f"hydra.run.dir={run_dir}"]
    return racekit_main(["train", *DEEPRACER_SETUP, *imported.overrides, *per_iteration, *user, *extra])


def _no_hydra(overrides: list[str]) -> list[str]:
    return [o for o in overrides if not o.startswith("hydra.")]


def _report(args: argparse.Namespace) -> int:
    from racekit_deepracer.report import write_report

    out = write_report(Path(args.multirun_dir), Path(args.out) if args.out else None)
    print(out.read_text())
    print(f"racekit-deepracer: report written to {out}")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``racekit-deepracer``; returns the exit code (2 for a user mistake)."""
    parser = argparse.ArgumentParser(prog="racekit-deepracer", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    train = sub.add_parser("train", help="train with a DeepRacer model_metadata.json / hyperparameters.json")
    train.add_argument("--model-metadata", help="model_metadata.json (action space, algorithm)")
    train.add_argument("--hyperparameters", help="hyperparameters.json")
    train.add_argument("overrides", nargs="*", help="racekit overrides, e.g. reward=deepracer reward.file=PATH")
    report = sub.add_parser("report", help="article vs racekit lap times of an experiment=deepracer_ex* sweep")
    report.add_argument("multirun_dir")
    report.add_argument("--out", help="markdown file (default: MULTIRUN_DIR/deepracer_report.md)")
    args = parser.parse_args(argv)
    try:
        return _train(args) if args.command == "train" else _report(args)
    except RacekitError as exc:
        print(f"racekit-deepracer: error: {exc}", file=sys.stderr)
        return exc.exit_code


if __name__ == "__main__":
    sys.exit(main())
