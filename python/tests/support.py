"""What several test files share: the repository root and the CLI binary the
tests compare against."""

import os
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[2]


def cli_binary():
    """The root workspace's `dcarc` binary (DCARC_CLI overrides), or None."""
    env = os.environ.get("DCARC_CLI")
    if env:
        return pathlib.Path(env)
    for profile in ("release", "debug"):
        p = ROOT / "target" / profile / "dcarc"
        if p.exists():
            return p
    return None
