"""The hostile corpus: bad maps, map_server files, launch files, plugins and CLI arguments.

Each case is files to write into an empty folder, the ``adrl`` arguments to run
there (``{dir}`` is that folder), the exit status (2 for a refusal, 0 for an
awkward input that is accepted) and, for refusals, the one stderr line, whole
(compared for equality, so a fragment cannot pass): it names the bad value and
what is accepted. REFUSED and ACCEPTED count the two kinds apart.
"""

from __future__ import annotations

from dataclasses import dataclass, field

TINY_MAP = "name: tiny\nstart: 0 0\ngoal: 3 2\ngrid:\n....\n.#..\n"
LAUNCH = """world: {task: box-pushing, map: box9, max_decisions: 50}
episodes: 2
seed: 0
record: false
learner: {alpha: 0.25, gamma: 0.9, epsilon: 0.01, delta: 0.1}
agents:
  - {id: x, learner: jal-ad@0.1}
  - {id: y, learner: jal-ad@0.1}
"""
MAP_SERVER = """image: m.pgm
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
start: [0, 0]
goal: [3, 3]
"""
FREE_3X3 = b"P5\n3 3\n255\n" + bytes([254] * 9)


def swap(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new)


def plugin(body: str) -> str:
    return f"""class Learner:
    def __init__(self, task, agent, config, cost, rng):
        self.task, self.agent = task, agent
{body}
"""


ACTS_WELL = """    def act(self, obs):
        return (0,)
    def learn(self, joint):
        return []
    def finish(self, obs):
        return []
    def greedy_component(self, state):
        return (0,)
"""


@dataclass(frozen=True)
class Case:
    id: str
    args: tuple[str, ...]
    files: dict[str, str | bytes] = field(default_factory=dict)
    status: int = 2
    message: str = ""
    """The single stderr line, whole (``{dir}``: the case's folder); refusals only."""
    shell: str = ""
    """Run this shell pipeline instead of ``adrl ARGS`` (``adrl`` is the CLI)."""


def with_launch(case_id: str, text: str, message: str, extra: dict[str, str | bytes] | None = None) -> Case:
    return Case(case_id, ("launch", "{dir}/run.yaml", "--out", "{dir}/out"), {"run.yaml": text, **(extra or {})},
                message=message)


