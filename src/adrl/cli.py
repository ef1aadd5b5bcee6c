"""adrl: Reinforcement Learning with Action Discovery, in-process and as ROS 2 nodes.

The main job is `adrl demo`. `adrl COMMAND --help` gives a command's options; docs/running.md, how to run
experiments, launches and logs.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

from .errors import AdrlError, RunStopped
from .names import RESUMED_FILE, SUMMARY_FILE

if TYPE_CHECKING:
    from .experiments.config import ExperimentConfig

LIST_FIELDS = ("maps", "variants")
LOW_LATENCY_HELP = ("keep this host's CPUs out of deep idle states while the run is on (root; faster steps, idle "
                    "CPUs spin; a launch file's low_latency: true)")
ALLOW_OTHER_VERSION_HELP = ("with --resume: go on from checkpoints another version of adrl (another release or git "
                            "commit) wrote; without it they are refused and nothing is run again")


def add_config_flags(parser: argparse.ArgumentParser) -> None:
    """One flag per ExperimentConfig field and per field of its sections (learner, world), documented by the
    field's docstring."""
    from .experiments.config import SECTIONS, ExperimentConfig
    from .learners.config import field_docs

    group = parser.add_argument_group("experiment (defaults: the preset, else ExperimentConfig)")
    for f in dataclasses.fields(ExperimentConfig):
        if f.name in SECTIONS:
            continue
        flag = "--" + f.name.replace("_", "-")
        help_text = field_docs(ExperimentConfig).get(f.name, "").replace("%", "%%")  # argparse formats help
        if f.name in LIST_FIELDS:
            group.add_argument(flag, nargs="+", default=None, help=help_text)
        else:
            group.add_argument(flag, type=type(f.default), default=None, help=help_text)
    for section, cls in SECTIONS.items():
        flags = parser.add_argument_group(section)
        for f in dataclasses.fields(cls):
            flag = "--" + f.name.replace("_", "-")
            help_text = field_docs(cls).get(f.name, "").replace("%", "%%") + f" (default {f.default!r})"
            if f.type in ("bool", bool):
                flags.add_argument(flag, action=argparse.BooleanOptionalAction, default=None, help=help_text)
            elif str(f.type).startswith("tuple[float, float]"):
                flags.add_argument(flag, type=float, nargs=2, metavar=("X", "Y"), default=None, help=help_text)
            else:
                kind = {"float": float, "float | None": float, "int": int}.get(str(f.type), str)
                flags.add_argument(flag, type=kind, default=None, help=help_text)


def config_from_args(args: argparse.Namespace, base: ExperimentConfig) -> ExperimentConfig:
    """The base configuration with every flag the user gave applied over it."""
    from .experiments.config import SECTIONS, ExperimentConfig

    overrides: dict[str, Any] = {}
    for f in dataclasses.fields(ExperimentConfig):
        value = getattr(args, f.name, None)
        if f.name not in SECTIONS and value is not None:
            overrides[f.name] = tuple(value) if f.name in LIST_FIELDS else value
    for section, cls in SECTIONS.items():
        given = {f.name: getattr(args, f.name) for f in dataclasses.fields(cls) if getattr(args, f.name, None) is not None}
        if given:
            overrides[section] = dataclasses.replace(getattr(base, section), **given)
    data = dataclasses.asdict(base)
    data.update({k: dataclasses.asdict(v) if k in SECTIONS else v for k, v in overrides.items()})
    return ExperimentConfig.from_dict(data)


def cmd_run(args: argparse.Namespace) -> int:
    from .api import default_out
    from .experiments.config import PRESETS, ExperimentConfig
    from .run_report import run_and_report

    if args.resume:
        return resume_run(Path(args.resume), figures=not args.no_figures, allow_other_version=args.allow_other_version,
                          cluster=args.cluster)
    if args.allow_other_version:
        raise AdrlError("--allow-other-version is for --resume RUNDIR (a run going on from its checkpoints)")
    if args.config:
        base = ExperimentConfig.load(args.config)
    elif args.preset:
        base = PRESETS[args.preset]()
    else:
        base = ExperimentConfig()
    config = config_from_args(args, base)
    out = Path(args.out) if args.out else default_out(config.task)
    run_and_report(config, out, figures=not args.no_figures, cluster=args.cluster)
    return 0


