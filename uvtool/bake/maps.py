"""The maps `uvtool bake` makes and their channels (a light module: the CLI reads it for its choices)."""

#: map name -> channels of its raw values (the ``id`` map is written as RGB colours)
MAP_CHANNELS = {"normal": 3, "object-normal": 3, "position": 3, "displacement": 1, "ao": 1, "id": 1}
