"""Sub-commands of `dexlaunch`; each file registers one (or a small family of) command(s).

Contract: a module here defines `register(subparsers: argparse._SubParsersAction) -> None`.
Keep imports at the top of these files light (stdlib only); import the real work in `func`.
"""