def resume_run(out: Path, figures: bool = True, allow_other_version: bool = False, cluster: str = "") -> int:
    """Go on with an interrupted `adrl run` from its folder: its config.json and checkpoints (with
    ``allow_other_version``, also those another version of adrl wrote)."""
    from .experiments.checkpoints import FOLDER
    from .experiments.config import ExperimentConfig
    from .run_report import run_and_report

    if not (out / "config.json").is_file():
        raise AdrlError(f"{out} is not a run folder of `adrl run` (no config.json); pass the folder a run wrote")
    if (out / SUMMARY_FILE).exists() and not (out / FOLDER).exists():
        print(f"{out} is complete: nothing to resume")
        return 0
    config = ExperimentConfig.load(out / "config.json")
    print(f"resuming {out}: finished runs are kept, the others go on from their checkpoints", flush=True)
    run_and_report(config, out, figures=figures, resume=True, allow_other_version=allow_other_version,
                   cluster=cluster)
    record = json.loads((out / RESUMED_FILE).read_text())
    print(f"resumed: {record['continued']} runs continued from their checkpoints, {record['started_over']} started over"
          f" ({RESUMED_FILE})")
    return 0


def cmd_map(args: argparse.Namespace) -> int:
    from .headroom import HEADROOM_MAX_TILES, headroom
    from .maps import resolve_map

    tile_map = resolve_map(args.map)
    print(tile_map.to_text(), end="")
    print(f"# ok: {tile_map.width} x {tile_map.height} tiles, start {tile_map.start}, goal {tile_map.goal}")
    if args.headroom or tile_map.width * tile_map.height <= HEADROOM_MAX_TILES:
        print(f"# headroom (for the agent, or the box): {headroom(tile_map)}")
    else:  # the visibility-graph search grows with the square of the obstacle corners
        print(f"# headroom: not computed for a map over {HEADROOM_MAX_TILES} tiles (--headroom computes it)")
    if args.draw:
        from .experiments.figures import plot_map
        from .runtime.preflight import check_output_folder

        check_output_folder(Path(args.draw).parent)

        print(f"# drawn: {plot_map(tile_map, {}, Path(args.draw))}")
    return 0


