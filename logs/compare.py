"""Diff of a module's outputs against reference outputs, with numeric tolerances (thesis 5.1).

Messages are paired per topic in order (the n-th output with the n-th recorded one) and
compared field by field on their decoded bodies: numbers within `atol + rtol*|ref|`, numpy
arrays element-wise the same way, everything else exactly. A difference names the topic, the
message index, its log time and the field path, e.g. `dex/detect/x/lines #3 fits[0].c`.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from topics import codec


@dataclass(frozen=True)
class Difference:
    topic: str
    index: int
    log_time: int
    path: str
    got: str
    want: str

    def __str__(self) -> str:
        where = f"{self.topic} #{self.index}" + (f" {self.path}" if self.path else "")
        return f"{where} (log time {self.log_time}): {self.got} != reference {self.want}"


def _short(v: object) -> str:
    if isinstance(v, np.ndarray):
        return f"array{tuple(v.shape)}"
    s = repr(v)
    return s if len(s) <= 60 else s[:57] + "..."


def diff_values(got: object, want: object, path: str, atol: float, rtol: float,
                ignore: frozenset[str]) -> list[tuple[str, str, str]]:
    """(path, got, want) of every field that differs."""
    if isinstance(want, dict) and isinstance(got, dict):
        out = []
        for k in sorted(set(want) | set(got), key=str):
            p = f"{path}.{k}" if path else str(k)
            if str(k) in ignore:
                continue
            if k not in got or k not in want:
                out.append((p, _short(got.get(k, "<missing>")), _short(want.get(k, "<missing>"))))
                continue
            out += diff_values(got[k], want[k], p, atol, rtol, ignore)
        return out
    if isinstance(want, list) and isinstance(got, list):
        if len(got) != len(want):
            return [(f"{path} length", str(len(got)), str(len(want)))]
        out = []
        for i, (g, w) in enumerate(zip(got, want, strict=True)):
            out += diff_values(g, w, f"{path}[{i}]", atol, rtol, ignore)
        return out
    if isinstance(want, np.ndarray) or isinstance(got, np.ndarray):
        g, w = np.asarray(got), np.asarray(want)
        if g.shape != w.shape:
            return [(f"{path} shape", str(g.shape), str(w.shape))]
        if g.dtype.kind in "fc" or w.dtype.kind in "fc":
            ok = np.isclose(g, w, atol=atol, rtol=rtol, equal_nan=True)
        else:
            ok = g == w
        if not np.all(ok):
            i = tuple(int(x) for x in np.argwhere(~ok)[0])
            return [(f"{path}{list(i)}", _short(g[i].item()), _short(w[i].item()))]
        return []
    is_num = (int, float)
    if isinstance(want, is_num) and isinstance(got, is_num) and not isinstance(want, bool):
        if isinstance(want, float) or isinstance(got, float):
            if np.isclose(float(got), float(want), atol=atol, rtol=rtol, equal_nan=True):
                return []
        elif got == want:
            return []
        return [(path, _short(got), _short(want))]
    return [] if got == want else [(path, _short(got), _short(want))]


def compare(got: Iterable[tuple[str, int, bytes]], want: Iterable[tuple[str, int, bytes]],
            topics: set[str], *, atol: float = 1e-9, rtol: float = 1e-9,
            ignore: Iterable[str] = ()) -> list[Difference]:
    """Differences between two streams of (topic, log_time, data), on `topics` only."""
    g_by: dict[str, list[tuple[int, bytes]]] = defaultdict(list)
    w_by: dict[str, list[tuple[int, bytes]]] = defaultdict(list)
    for topic, t, data in got:
        if topic in topics:
            g_by[topic].append((t, data))
    for topic, t, data in want:
        if topic in topics:
            w_by[topic].append((t, data))
    ign = frozenset(ignore)
    out: list[Difference] = []
    for topic in sorted(topics):
        gs, ws = g_by[topic], w_by[topic]
        if len(gs) != len(ws):
            out.append(Difference(topic, min(len(gs), len(ws)), 0, "message count",
                                  str(len(gs)), str(len(ws))))
        for i, ((tg, dg), (_tw, dw)) in enumerate(zip(gs, ws, strict=False)):
            if dg == dw:
                continue
            try:
                bg = codec.decode_body(dg)
                bw = codec.decode_body(dw)
            except codec.DecodeError as exc:
                out.append(Difference(topic, i, tg, "", "undecodable", exc.reason))
                continue
            for path, a, b in diff_values(list(bg), list(bw), "", atol, rtol, ign):
                out.append(Difference(topic, i, tg, _body_path(path), a, b))
    return out


def _body_path(path: str) -> str:
    """`[3].fits[0].c` (inside the envelope) -> `fits[0].c`; `[0]` is the schema name."""
    if path.startswith("[3]"):
        return path[3:].lstrip(".")
    return {"[0]": "schema", "[1]": "major version", "[2]": "minor version"}.get(path, path)
