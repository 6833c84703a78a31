"""Which computer this `dexlaunch up` stands for, and what it runs (thesis 5.1: DEXLAUNCH
"automatically launch[es] the correct software on each computer")."""

from __future__ import annotations

from dexlaunch.manifest.model import Manifest
from dexlaunch.supervisor.launcher import Placement, this_host


class PlacementError(ValueError):
    pass


def choose_computers(man: Manifest, computer: str | None) -> list[str]:
    names = [c.name for c in man.computers]
    if computer == "all":
        return names
    if computer:
        if computer not in names:
            raise PlacementError(f"--computer {computer!r}: not in the manifest; "
                                 f"computers: {', '.join(names)}, or all")
        return [computer]
    if len(names) == 1:  # whatever this host is called (getfqdn can wait on DNS)
        return names
    hosts = this_host()
    match = [c.name for c in man.computers if hosts & {*c.hostnames, c.name}]
    if len(match) == 1:
        return match
    raise PlacementError(f"this host ({', '.join(sorted(hosts))}) matches "
                         f"{'several' if match else 'no'} computer of the manifest "
                         f"({', '.join(match or names)}); give --computer NAME or --computer all")


def placement(man: Manifest, computer: str | None, only: list[str] | None = None,
              listen: list[str] | None = None) -> Placement:
    chosen = choose_computers(man, computer)
    comps = [man.computer(n) for n in chosen]
    mods = [m for m in man.all_modules() if m.computer in chosen]
    if only:
        known = {m.name for m in mods}
        unknown = [n for n in only if n not in known]
        if unknown:
            raise PlacementError(f"--only: {', '.join(unknown)} not among the modules of "
                                 f"{', '.join(chosen)} ({', '.join(sorted(known)) or 'none'})")
        mods = [m for m in mods if m.name in only]
    eps = listen or [ep for c in comps for ep in c.listen]
    connect = [ep for c in comps for ep in man.launcher_connect(c)
               if ep not in eps and not any(ep in x.listen for x in comps)]
    return Placement(man, comps, mods, listen=list(dict.fromkeys(eps)),
                     connect=list(dict.fromkeys(connect)))