class OneLineErrors(argparse.ArgumentParser):
    """An argument error is one line on stderr (argparse prints the usage too); --help has the usage."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The CLI's parser: every command's arguments, or with ``command`` only that one's ("" none), so that
    `adrl --help` and every command start without importing what the others need (issue #36)."""
    parser = OneLineErrors(
        prog="adrl", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (help_text, fill) in COMMANDS.items():
        command_parser = sub.add_parser(name, help=help_text)
        if command in (None, name):
            fill(command_parser)
    return parser


def _fill_run(run: argparse.ArgumentParser) -> None:
    from .experiments.config import PRESETS
    from .experiments.engines import CLUSTER_HELP

    run.description = "Run an experiment in-process; any parameter can be overridden."
    run.add_argument("--preset", choices=sorted(PRESETS), help="start from the paper's settings for a task")
    run.add_argument("--config", help="re-run a run folder's config.json (flags still override it)")
    run.add_argument("--out", help="run folder (default runs/TASK-TIMESTAMP)")
    run.add_argument("--resume", metavar="RUNDIR",
                     help="go on with an interrupted run from its folder (its config.json and checkpoints)")
    run.add_argument("--allow-other-version", action="store_true", help=ALLOW_OTHER_VERSION_HELP)
    run.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    run.add_argument("--cluster", default="", metavar="ADDRESS", help=CLUSTER_HELP)
    add_config_flags(run)
    run.set_defaults(func=cmd_run)


def _fill_demo(demo: argparse.ArgumentParser) -> None:
    from .launch_commands import cmd_demo

    demo.description = ("Start the env, the oracle and two JAL-AD agents as four ROS 2 processes "
                                      "(launch/box_pushing.yaml), print the learning summary, write figures.")
    demo.add_argument("--episodes", type=int, default=300)
    demo.add_argument("--out", help="output folder (default runs/launch-TIMESTAMP)")
    demo.add_argument("--low-latency", action="store_true", help=LOW_LATENCY_HELP)
    demo.set_defaults(func=cmd_demo)


def _fill_launch(launch_cmd: argparse.ArgumentParser) -> None:
    from .launch_commands import cmd_launch
    from .logs.live import DEFAULT_PORT as DEFAULT_FOXGLOVE_PORT
    from .runtime.launch_config import TRUST_PLUGINS_HELP

    launch_cmd.description = ("Start every node of a launch YAML file as its own process on a private ROS "
                                     "domain, run to the end, stop everything (also on Ctrl-C). A node that dies or "
                                     "hangs is restarted, with every other, from the last checkpoint (restart: "
                                     "on-failure, max_restarts, step_timeout, checkpoint_every in the file).")
    launch_cmd.add_argument("config", nargs="?", help="launch YAML file (see launch/*.yaml)")
    launch_cmd.add_argument("--resume", metavar="RUNDIR",
                            help="go on with a launched run whose launcher was killed, from the last checkpoint "
                                 "every node reached (its own configuration and keys; same final results)")
    launch_cmd.add_argument("--trust-plugins", action="store_true", help=f"with --resume: {TRUST_PLUGINS_HELP}")
    launch_cmd.add_argument("--allow-other-version", action="store_true", help=ALLOW_OTHER_VERSION_HELP)
    launch_cmd.add_argument("--episodes", type=int, help="override the file's episodes")
    launch_cmd.add_argument("--seed", type=int, help="override the file's seed")
    launch_cmd.add_argument("--out", help="output folder (default runs/launch-TIMESTAMP)")
    launch_cmd.add_argument("--no-record", action="store_true", help="do not record run.mcap")
    launch_cmd.add_argument("--low-latency", action="store_true", help=LOW_LATENCY_HELP)
    launch_cmd.add_argument("--foxglove", nargs="?", const=str(DEFAULT_FOXGLOVE_PORT), default="", metavar="[HOST:]PORT",
                            help="also serve the run live to Foxglove over WebSocket (default port "
                                 f"{DEFAULT_FOXGLOVE_PORT}, this machine only; 0.0.0.0:PORT for every interface)"),
    launch_cmd.add_argument("--only", action="append", metavar="NODE",
                            help="start only this node of the run here (oracle, env or agent:ID; repeatable): one "
                                 "host's part of a multi-host run, with the parameters a full launch gives it")
    launch_cmd.add_argument("--key", action="append", metavar="FILE", type=Path,
                            help="with --only: the key file of a party this host starts (repeatable; made by "
                                 "`adrl keys DIR --agents ID...`, one file per party, each host only its own)")
    launch_cmd.add_argument("--in-process", action="store_true",
                     help="run the same team in this process, without ROS (identical results, recorded alike)")
    launch_cmd.set_defaults(func=cmd_launch)


def _fill_discovery_server(server: argparse.ArgumentParser) -> None:
    from .launch_commands import cmd_discovery_server
    from .runtime.network import DISCOVERY_SERVER_PORT

    server.description = ("Run Fast DDS's discovery server in the foreground, for runs whose launch "
                                        "file says network: {discovery: server, server: HOST:PORT}.")
    server.add_argument("--port", type=int, default=DISCOVERY_SERVER_PORT, help="UDP port (default 11811)")
    server.add_argument("--listen", default="0.0.0.0", help="address to listen on (default every interface)")
    server.set_defaults(func=cmd_discovery_server)


def _fill_keys(keys_cmd: argparse.ArgumentParser) -> None:
    from .launch_commands import cmd_keys

    keys_cmd.description = ("Write one key file per party of a run into DIR (mode 700): env.key, "
                                          "oracle.key and agent-ID.key for each agent, each readable by its owner "
                                          "only and holding only the keys its party shares with the others. Copy "
                                          "each host the files of the nodes it starts: adrl launch FILE --only NODE "
                                          "--key FILE. A node started with another party's file is refused.")
    keys_cmd.add_argument("folder", metavar="DIR", help="where to write them (refused if it holds key files already)")
    keys_cmd.add_argument("--agents", nargs="+", metavar="ID", required=True,
                          help="the run's agent ids, as in the launch file (agents: [{id: ...}])")
    keys_cmd.set_defaults(func=cmd_keys)


def _fill_info(info: argparse.ArgumentParser) -> None:
    from .log_commands import cmd_info

    info.add_argument("file", help="an MCAP file written by adrl")
    info.set_defaults(func=cmd_info)


def _fill_replay(replay_cmd: argparse.ArgumentParser) -> None:
    from .log_commands import cmd_replay

    replay_cmd.add_argument("file", help="an MCAP file written by adrl")
    replay_cmd.add_argument("--rate", type=float, default=1.0, help="speed factor (default 1.0)")
    replay_cmd.add_argument("--topics", nargs="+", help="play only these topics")
    replay_cmd.add_argument("--loop", action="store_true", help="start over at the end")
    replay_cmd.add_argument("--start-offset", type=float, default=0.0, help="seconds into the log to start from")
    replay_cmd.add_argument("--wait-for-subscribers", type=int, default=0, metavar="N",
                     help="before the first message, wait until N subscriptions are matched on the replayed topics")
    replay_cmd.add_argument("--wait-timeout", type=float, default=60.0, metavar="SECONDS",
                     help="give up waiting for subscribers after this long (default 60)")
    replay_cmd.add_argument("--delay", type=float, default=0.0, metavar="SECONDS", help="sleep before the first message")
    replay_cmd.add_argument("--ack-timeout", type=float, default=30.0, metavar="SECONDS",
                            help="after the last message, wait this long for readers to acknowledge all (default 30)")
    replay_cmd.add_argument("--start-paused", action="store_true",
                     help="start paused; Enter or a call of /adrl/replay/resume (std_srvs/srv/Trigger) plays")
    replay_cmd.add_argument("--domain-id", type=int, help="ROS_DOMAIN_ID to play on (default: the environment's)")
    replay_cmd.set_defaults(func=cmd_replay)


def _fill_plot(plot_cmd: argparse.ArgumentParser) -> None:
    from .log_commands import cmd_plot

    plot_cmd.add_argument("files", nargs="+", help="MCAP files; several runs of one team give 95%% bands")
    plot_cmd.add_argument("--out", default="curves.png", help="PNG file to write (default curves.png)")
    plot_cmd.add_argument("--window", type=int, help="moving-window length (default: a third of the episodes, <= 900)")
    plot_cmd.set_defaults(func=cmd_plot)


def _fill_rerun(rerun_cmd: argparse.ArgumentParser) -> None:
    from .log_commands import cmd_rerun
    from .runtime.launch_config import TRUST_PLUGINS_HELP

    rerun_cmd.add_argument("file", help="an MCAP file written by adrl")
    rerun_cmd.add_argument("--trust-plugins", action="store_true", help=TRUST_PLUGINS_HELP)
    rerun_cmd.set_defaults(func=cmd_rerun)


def _fill_repair(repair_cmd: argparse.ArgumentParser) -> None:
    from .log_commands import cmd_repair

    repair_cmd.add_argument("file", help="the damaged MCAP file")
    repair_cmd.add_argument("-o", "--output", help="where to write (default FILE.repaired.mcap)")
    repair_cmd.set_defaults(func=cmd_repair)


def _fill_map(mp: argparse.ArgumentParser) -> None:
    from .headroom import HEADROOM_MAX_TILES

    mp.add_argument("map", help="g1, g2, box9, or a .map / map_server .yaml file")
    mp.add_argument("--draw", metavar="PNG", help="also draw it to this PNG file")
    mp.add_argument("--headroom", action="store_true",
                    help=f"compute the headroom also on a map over {HEADROOM_MAX_TILES} tiles (slow)")
    mp.set_defaults(func=cmd_map)


def _fill_reproduce(parser: argparse.ArgumentParser) -> None:
    from .reproduce_commands import add_reproduce_arguments

    add_reproduce_arguments(parser)


def _fill_sweep(parser: argparse.ArgumentParser) -> None:
    from .sweep_commands import add_sweep_arguments

    add_sweep_arguments(parser)


COMMANDS: dict[str, tuple[str, Callable[[argparse.ArgumentParser], None]]] = {
    "demo": ("the main job: distributed two-agent box pushing (env, oracle, two JAL-AD agents as four processes), "
             "with its summary, figures and recording", _fill_demo),
    "launch": ("start the environment, the oracle and every agent of a launch file as separate ROS 2 processes and "
               "run them to the end (--only NODE: this host's part)", _fill_launch),
    "discovery-server": ("a Fast DDS discovery server for runs across hosts (network: discovery: server)",
                         _fill_discovery_server),
    "keys": ("write the key files of a multi-host run, one per party (each host gets its own)", _fill_keys),
    "run": ("run maps x variants x runs in-process and write a run folder", _fill_run),
    "reproduce": ("regenerate the paper's figures and claims (navigation, box-pushing, box-pushing-n) or a study "
                  "beyond them (noise, continuous) with its parameters", _fill_reproduce),
    "sweep": ("one experiment at many settings (a grid, a random or an Optuna search) times its runs", _fill_sweep),
    "map": ("check a map (shipped name or file) and print it, or draw it", _fill_map),
    "info": ("topics, types, counts, duration and the run record of an MCAP log (like ros2 bag info)", _fill_info),
    "replay": ("publish a log's messages back on their topics with their original timing (like ros2 bag play)",
               _fill_replay),
    "plot": ("learning curves from the episode summaries of one or more logs", _fill_plot),
    "rerun": ("re-run a log's recorded configuration and seed; exit 1 unless the episodes match", _fill_rerun),
    "repair": ("rebuild a truncated log (after a crash) from its complete chunks", _fill_repair),
}
"""Each command: its line in `adrl --help`, and what fills in its arguments."""


def main(argv: Sequence[str] | None = None) -> int:
    given = sys.argv[1:] if argv is None else list(argv)
    args = build_parser(next((a for a in given if not a.startswith("-")), "")).parse_args(given)
    try:
        return int(args.func(args))
    except RunStopped as err:
        print(f"adrl: {err}", file=sys.stderr)
        return 130
    except AdrlError as err:
        print(f"adrl: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("adrl: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `adrl info run.mcap | head`: the reader left, which is no error
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as err:  # a file the user named cannot be written or read (a folder, no permission)
        print(f"adrl: error: {err.filename or ''}: {err.strerror or err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
