"""IIDC (DCAM) firewire cameras through libdc1394 (thesis 4.2: DEXTER's DFK 21AF04 cameras)."""
