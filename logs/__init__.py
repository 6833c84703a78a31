"""MCAP recording, batches, playback with a scroll bar, and replay of one module (thesis 5.1)."""
