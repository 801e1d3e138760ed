"""The testbed's ground floor: errors, fields, frames, geometry, paths, detector names."""
