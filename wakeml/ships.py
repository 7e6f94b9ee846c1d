"""The ten vessels of Table 1 of the seed (SynthWakeSAR): dimensions [m] and six speeds [m/s]."""

from dataclasses import dataclass


@dataclass(frozen=True)
class Ship:
    """One vessel model.

    Attributes:
        key: the ``scene.ship`` name.
        name: the name in Table 1.
        label: class index used by the classifier (0-9).
        length, beam, draft: hull dimensions [m].
        speeds: the six speeds of Table 1 [m/s], 5 m/s to the ship's maximum.
    """

    key: str
    name: str
    label: int
    length: float
    beam: float
    draft: float
    speeds: tuple[float, float, float, float, float, float]


SHIPS: dict[str, Ship] = {
    s.key: s
    for s in (
        Ship("cargo_i", "Cargo I", 0, 195.0, 26.0, 7.1, (5.0, 6.2, 7.4, 8.6, 9.8, 11.0)),
        Ship("cargo_ii", "Cargo II", 1, 366.0, 51.0, 13.6, (5.0, 6.4, 7.8, 9.2, 10.6, 12.0)),
        Ship("tanker_i", "Tanker I", 2, 108.0, 17.0, 5.6, (5.0, 6.0, 7.0, 8.0, 9.0, 10.0)),
        Ship("tanker_ii", "Tanker II", 3, 228.0, 32.0, 11.0, (5.0, 5.8, 6.6, 7.4, 8.2, 9.0)),
        Ship("passenger_i", "Passenger Vessel I", 4, 86.0, 18.0, 2.5, (5.0, 5.6, 6.2, 6.8, 7.4, 8.0)),
        Ship("passenger_ii", "Passenger Vessel II", 5, 186.0, 28.0, 6.5, (5.0, 6.6, 8.2, 9.8, 11.4, 13.0)),
        Ship("hsc_i", "High Speed Craft I", 6, 100.0, 17.0, 2.5, (5.0, 7.8, 10.6, 13.4, 16.2, 19.0)),
        Ship("hsc_ii", "High Speed Craft II", 7, 31.0, 7.0, 3.8, (5.0, 8.0, 11.0, 14.0, 17.0, 20.0)),
        Ship("fishing_i", "Fishing Vessel I", 8, 70.0, 16.0, 8.0, (5.0, 5.8, 6.6, 7.4, 8.2, 9.0)),
        Ship("fishing_ii", "Fishing Vessel II", 9, 27.0, 8.0, 5.1, (5.0, 5.4, 5.8, 6.2, 6.6, 7.0)),
    )
}
"""Table 1, keyed by ``scene.ship`` name, in label order."""

NO_SHIP = "none"
