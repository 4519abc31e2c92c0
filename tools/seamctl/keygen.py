"""``seamctl keygen DIR``: a fresh key directory for the authenticated bus
(docs/security.md): ``operator.key`` (operator -> controller, the TASK_*
frames), ``drive.key`` (controller -> drives, JOINT_CMD) and ``sensor.key``
(drives and F/T sensor -> controller, JOINT_STATE_SEC and FT_SENSOR_SEC where
sensor_auth is on), random AES-128 keys, mode 0600 in a 0700 directory.
Existing keys are kept unless --force.
"""
from __future__ import annotations

import argparse
import sys
from typing import Any

from seamctl import cliargs, secoc

EPILOG = """\
examples:
  seamctl keygen ~/.config/seamctl/keys
  export SEAMCTL_KEYS=~/.config/seamctl/keys   # the controller, the simulator and seamctl run read it

Give the operator key to the task scripts' host only, the drive key to the
drives only and the sensor key to the drives and the F/T sensor only (the
controller needs all three). Keep the directory out of any
repository. Rotation: make a new directory, restart the drives, the
controller and the scripts with it (docs/security.md, "Keys").

exit status: 0 written, 2 a key exists (without --force) or the directory
cannot be written."""


def run_cli(args: Any) -> int:
    try:
        written = secoc.keygen(args.dir, force=args.force)
    except secoc.KeyFileError as exc:
        print(f"seamctl keygen: {exc}", file=sys.stderr)
        return cliargs.EXIT_USAGE
    for p in written:
        print(p)
    return cliargs.EXIT_OK


def add_parser(sub: Any) -> None:
    p = sub.add_parser("keygen", help="make the keys of the authenticated bus",
                       description=__doc__.strip(), epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("dir", metavar="DIR", help="key directory to make (mode 0700)")
    p.add_argument("--force", action="store_true", help="replace existing keys")
    p.set_defaults(func=run_cli)
