"""Pure timing and numbering of a recording played once or in a loop."""

from __future__ import annotations

from hal.camera.files.timestamps import StampRow


class Timeline:
    """Frame k of playback (k counts across loops): which recorded frame, when, which number.

    With `rows` (a sidecar) and no `fps`, the recording's own intervals are replayed; with
    `fps`, frames are evenly spaced at that rate. Sequence numbers come from the rows when there
    are some, else 0, 1, 2, ... A loop restarts one mean frame period after the last frame, and
    its sequence numbers carry on upwards so a reader never sees them go back.
    """

    def __init__(self, n_frames: int, fps: float | None = None, rows: list[StampRow] | None = None) -> None:
        if n_frames <= 0:
            raise ValueError("a recording needs at least one frame")
        if rows is not None and len(rows) != n_frames:
            raise ValueError(f"{len(rows)} timestamp rows for {n_frames} frames")
        if rows is None and not fps:
            raise ValueError("need a frame rate or timestamp rows")
        self.n = n_frames
        self.rows = rows
        self.timed_by_rows = rows is not None and not fps
        if rows is not None and self.timed_by_rows:
            span = rows[-1].stamp_ns - rows[0].stamp_ns
            self.period_ns = span // (n_frames - 1) if n_frames > 1 else 66_666_667
        else:
            self.period_ns = round(1e9 / float(fps))  # type: ignore[arg-type]
        self.fps = float(fps) if fps else 1e9 / self.period_ns
        if self.timed_by_rows and rows is not None:
            self.loop_ns = rows[-1].stamp_ns - rows[0].stamp_ns + self.period_ns
        else:
            self.loop_ns = round(n_frames * 1e9 / self.fps)
        self.loop_seq = (rows[-1].sequence - rows[0].sequence + 1) if rows else n_frames

    def truncated(self, n_frames: int) -> Timeline:
        """The same timing for only the first `n_frames` frames (a file cut short)."""
        rows = self.rows[:n_frames] if self.rows is not None else None
        return Timeline(n_frames, None if self.timed_by_rows else self.fps, rows)

    def index(self, k: int) -> int:
        return k % self.n

    def offset_ns(self, k: int) -> int:
        """When frame k is due, from the start of playback."""
        lap, i = divmod(k, self.n)
        if self.timed_by_rows and self.rows is not None:
            return lap * self.loop_ns + self.rows[i].stamp_ns - self.rows[0].stamp_ns
        return round(k * 1e9 / self.fps)  # from k, not summed periods: no rounding drift

    def sequence(self, k: int) -> int:
        lap, i = divmod(k, self.n)
        if self.rows is not None:
            return lap * self.loop_seq + self.rows[i].sequence
        return k

    def recorded_stamp_ns(self, k: int) -> int | None:
        """The capture time in the recording (None without a sidecar), shifted by whole loops."""
        if self.rows is None:
            return None
        lap, i = divmod(k, self.n)
        return self.rows[i].stamp_ns + lap * self.loop_ns
