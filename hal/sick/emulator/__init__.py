"""A software LMS291-S14 on a pseudo-terminal: the protocol state machine (`device`), the
line model and pacing (`runner`), scan content (`scene`) and fault injection (`faults`)."""
