"""The CLI's run verbs for the distributed runtime: launch (all nodes, or one host's part), demo,
keys and discovery-server; each a thin layer over adrl.api and adrl.runtime (cli.py holds the parser)."""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
from pathlib import Path
from typing import Any

from .api import run_folder
from .errors import AdrlError
from .logs.live import parse_address, url_of
from .names import LAUNCH_DIR_FILE, LAUNCH_FILE_COPY, SUMMARY_FILE

SHIPPED_LAUNCH = Path(__file__).resolve().parent / "data" / "launch"
"""The shipped launch files (package data; `launch/` at the top of a checkout links here)."""


def cmd_launch(args: argparse.Namespace) -> int:
    from .runtime.launch_config import LaunchConfig

    if args.resume:
        return resume_launch(Path(args.resume), args)
    if args.allow_other_version:
        raise AdrlError("--allow-other-version is for --resume RUNDIR (a run going on from its checkpoints)")
    if not args.config:
        raise AdrlError("adrl launch needs a launch file (or --resume RUNDIR)")
    config = LaunchConfig.load(args.config)
    overrides = {k: v for k, v in (("episodes", args.episodes), ("seed", args.seed), ("output", args.out)) if v is not None}
    if args.no_record:
        overrides["record"] = False
    if args.low_latency:
        overrides["low_latency"] = True
    if overrides:
        config = dataclasses.replace(config, **overrides)
    if args.only and args.in_process:
        raise AdrlError("--only starts some of a run's nodes on this host; --in-process runs the whole team here")
    launch_and_report(config, in_process=args.in_process, config_dir=Path(args.config).resolve().parent,
                      foxglove=args.foxglove, only=tuple(args.only or ()), keys=tuple(args.key or ()))
    return 0


def resume_launch(out: Path, args: argparse.Namespace) -> int:
    """`adrl launch --resume RUNDIR`: the run folder's own configuration, keys and plugin folder, from its
    last common checkpoint (with --allow-other-version, also one another version of adrl wrote)."""
    from .runtime.launch_config import LaunchConfig, check_trusted

    given = [flag for flag, value in (("a launch file", args.config), ("--episodes", args.episodes),
                                      ("--seed", args.seed), ("--out", args.out), ("--only", args.only),
                                      ("--in-process", args.in_process), ("--no-record", args.no_record),
                                      ("--key", args.key)) if value]
    if given:
        raise AdrlError(f"--resume goes on with the run as it was configured; drop {', '.join(given)}")
    record = out / LAUNCH_FILE_COPY
    if not record.is_file():
        raise AdrlError(f"{out} is not a launched run's folder (it has no {LAUNCH_FILE_COPY}); expected the folder "
                        "`adrl launch` wrote")
    try:
        raw = json.loads(record.read_text())
    except json.JSONDecodeError as err:
        raise AdrlError(f"{record} is not JSON ({err}); expected the run's launch configuration") from None
    check_trusted(raw, str(record), args.trust_plugins)
    config = LaunchConfig.from_dict(raw, str(record))
    summary = out / SUMMARY_FILE
    if summary.is_file() and json.loads(summary.read_text()).get("ended") == "completed":
        print(f"{out}: the run is complete ({summary}); nothing to resume")
        return 0
    if args.low_latency:  # speed only: the run goes on with the same numbers
        config = dataclasses.replace(config, low_latency=True)
    launched_from = out / LAUNCH_DIR_FILE
    config_dir = Path(launched_from.read_text().strip()) if launched_from.is_file() else None
    launch_and_report(config, config_dir=config_dir, foxglove=args.foxglove, resume=True,
                      allow_other_version=args.allow_other_version)
    return 0


def cmd_keys(args: argparse.Namespace) -> int:
    """The key files of a multi-host run, one per party (mode 0600, adrl/auth/keys.py)."""
    from .auth import make_keys
    from .runtime.launch_config import AGENT_ID

    bad = [a for a in args.agents if not AGENT_ID.match(a)]
    if bad or len(set(args.agents)) != len(args.agents):
        raise AdrlError(f"--agents {' '.join(args.agents)}: accepted are distinct ids of letters, digits and _ "
                        f"starting with a letter, as in the launch file")
    files = make_keys(Path(args.folder), args.agents)
    print(f"wrote {len(files)} key files to {args.folder} (mode 600), one per party:")
    for party, path in files.items():
        print(f"  {party:<12} {path}   -> adrl launch FILE --only {party} --key {path.name}")
    print("copy each host only the files of the nodes it starts")
    return 0


