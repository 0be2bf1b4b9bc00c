"""The machine: what a laser and a material are. ``profiles`` reads the shipped and the
user's TOML profiles (materials, machines), ``speed`` is the speed model a material's
numbers feed. Nothing here knows a job: pens, timing and order live in ``stackcad.job``."""
