"""SICK LMS291-S14 "FAST" road LIDAR over RS-422 (thesis 4.3): telegram codec, serial driver,
device emulator and the bus node.

The protocol follows the LMS2xx telegram listing (../shared/spec/sick/lms2xx-telegram-listing.txt);
section numbers in docstrings refer to that listing unless they say "thesis".
"""
