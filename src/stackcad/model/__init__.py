"""The model: the DSL a user writes (``Stack``, parts, bodies and welds) and what it builds:
per-sheet region maps sliced from the parts' B-rep faces, with their 2D geometry.

Modules: ``stack`` (the DSL), ``parts`` (sheets, parts, shapes in), ``bodies`` (weld
groups), ``slicing`` (B-rep faces to footprints), ``sheetmap`` (regions per sheet),
``geometry`` (2D helpers on the chordal tolerance grid)."""
