"""The ``seamctl`` command line.

Subcommands are registered in :data:`COMMANDS`: each entry is a function that
adds its parser to the subparsers and sets ``func`` (called with the parsed
arguments, returning the exit status). To add a subcommand (``log``,
``decode``, ``plot``, ``run``, ``status``, ...), write an ``_add_<name>``
function and append it to COMMANDS.

Exit statuses, one convention for every subcommand (:mod:`seamctl.cliargs`,
docs/tools.md): 0 done, 1 environment (bus, DBC, core library), 2 bad
arguments or input, 3 the job ran and failed, 4 timeout, 5 a check failed,
130 interrupted, 141 stdout closed by its reader. Errors are one line on
stderr, never a traceback.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable, Sequence
from typing import TextIO

from seamctl import __version__
from seamctl import _core as core
from seamctl import cliargs
from seamctl import model as model_mod

PROG = "seamctl"

MODEL_DESCRIPTION = """\
Model a contact situation with the seamctl core.

Reads one JSON object (stdin, or --input FILE) and writes one JSON object to
stdout. Input:

  {"contacts": [{"point": [x, y, z], "normal": [x, y, z]}, ...],
   "tool_point": [x, y, z],     (optional; used with two contacts)
   "i": 0,                      (optional; base contact of the three-point basis)
   "description": "..."}        (optional free text)

0 to 5 contacts: a contact is a point (m) and the outward unit normal of the
environment surface there. 0, 1, 4, 5 contacts use the general model (model
"general", or "one_point" for one contact); 2 the two-point model (Roll,
Pitch, Yaw, Slide; seam, Slip, and with a tool point the tool plane and the
four distances, along_seam measured from the input origin); 3 the three-point
model (Slide_ij, Slide_ik, Rot_i about base contact i; the three pairwise
seams). Output fields: status ("ok" or the core's status name, e.g.
SC_ERR_PARALLEL_PLANES), model, twist_basis ([wx,wy,wz,vx,vy,vz] per row,
v = velocity of the body point at the input origin), wrench_basis
([Fx,Fy,Fz,Mx,My,Mz], moments about the input origin), normal_twists (the
twist moving each contact alone along its normal at 1 m/s, default metric),
and the per-model objects above. All in the input coordinates.

NaN and Infinity in the input are passed to the core, which answers
SC_ERR_NONFINITE_INPUT; the output never contains them."""

MODEL_EPILOG = """\
exit status:
  0  the model (and tool plane and distances, if asked for) succeeded
  3  the input is valid but the core answered a failure status: the JSON
     output is still printed and "status" names the first failure (model,
     tool plane, distances). A failed model has bases []; a failed tool plane
     or distances keeps the model's bases and carries its own "status".
  2  malformed input: a message on stderr names the field, e.g.
     "seamctl model: contacts[1].normal: expected 3 numbers, got 2"
  1  the core library could not be loaded (run `make` in the repository root)