def cmd_discovery_server(args: argparse.Namespace) -> int:
    """Run Fast DDS's discovery server (shipped with the ROS wheels) in the foreground."""
    import shutil

    binary = shutil.which("fast-discovery-server", path=os.pathsep.join([str(Path(sys.executable).parent),
                                                                        os.environ.get("PATH", "")]))
    if binary is None:
        raise AdrlError("fast-discovery-server is not installed (it comes with the ROS 2 Jazzy wheels: ./adrl sets them up)")
    print(f"discovery server on {args.listen}:{args.port} (network: {{discovery: server, server: HOST:{args.port}}})",
          flush=True)
    os.execv(binary, [binary, "-i", "0", "-l", args.listen, "-p", str(args.port)])  # signals reach the server itself
    return 0  # not reached: the server replaced this process (a child would outlive a SIGTERM sent to it)


def launch_and_report(config: Any, in_process: bool = False, config_dir: Path | None = None,
                      foxglove: str = "", only: tuple[str, ...] = (), keys: tuple[Path, ...] = (),
                      resume: bool = False, allow_other_version: bool = False) -> Path:
    """Run a launch configuration (adrl.api.launch) and print what it did and where it put it."""
    from .api import launch
    from .runtime.report import format_summary

    out = run_folder(config, in_process=in_process)
    config = dataclasses.replace(config, output=str(out))
    team = ", ".join(f"{a.id}={a.learner}" for a in config.agents)
    if in_process:
        print(f"running {config.world.task} on {config.world.map} in-process [{team}]; {config.episodes} episodes; "
              f"output {out}", flush=True)
        result = launch(config, in_process=True, config_dir=config_dir, foxglove=foxglove)
        print(f"ran {config.episodes} episodes in-process in {result.wall_time:.1f} s")
    elif only:
        print(f"launching {', '.join(only)} of {config.world.task} on {config.world.map} [{team}] on this host "
              f"({config.network.discovery} discovery, ROS domain {config.domain_id}); output {out}", flush=True)
        result = launch(config, config_dir=config_dir, foxglove=foxglove, only=only, keys=keys,
                        progress=progress_line() if "env" in only else None)
        print(f"\nthis host's nodes finished in {result.wall_time:.1f} s")
        if "env" not in only:
            print(f"node logs: {out / 'logs'}  (the results are on the environment's host)")
            return out
    else:
        print(f"{'resuming' if resume else 'launching'} {config.world.task} on {config.world.map}: oracle, env and "
              f"{len(config.agents)} agent(s) [{team}] as separate processes; {config.episodes} episodes; output {out}",
              flush=True)
        if foxglove:
            print(f"Foxglove: open a Foxglove WebSocket connection to {url_of(*parse_address(foxglove))}", flush=True)
        result = launch(config, progress=progress_line(), config_dir=config_dir, foxglove=foxglove, resume=resume,
                        allow_other_version=allow_other_version)
        print(f"\ndone in {result.wall_time:.1f} s on ROS domain {result.domain}"
              + (f" after {len(result.restarts)} restart(s)" if result.restarts else ""))
    print(format_summary(result.summary))
    if result.recording is not None:
        lost = ", ".join(f"{t}: {n}" for t, n in result.lost.items()) or "none"
        print(f"recording: {result.recording}" + ("" if in_process else f"  (messages published but not recorded: {lost})"))
    print(f"output folder: {out}  (episodes.csv, summary.json, figures/" + ("" if in_process else ", logs/, params/") + ")")
    return out


def progress_line() -> Any:
    """A live progress line on a terminal; a line every 10% elsewhere."""
    shown = {"last": -1}

    def show(done: int, total: int, elapsed: float) -> None:
        if sys.stdout.isatty():
            print(f"\r  episode {done}/{total}  {elapsed:6.1f} s", end="", flush=True)
        elif done * 10 // max(total, 1) > shown["last"]:
            shown["last"] = done * 10 // max(total, 1)
            print(f"  episode {done}/{total}  {elapsed:6.1f} s", flush=True)

    return show


def cmd_demo(args: argparse.Namespace) -> int:
    from .runtime.launch_config import LaunchConfig

    config = LaunchConfig.load(SHIPPED_LAUNCH / "box_pushing.yaml")
    config = dataclasses.replace(config, episodes=args.episodes, output=args.out or "", low_latency=args.low_latency)
    launch_and_report(config)
    return 0
