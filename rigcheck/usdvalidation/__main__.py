"""``python -m rigcheck.usdvalidation``: print the folder to put on ``PXR_PLUGINPATH_NAME``;
``--write-plugin-info`` regenerates ``plugInfo.json`` from the rule registry (after adding a rule)."""

from __future__ import annotations

import argparse

from . import plugin_path, write_plugin_info


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m rigcheck.usdvalidation", description=__doc__)
    parser.add_argument("--write-plugin-info", action="store_true", help="regenerate plugInfo.json")
    args = parser.parse_args(argv)
    if args.write_plugin_info:
        print(write_plugin_info())
    else:
        print(plugin_path())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