CASES: list[Case] = [
    # --- text maps --------------------------------------------------------------------------------------------
    Case("map-not-utf8", ("map", "{dir}/m.map"), {"m.map": TINY_MAP.encode() + b"\xff\xfe"},
         message='adrl: error: {dir}/m.map: not UTF-8 text (byte 0xff at offset 48); a map file must be UTF-8'),
    Case("map-nul-bytes", ("map", "{dir}/m.map"), {"m.map": swap(TINY_MAP, ".#..", ".\x00..")},
         message="adrl: error: {dir}/m.map:6, column 2: unknown grid symbol '\\x00'; accepted are '.' (free) and '#' (obstacle)"),
    Case("map-tab-in-grid", ("map", "{dir}/m.map"), {"m.map": swap(TINY_MAP, ".#..", ".#\t..")},
         message="adrl: error: {dir}/m.map:6, column 3: unknown grid symbol '\\t'; accepted are '.' (free) and '#' (obstacle)"),
    Case("map-repeated-start", ("map", "{dir}/m.map"), {"m.map": swap(TINY_MAP, "goal:", "start: 1 1\ngoal:")},
         message="adrl: error: {dir}/m.map:3: 'start:' repeats line 2; each key appears once"),
    Case("map-start-double-minus", ("map", "{dir}/m.map"), {"m.map": swap(TINY_MAP, "start: 0 0", "start: --1 0")},
         message="adrl: error: {dir}/m.map: 'start' must be two integers 'x y', got '--1 0'"),
    Case("map-start-off-map", ("map", "{dir}/m.map"), {"m.map": swap(TINY_MAP, "start: 0 0", "start: 0 99")},
         message='adrl: error: {dir}/m.map: start (0, 99) is off the map; corners run over 0 <= x <= 4, 0 <= y <= 2'),
    Case("map-ragged", ("map", "{dir}/m.map"), {"m.map": swap(TINY_MAP, ".#..", ".#.")},
         message='adrl: error: {dir}/m.map:6: ragged grid, row has 3 tiles but the first row has 4'),
    Case("map-is-a-directory", ("map", "{dir}"), message=('adrl: error: cannot read map file {dir}: it is a directory, expected '
                                                          'a file')),
    Case("map-missing", ("map", "{dir}/nope.map"), message=('adrl: error: map file not found: {dir}/nope.map (expected a .map te'
                                                            'xt file or a map_server .yaml)')),
    Case("map-over-the-size-limit", ("map", "{dir}/big.map"),
         {"big.map": "start: 0 0\ngoal: 1 1\ngrid:\n" + ("." * 2001 + "\n") * 2000},
         message=('adrl: error: {dir}/big.map: the map is 2001 x 2000 = 4002000 tiles, over the limit of 4000000 (ADRL_MAX_MAP_T'
                  'ILES raises it)')),
    Case("map-2000x2000-validates", ("map", "{dir}/big.map"),
         {"big.map": "start: 0 0\ngoal: 2000 2000\ngrid:\n" + "." * 2000 + "\n" + ("." * 1999 + "#\n") * 1999},
         status=0),
    # --- PGM images and map_server YAML -----------------------------------------------------------------------
    Case("pgm-maxval-0", ("map", "{dir}/m.yaml"), {"m.yaml": MAP_SERVER, "m.pgm": b"P5\n3 3\n0\n" + bytes(9)},
         message='adrl: error: {dir}/m.pgm: PGM maxval 0 is not accepted; it must be 1..65535'),
    Case("pgm-0x0", ("map", "{dir}/m.yaml"), {"m.yaml": MAP_SERVER, "m.pgm": b"P5\n0 0\n255\n"},
         message='adrl: error: {dir}/m.pgm: the image is 0 x 0; a map needs at least 1 x 1 cells'),
    Case("pgm-p2-bad-token", ("map", "{dir}/m.yaml"),
         {"m.yaml": MAP_SERVER, "m.pgm": b"P2\n3 3\n255\n254 254 254\n254 x 254\n254 254 254\n"},
         message="adrl: error: {dir}/m.pgm: P2 pixel value b'x' is not a whole number 0..255"),
    Case("pgm-value-over-maxval", ("map", "{dir}/m.yaml"),
         {"m.yaml": MAP_SERVER, "m.pgm": b"P2\n3 3\n15\n15 15 15\n15 99 15\n15 15 15\n"},
         message='adrl: error: {dir}/m.pgm: a pixel value 99 exceeds the PGM maxval 15'),
    Case("pgm-truncated", ("map", "{dir}/m.yaml"), {"m.yaml": MAP_SERVER, "m.pgm": b"P5\n3 3\n255\n\xfe\xfe"},
         message='adrl: error: {dir}/m.pgm: PGM has 2 pixels, header says 3 x 3 = 9'),
    Case("pgm-bad-header", ("map", "{dir}/m.yaml"), {"m.yaml": MAP_SERVER, "m.pgm": b"P5\n3 three\n255\n"},
         message="adrl: error: {dir}/m.pgm: PGM height b'three' is not a whole number"),
    Case("pgm-is-png", ("map", "{dir}/m.yaml"), {"m.yaml": MAP_SERVER, "m.pgm": b"\x89PNG\r\n\x1a\n"},
         message="adrl: error: {dir}/m.pgm: not a PGM image (magic b'\\x89P'; accepted are P2 and P5)"),
    Case("pgm-16-bit-with-comments", ("map", "{dir}/m.yaml"),
         {"m.yaml": MAP_SERVER, "m.pgm": b"P5\n# 16 bit\n3 3 # size\n65535\n" + b"\xff\xfe" * 9}, status=0),
    Case("pgm-p2-ascii", ("map", "{dir}/m.yaml"),
         {"m.yaml": MAP_SERVER, "m.pgm": b"P2\n3 3\n255\n254 254 254\n254 254 254\n254 254 254\n"}, status=0),
    Case("pgm-image-missing", ("map", "{dir}/m.yaml"), {"m.yaml": MAP_SERVER},
         message='adrl: error: cannot read map image {dir}/m.pgm: No such file or directory'),
    Case("yaml-occupied-thresh-high", ("map", "{dir}/m.yaml"),
         {"m.yaml": swap(MAP_SERVER, "occupied_thresh: 0.65", "occupied_thresh: high"), "m.pgm": FREE_3X3},
         message="adrl: error: {dir}/m.yaml: 'occupied_thresh' must be a number, got 'high'"),
    Case("yaml-negate-yes", ("map", "{dir}/m.yaml"),
         {"m.yaml": swap(MAP_SERVER, "negate: 0", "negate: yes"), "m.pgm": FREE_3X3},
         message="adrl: error: {dir}/m.yaml: 'negate' must be 0 or 1, got True"),  # YAML 1.1 reads yes as true
    Case("yaml-negate-true", ("map", "{dir}/m.yaml"),
         {"m.yaml": swap(MAP_SERVER, "negate: 0", "negate: true"), "m.pgm": FREE_3X3},
         message="adrl: error: {dir}/m.yaml: 'negate' must be 0 or 1, got True"),
    Case("yaml-mode-bogus", ("map", "{dir}/m.yaml"),
         {"m.yaml": MAP_SERVER + "mode: bogus\n", "m.pgm": FREE_3X3},
         message="adrl: error: {dir}/m.yaml: 'mode' 'bogus' is not accepted; accepted are trinary, scale, raw"),
    Case("yaml-resolution-missing", ("map", "{dir}/m.yaml"),
         {"m.yaml": swap(MAP_SERVER, "resolution: 0.05\n", ""), "m.pgm": FREE_3X3},
         message="adrl: error: {dir}/m.yaml: missing key 'resolution' (map_server keys plus start/goal corners)"),
    Case("yaml-resolution-negative", ("map", "{dir}/m.yaml"),
         {"m.yaml": swap(MAP_SERVER, "resolution: 0.05", "resolution: -0.05"), "m.pgm": FREE_3X3},
         message="adrl: error: {dir}/m.yaml: 'resolution' must be > 0 (metres per pixel), got -0.05"),
    Case("yaml-start-bool", ("map", "{dir}/m.yaml"),
         {"m.yaml": swap(MAP_SERVER, "start: [0, 0]", "start: [true, 1]"), "m.pgm": FREE_3X3},
         message="adrl: error: {dir}/m.yaml: 'start' must be a corner [x, y] of integers, got [True, 1]"),
    Case("yaml-origin-short", ("map", "{dir}/m.yaml"),
         {"m.yaml": swap(MAP_SERVER, "origin: [0.0, 0.0, 0.0]", "origin: [0.0]"), "m.pgm": FREE_3X3},
         message="adrl: error: {dir}/m.yaml: 'origin' must be [x, y, yaw] numbers, got [0.0]"),
    Case("yaml-unknown-key", ("map", "{dir}/m.yaml"), {"m.yaml": MAP_SERVER + "colour: red\n", "m.pgm": FREE_3X3},
         message=("adrl: error: {dir}/m.yaml: unknown key 'colour'; accepted are image, resolution, origin, negate, occupied_thr"
                  'esh, free_thresh, mode, name, start, goal, start_xy, goal_xy, tile_size, obstacle_fraction, unknown')),
    Case("yaml-repeated-key", ("map", "{dir}/m.yaml"), {"m.yaml": MAP_SERVER + "negate: 1\n", "m.pgm": FREE_3X3},
         message="adrl: error: {dir}/m.yaml: not valid YAML at line 9, column 1: key 'negate' appears twice"),
    Case("yaml-not-utf8", ("map", "{dir}/m.yaml"), {"m.yaml": MAP_SERVER.encode() + b"# \xc3\x28\n", "m.pgm": FREE_3X3},
         message='adrl: error: {dir}/m.yaml: not UTF-8 text (byte 0xc3 at offset 134); a map_server YAML must be UTF-8'),
    Case("yaml-syntax-error", ("map", "{dir}/m.yaml"), {"m.yaml": MAP_SERVER + "start: [0, 0\n", "m.pgm": FREE_3X3},
         message="adrl: error: {dir}/m.yaml: not valid YAML at line 10, column 1: expected ',' or ']', but got '<stream end>'"),
    Case("png-truncated", ("map", "{dir}/m.yaml"),
         {"m.yaml": swap(MAP_SERVER, "image: m.pgm", "image: m.png"), "m.png": b"\x89PNG\r\n\x1a\n\x00\x00"},
         message="adrl: error: {dir}/m.png: not a readable PNG image (cannot identify image file '{dir}/m.png')"),
    Case("image-jpeg", ("map", "{dir}/m.yaml"), {"m.yaml": swap(MAP_SERVER, "image: m.pgm", "image: m.jpg"),
                                                   "m.jpg": b"\xff\xd8\xff"},
         message="adrl: error: {dir}/m.jpg: map images are .pgm, .png, .bmp; got '.jpg'"),
    Case("yaml-tile-size-not-a-multiple", ("map", "{dir}/m.yaml"),
         {"m.yaml": MAP_SERVER + "tile_size: 0.07\n", "m.pgm": FREE_3X3},
         message="adrl: error: {dir}/m.yaml: 'tile_size' 0.07 m must be a whole multiple of the resolution 0.05 m"),
    Case("yaml-start-twice", ("map", "{dir}/m.yaml"),
         {"m.yaml": MAP_SERVER + "start_xy: [0.0, 0.0]\n", "m.pgm": FREE_3X3},
         message=("adrl: error: {dir}/m.yaml: missing key 'start': give 'start' (a tile corner [x, y]) or 'start_xy' (metres [x,"
                  ' y]), exactly one')),
    Case("yaml-unknown-maybe", ("map", "{dir}/m.yaml"), {"m.yaml": MAP_SERVER + "unknown: maybe\n", "m.pgm": FREE_3X3},
         message="adrl: error: {dir}/m.yaml: 'unknown' 'maybe' is not accepted; accepted are obstacle, free"),
    Case("yaml-a-list", ("map", "{dir}/m.yaml"), {"m.yaml": "- image: m.pgm\n", "m.pgm": FREE_3X3},
         message="adrl: error: {dir}/m.yaml: expected a map_server YAML mapping with 'image', got list"),
    # --- launch files -----------------------------------------------------------------------------------------
    with_launch("launch-record-maybe", swap(LAUNCH, "record: false", "record: maybe"),
                "adrl: error: {dir}/run.yaml: record: input should be a valid boolean, got 'maybe'"),
    with_launch("launch-domain-id-string", LAUNCH + 'domain_id: "5"\n', ('adrl: error: {dir}/run.yaml: domain_id: input should b'
                                                                         "e a valid integer, got '5'")),
    with_launch("launch-domain-id-500", LAUNCH + "domain_id: 500\n",
                'adrl: error: {dir}/run.yaml: domain_id=500 is out of range; accepted is [0, 101]'),
    with_launch("launch-agent-params-3", swap(LAUNCH, "learner: jal-ad@0.1}\n  - {id: y",
                                             "learner: jal-ad@0.1, params: 3}\n  - {id: y"),
                'adrl: error: {dir}/run.yaml: agents.0.params: input should be an object, got 3'),
    with_launch("launch-agent-params-unknown", swap(LAUNCH, "learner: jal-ad@0.1}\n  - {id: y",
                                                    "learner: jal-ad@0.1, params: {speed: 2}}\n  - {id: y"),
                ("adrl: error: {dir}/run.yaml: agent 'x' params: unknown key 'speed'; accepted there are alpha, gamma, epsilon, "
                 'discovery, delta, q_init, test_final_window, window_states, success_weighted, approximator, '
                 'action_scope, tilings, tile_width')),
    with_launch("launch-agent-params-string", swap(LAUNCH, "learner: jal-ad@0.1}\n  - {id: y",
                                                   "learner: jal-ad@0.1, params: {epsilon: '0.1'}}\n  - {id: y"),
                "adrl: error: {dir}/run.yaml: agent 'x' params: epsilon: input should be a valid number, got '0.1'"),
    with_launch("launch-seed-huge", swap(LAUNCH, "seed: 0", "seed: 1099511627776"),
                'adrl: error: {dir}/run.yaml: seed=1099511627776 is out of range; accepted is [0, 2147483647]'),
    with_launch("launch-max-decisions-negative", swap(LAUNCH, "max_decisions: 50", "max_decisions: -1"),
                'adrl: error: {dir}/run.yaml: world.max_decisions=-1 is out of range; accepted is [1, 1000000000]'),
    with_launch("launch-run-negative", LAUNCH + "run: -1\n", ('adrl: error: {dir}/run.yaml: run=-1 is out of range; accepted is '
                                                              '[0, 1000000]')),
    with_launch("launch-episodes-zero", swap(LAUNCH, "episodes: 2", "episodes: 0"), ('adrl: error: {dir}/run.yaml: episodes=0 is'
                                                                                     ' out of range; accepted is [1, 1000000000]')),
    with_launch("launch-epsilon-too-big", swap(LAUNCH, "epsilon: 0.01", "epsilon: 1.5"),
                'adrl: error: {dir}/run.yaml: epsilon=1.5 is out of range; accepted is [0.0, 1.0]'),
    with_launch("launch-alpha-string", swap(LAUNCH, "alpha: 0.25", "alpha: '0.25'"),
                "adrl: error: {dir}/run.yaml: learner.alpha: input should be a valid number, got '0.25'"),
    with_launch("launch-q-init-bogus", swap(LAUNCH, "delta: 0.1}", "delta: 0.1, q_init: maybe}"),
                "adrl: error: {dir}/run.yaml: learner.q_init: input should be 'state' or 'backup', got 'maybe'"),
    with_launch("launch-unknown-key", LAUNCH + "colour: red\n", ("adrl: error: {dir}/run.yaml: unknown key 'colour'; accepted th"
                                                                 'ere are world, agents, episodes, greedy_every, greedy_rollouts'
                                                                 ', seed, run, learner, record, output, domain_id, resend_period'
                                                                 ', network, engine, checkpoint_every, restart, max_restarts, st'
                                                                 'ep_timeout, low_latency, loggers')),
    with_launch("launch-unknown-world-key", swap(LAUNCH, "max_decisions: 50}", "max_decisions: 50, size: 3}"),
                ("adrl: error: {dir}/run.yaml: unknown key 'world.size'; accepted there are slip, slip_model, start_xy, "
                 "goal_xy, goal_radius, robot_radius, headings, step_length, task, map, max_decisions")),
    with_launch("launch-task-unknown", swap(LAUNCH, "task: box-pushing", "task: juggling"),
                ("adrl: error: {dir}/run.yaml: world.task='juggling' is unknown; accepted are navigation, box-pushing, box-pushi"
                 'ng-n, continuous-navigation, continuous-box-pushing')),
    with_launch("launch-plane-team-of-two-learners",
                swap(swap(LAUNCH, "task: box-pushing", "task: continuous-box-pushing"), "{id: y, learner: jal-ad@0.1}",
                     "{id: y, learner: jal}"),
                ("adrl: error: {dir}/run.yaml: the agents of a continuous task share one learner and its params (as its "
                 "compiled run does); got jal {}, jal-ad@0.1 {}")),
    with_launch("launch-plane-team-of-two", swap(LAUNCH, "task: box-pushing", "task: continuous-navigation"),
                "adrl: error: {dir}/run.yaml: task 'continuous-navigation' takes 1..1 agents, got num_agents=2"),
    with_launch("launch-map-missing", swap(LAUNCH, "map: box9", "map: nowhere.map"),
                'adrl: error: map file not found: nowhere.map (expected a .map text file or a map_server .yaml)'),
    with_launch("launch-map-malformed", swap(LAUNCH, "map: box9", "map: {dir}/bad.map"),
                "adrl: error: {dir}/bad.map:6, column 2: unknown grid symbol 'x'; accepted are '.' (free) and '#' (obstacle)",
                {"bad.map": swap(TINY_MAP, ".#..", ".x..")}),
    with_launch("launch-no-agents", LAUNCH.split("agents:")[0] + "agents: []\n", ("adrl: error: {dir}/run.yaml: 'agents' must li"
                                                                                  'st at least one agent ({id: ..., learner: ...'
                                                                                  '})')),
    with_launch("launch-agent-id-space", swap(LAUNCH, "{id: x,", "{id: 'x y',"),
                "adrl: error: {dir}/run.yaml: agent id 'x y' is not accepted; use letters, digits and '_', starting with a letter"),
    with_launch("launch-duplicate-ids", swap(LAUNCH, "{id: y,", "{id: x,"), ("adrl: error: {dir}/run.yaml: agent ids ['x', 'x'] "
                                                                             'are not distinct')),
    with_launch("launch-delta-stated-twice", swap(LAUNCH, "delta: 0.1}", "delta: 0.2}"),
                "adrl: error: {dir}/run.yaml: agent 'x': learner 'jal-ad@0.1' says delta 0.1 but learner.delta says 0.2; "
                "state delta once (either alone, or both equal)"),
    with_launch("launch-delta-in-params-differs", swap(LAUNCH, "{id: y, learner: jal-ad@0.1}",
                                                       "{id: y, learner: jal-ad@0.1, params: {delta: 0.5}}"),
                "adrl: error: {dir}/run.yaml: agent 'y': learner 'jal-ad@0.1' says delta 0.1 but agent 'y' params says "
                "0.5; state delta once (either alone, or both equal)"),
    Case("experiment-delta-stated-twice", ("run", "--config", "{dir}/exp.yaml", "--out", "{dir}/out"),
         {"exp.yaml": "task: box-pushing\nmaps: [box9]\nnum_agents: 2\nvariants: [jal, jal-ad@0.1]\n"
                      "learner: {delta: 0.2}\n"},
         message="adrl: error: {dir}/exp.yaml: variant 'jal-ad@0.1' says delta 0.1 but learner.delta says 0.2; "
                 "state delta once (either alone, or both equal)"),
    with_launch("launch-unknown-learner", swap(LAUNCH, "learner: jal-ad@0.1}\n  - {id: y", "learner: telepathy}\n  - {id: y"),
                ("adrl: error: {dir}/run.yaml: unknown learner 'telepathy'; accepted are sarsa, all-actions, sarsa-ad[@DELTA], j"
                 "al, jal-ad[@DELTA], independent, observer, package.module:Class, or an 'adrl.learners' entry point")),
    with_launch("launch-plugin-module-missing", swap(LAUNCH, "learner: jal-ad@0.1}\n  - {id: y",
                                                     "learner: 'nomodule:Learner'}\n  - {id: y"),
                ("adrl: error: {dir}/run.yaml: learner 'nomodule:Learner': cannot import module 'nomodule' (No module named 'nom"
                 "odule')")),
    with_launch("launch-yaml-syntax", LAUNCH + "agents: [\n", ('adrl: error: {dir}/run.yaml: not valid YAML at line 10, column 1'
                                                               ": expected the node content, but found '<stream end>'")),
    with_launch("launch-yaml-repeated-key", LAUNCH + "episodes: 5\n", ('adrl: error: {dir}/run.yaml: not valid YAML at line 9, c'
                                                                       "olumn 1: key 'episodes' appears twice")),
    with_launch("launch-a-list", "- world: {}\n", ('adrl: error: {dir}/run.yaml: expected a mapping of keys at the top level, go'
                                                   "t [{'world': {}}]; accepted keys are world, agents, episodes, greedy_every, "
                                                   'greedy_rollouts, seed, run, learner, record, output, domain_id, resend_perio'
                                                   'd, network, engine, checkpoint_every, restart, max_restarts, step_timeout, l'
                                                   'ow_latency, loggers')),
    with_launch("launch-a-date", LAUNCH + "output: 2024-01-01\n", ('adrl: error: {dir}/run.yaml: value datetime.date(2024, 1, 1)'
                                                                   ' (date) is not accepted; use numbers, strings, true/false, l'
                                                                   'ists and mappings')),
    Case("launch-not-utf8", ("launch", "{dir}/run.yaml"), {"run.yaml": LAUNCH.encode() + b"# \xff\n"},
         message='adrl: error: {dir}/run.yaml: not UTF-8 text (byte 0xff at offset 229); a launch file must be UTF-8'),
    Case("launch-file-missing", ("launch", "{dir}/none.yaml"),
         message='adrl: error: cannot read launch file {dir}/none.yaml: No such file or directory'),
    Case("launch-output-is-a-file", ("launch", "{dir}/run.yaml", "--out", "{dir}/taken"),
         {"run.yaml": LAUNCH, "taken": "a file"}, message=('adrl: error: output folder {dir}/taken: {dir}/taken is a file; give '
                                                           'a folder path')),
    Case("launch-in-process-output-is-a-file", ("launch", "{dir}/run.yaml", "--in-process", "--out", "{dir}/taken"),
         {"run.yaml": LAUNCH, "taken": "a file"}, message=('adrl: error: output folder {dir}/taken: {dir}/taken is a file; give '
                                                           'a folder path')),
    # --- plugins ----------------------------------------------------------------------------------------------
    with_launch("plugin-not-a-learner", swap(LAUNCH, "learner: jal-ad@0.1}\n  - {id: y", "learner: 'mine:Learner'}\n  - {id: y"),
                ("adrl: error: agent 'x' (learner 'mine:Learner') is not a learner: it lacks act, learn, finish, greedy_componen"
                 't; a learner has act, learn, finish, greedy_component (adrl.protocol.learner, docs/agent-contract.md)'),
                {"mine.py": plugin("    pass")}),
    with_launch("plugin-not-a-class", swap(LAUNCH, "learner: jal-ad@0.1}\n  - {id: y", "learner: 'mine:LIMIT'}\n  - {id: y"),
                "adrl: error: a learner of the team could not be built: TypeError: 'int' object is not callable",
                {"mine.py": "LIMIT = 5\n"}),
    with_launch("plugin-constructor-raises", swap(LAUNCH, "learner: jal-ad@0.1}\n  - {id: y",
                                                  "learner: 'mine:Learner'}\n  - {id: y"),
                'adrl: error: a learner of the team could not be built: RuntimeError: no GPU here',
                {"mine.py": "class Learner:\n    def __init__(self, *args):\n        raise RuntimeError('no GPU here')\n"}),
    with_launch("plugin-act-raises", swap(LAUNCH, "learner: jal-ad@0.1}\n  - {id: y", "learner: 'mine:Learner'}\n  - {id: y"),
                ("adrl: error: agent 'x' (learner 'mine:Learner'): act() at the start state raised ZeroDivisionError: division b"
                 'y zero'),
                {"mine.py": plugin(ACTS_WELL.replace("return (0,)", "return 1 / 0"))}),
    with_launch("plugin-act-outside-its-set", swap(LAUNCH, "learner: jal-ad@0.1}\n  - {id: y",
                                                   "learner: 'mine:Learner'}\n  - {id: y"),
                ("adrl: error: agent 'x' (learner 'mine:Learner'): its first action is refused: action [7] of agent 0 is not in "
                 'its set at state (1, 1); accepted are [[-1], [0], [1]]'),
                {"mine.py": plugin(ACTS_WELL.replace("return (0,)", "return (7,)"))}),
    with_launch("plugin-act-returns-a-list", swap(LAUNCH, "learner: jal-ad@0.1}\n  - {id: y",
                                                  "learner: 'mine:Learner'}\n  - {id: y"),
                ("adrl: error: agent 'x' (learner 'mine:Learner'): its first action is refused: an action is a tuple of ints, go"
                 't [0] (list)'),
                {"mine.py": plugin(ACTS_WELL.replace("return (0,)", "return [0]"))}),
    # --- CLI arguments ----------------------------------------------------------------------------------------
    Case("cli-episodes-not-a-number", ("launch", "--episodes", "many", "{dir}/run.yaml"), {"run.yaml": LAUNCH},
         message="adrl launch: error: argument --episodes: invalid int value: 'many' (see adrl launch --help)"),
    Case("cli-episodes-negative", ("launch", "--episodes", "-3", "{dir}/run.yaml"), {"run.yaml": LAUNCH},
         message='adrl: error: episodes=-3 is out of range; accepted is [1, 1000000000]'),
    Case("cli-unknown-command", ("juggle",), message=("adrl: error: argument COMMAND: invalid choice: 'juggle' (choose from 'demo"
                                                      "', 'launch', 'discovery-server', 'keys', 'run', 'reproduce', 'sweep', 'map', '"
                                                      "info', 'replay', 'plot', 'rerun', 'repair') (see adrl --help)")),
    Case("cli-unknown-shipped-map", ("map", "g7"), message=('adrl: error: map file not found: g7 (expected a .map text file or a'
                                                            ' map_server .yaml)')),
    Case("cli-draw-under-a-file", ("map", "g1", "--draw", "{dir}/taken/g1.png"), {"taken": "a file"},
         message='adrl: error: output folder {dir}/taken: {dir}/taken is a file; give a folder path'),
    Case("cli-info-not-mcap", ("info", "{dir}/run.mcap"), {"run.mcap": b"not an mcap file at all"},
         message='adrl: error: {dir}/run.mcap: not an MCAP file (it does not start with the MCAP magic bytes)'),
    Case("cli-info-truncated", ("info", "{dir}/run.mcap"), {"run.mcap": b"\x89MCAP0\r\n" + b"\x01" * 40},
         message=("adrl: error: {dir}/run.mcap: truncated MCAP file (no footer; the recording was killed?). Run 'adrl repair {di"
                  "r}/run.mcap' to keep what was recorded")),
    Case("cli-map-into-closed-pipe", (), shell="adrl map g1 | head -c 10 > /dev/null", status=0),
]

REFUSED = [case for case in CASES if case.status != 0]
ACCEPTED = [case for case in CASES if case.status == 0]