examples:
  seamctl model < tools/examples/vgroove.json
  seamctl model --input tools/examples/corner.json --compact
  echo '{"contacts": [{"point": [0, 0, 0], "normal": [0, 0, 1]}]}' | seamctl model
  echo '{"contacts": [{"point": [0, 0, 0], "normal": [0, 0, 1]},
                      {"point": [0.1, 0, 0], "normal": [1, 0, 0]}],
         "tool_point": [0.05, 0.02, 0.1]}' | seamctl model
  seamctl model < tools/examples/pipe.json | python3 -m json.tool --sort-keys"""


def _cmd_model(args: argparse.Namespace) -> int:
    err: TextIO = sys.stderr
    try:
        text = cliargs.read_input(args.input)
    except cliargs.InputFileError as exc:
        print(f"{PROG} model: {'' if args.input in (None, '-') else '--input: '}{exc}", file=err)
        return model_mod.EXIT_BAD_INPUT
    try:
        doc, code = model_mod.run(model_mod.loads(text))
    except model_mod.InputError as exc:
        print(f"{PROG} model: {exc}", file=err)
        return model_mod.EXIT_BAD_INPUT
    except core.LibraryError as exc:
        print(f"{PROG} model: {exc}", file=err)
        return 1
    except AssertionError as exc:
        print(f"{PROG} model: internal error: {exc}", file=err)
        return 1
    sys.stdout.write(model_mod.dumps(doc, indent=None if args.compact else args.indent) + "\n")
    return code


#: The largest --indent (a larger one only makes the output huge).
MAX_INDENT = 16


def _add_model(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser(
        "model", help="model a contact situation (JSON in, JSON out)",
        description=MODEL_DESCRIPTION, epilog=MODEL_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--input", metavar="FILE",
                   help="read the contact situation from FILE instead of stdin ('-' = stdin)")
    p.add_argument("--indent", type=cliargs.integer(0, MAX_INDENT, "a number of spaces"), default=2, metavar="N",
                   help=f"indent the JSON output by N spaces, 0..{MAX_INDENT} (default: 2)")
    p.add_argument("--compact", action="store_true", help="write the JSON output on one line")
    p.set_defaults(func=_cmd_model)


#: Subcommand registrars, in the order `seamctl --help` lists them.
COMMANDS: list[Callable[[argparse._SubParsersAction], None]] = [_add_model]  # type: ignore[type-arg]

# The bus tools (docs/tools.md). Their modules import python-can, cantools and
# matplotlib only when a command runs, so `seamctl model` starts as fast as before.
from seamctl import decode as _decode  # noqa: E402
from seamctl import export as _export  # noqa: E402
from seamctl import keygen as _keygen  # noqa: E402
from seamctl import log as _log  # noqa: E402
from seamctl import plot as _plot  # noqa: E402
from seamctl import run as _run  # noqa: E402
from seamctl import status as _status  # noqa: E402
from seamctl import up as _up  # noqa: E402

COMMANDS += [_log.add_parser, _decode.add_parser, _plot.add_parser, _export.add_parser, _run.add_parser,
             _status.add_parser, _up.add_parser, _keygen.add_parser]


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every registered subcommand."""
    parser = cliargs.Parser(
        prog=PROG,
        description="Tools of the seamctl compliant-motion controller: the contact-model core "
                    "(model) and the CAN FD bus (log, decode, plot, export, run, status, up, keygen).",
        epilog="examples:\n"
               "  seamctl model < tools/examples/vgroove.json\n"
               "  seamctl log --can vcan0 -o run.blf\n"
               "  seamctl decode run.blf -o run.csv\n"
               "  seamctl plot run.blf --truth truth.jsonl -o plots/\n"
               "  seamctl export run.blf --truth truth.jsonl -o run.mcap\n"
               "  seamctl run tools/examples/vgroove.task --can vcan0\n"
               "  seamctl status --can vcan0\n"
               "  seamctl up vgroove --task\n"
               "  seamctl keygen ~/.config/seamctl/keys\n"
               "  seamctl model --help\n\n"
               "`seamctl COMMAND --help` describes each command; docs/tools.md the bus tools.\n"
               "The core library (for model) is build/lib/libseamctl.so of the repository\n"
               "(or $SEAMCTL_LIB); the DBC src/protocol/seamctl.dbc (or $SEAMCTL_DBC).",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(title="commands", dest="command", metavar="COMMAND")
    for add in COMMANDS:
        add(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the `seamctl` console script; returns the exit status."""
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:
        # only a subcommand that declares extra_args (run: arguments for a Python
        # script, after `--`) takes arguments it does not know
        if not getattr(args, "extra_args", False):
            parser.error("unrecognized arguments: " + " ".join(extra))
        args.args = extra[1:] if extra[0] == "--" else extra
    if getattr(args, "func", None) is None:
        parser.print_help(sys.stderr)
        return cliargs.EXIT_USAGE
    try:
        return int(args.func(args))
    except KeyboardInterrupt:
        print(f"{PROG} {args.command}: interrupted", file=sys.stderr)
        return cliargs.EXIT_INTERRUPTED
    except BrokenPipeError:
        # the reader of stdout went away (`seamctl decode ... | head`): stop quietly;
        # stdout goes to /dev/null so that the interpreter's final flush does not fail again
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
        return cliargs.EXIT_BROKEN_PIPE


if __name__ == "__main__":
    sys.exit(main())
