"""Paths: segments (line, arc, clothoid), speed laws, corners (loop, clothoid loop, blend, stop) and the sampler."""

from loopkin.paths.path import CartesianSamples, Path, PathTiming, Piece, chain
from loopkin.paths.segments import Arc, Clothoid, Line, Segment
from loopkin.paths.timing import Braking, Constant, SpeedLaw, StartUp

__all__ = [
    "Arc",
    "Braking",
    "CartesianSamples",
    "Clothoid",
    "Constant",
    "Line",
    "Path",
    "PathTiming",
    "Piece",
    "Segment",
    "SpeedLaw",
    "StartUp",
    "chain",
]
