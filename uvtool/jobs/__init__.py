"""File-level jobs, one module per command: read through `uvtool.io`, call the library, write
atomically, return (and write) a report built with `report`."""
