"""Named built-in maps, generated deterministically from fixed seeds (no download needed).

=============  ==========  =====  =========================================================
name           size (m)    rooms  use
=============  ==========  =====  =========================================================
``studio``     6 x 5       2      quick training tests (:data:`SMALL_MAP`)
``apartment``  12 x 9      5      the default map (:data:`DEFAULT_MAP`); corridor and rooms
``house``      14 x 11     7      a larger family house with a corridor
``office``     18 x 8      8      a long corridor with offices on both sides
``villa``      24 x 18     12     four times the area of ``apartment`` (speed scaling)
=============  ==========  =====  =========================================================
"""

from __future__ import annotations

from functools import cache

from oi.envs.exploration.floorplan import HouseLayout
from oi.envs.exploration.generator import HouseSpec, generate_house
from oi.errors import MapError

#: name -> (spec, seed) of every built-in map.
BUILTIN_SPECS: dict[str, tuple[HouseSpec, int]] = {
    "studio": (HouseSpec(width=6.0, height=5.0, n_rooms=2, corridor=False), 11),
    "apartment": (HouseSpec(width=12.0, height=9.0, n_rooms=5), 7),
    "house": (HouseSpec(width=14.0, height=11.0, n_rooms=7), 3),
    "office": (HouseSpec(width=18.0, height=8.0, n_rooms=8, min_room=2.6), 5),
    "villa": (HouseSpec(width=24.0, height=18.0, n_rooms=12), 2),
}

#: Names of the built-in maps.
BUILTIN_MAPS: tuple[str, ...] = tuple(BUILTIN_SPECS)
#: The map used when none is given.
DEFAULT_MAP: str = "apartment"
#: A small map for quick training tests.
SMALL_MAP: str = "studio"
#: A map of four times the area of :data:`DEFAULT_MAP` (for speed scaling).
LARGE_MAP: str = "villa"


@cache
def builtin_layout(name: str) -> HouseLayout:
    """The HouseExpo layout of built-in map ``name``.

    Raises:
        MapError: ``name`` is not a built-in map.
    """
    if name not in BUILTIN_SPECS:
        raise MapError(f"unknown map {name!r}; expected a map file or one of {list(BUILTIN_MAPS)}")
    spec, seed = BUILTIN_SPECS[name]
    return generate_house(spec, seed, name=name)
