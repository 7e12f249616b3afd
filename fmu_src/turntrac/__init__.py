"""turntrac: steady turning traction of a twin-crawler vehicle on rheological deep-sea sediment.

Pure functions (standard library and numpy only) implementing Xu, Rao & Ma's turning-traction model,
Eqs (1)-(13), in the two readings of ``SPEC.md``; the soil cells' numerics (no equation of the model) in a
small C kernel loaded with ctypes (``native.py``). Shipped inside the FMUs as a project file; used
unchanged by the harness, the sweeps and the tests.
"""

from .classical import BEKKER, FIRM, RHEOLOGICAL, SOIL_MODELS
from .parameters import BASE_CASE, BASE_RADIUS, SOIL_RANGES, VEHICLE_RANGES, SoilParameters
from .readings import AS_PRINTED, CONSISTENT, READINGS, Reading, reading_of
from .steady import SteadyTurn, crawler_speeds, steady_turn, steady_turn_table
from .validation import InputRangeError

__all__ = [
    "BEKKER", "FIRM", "RHEOLOGICAL", "SOIL_MODELS",
    "AS_PRINTED", "BASE_CASE", "BASE_RADIUS", "CONSISTENT", "READINGS", "SOIL_RANGES", "VEHICLE_RANGES",
    "InputRangeError", "Reading", "SoilParameters", "SteadyTurn", "crawler_speeds", "reading_of",
    "steady_turn", "steady_turn_table",
]
