"""`rstar graph`: placeholder until its issue lands (registers no command yet)."""

COMMANDS: list = []
