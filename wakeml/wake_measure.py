"""Reading a Kelvin wake off an image: the half-angle of its cusp lines and its wavelength.

Both work in the image's own pixels, the ship at the centre, with the simulator's axes
(dim 0 is x, azimuth; dim 1 is y, ground range; headings from +x towards +y), and use
only what a user of the image would know: where the ship is and which way it heads.
"""

import math

import numpy as np
from scipy import ndimage


def _ray_profile(image: np.ndarray, angle_rad: float, start_px: float, stop_px: float) -> np.ndarray:
    """Bilinear samples along a ray from the image centre at ``angle_rad`` (from +x towards +y)."""
    n_x, n_y = image.shape
    distances = np.arange(start_px, stop_px, 0.5)
    x = 0.5 * n_x + distances * math.cos(angle_rad)
    y = 0.5 * n_y + distances * math.sin(angle_rad)
    return ndimage.map_coordinates(image, [x, y], order=1, mode="nearest")


def cusp_half_angle_deg(
    image: np.ndarray,
    heading_deg: float,
    radius_px: tuple[float, float],
    angles_deg: np.ndarray | None = None,
) -> float:
    """Half-angle [deg] of the wake's cusp lines: the direction, either side of the track behind
    the ship, along which the image's mean departure from its median is largest (mean of both arms).

    Args:
        image: (x, y) noise-free image, the ship at the centre.
        heading_deg: ship heading, from +x towards +y [deg].
        radius_px: the stretch of each ray used, in pixels from the ship.
        angles_deg: candidate half-angles (default 5-40 deg in 0.25 deg steps).
    """
    angles = np.arange(5.0, 40.0, 0.25) if angles_deg is None else angles_deg
    # The signed departure averaged along a ray: sea clutter of either sign cancels, a
    # line of one sign (bright or dark) adds up.
    contrast = image - np.median(image)
    astern = math.radians(heading_deg) + math.pi
    found = []
    for side in (-1.0, 1.0):
        strength = [
            abs(_ray_profile(contrast, astern + side * math.radians(a), *radius_px).mean()) for a in angles
        ]
        found.append(float(angles[int(np.argmax(strength))]))
    return float(np.mean(found))


def transverse_wavelength_m(
    image: np.ndarray,
    heading_deg: float,
    pixel_m: float,
    radius_px: tuple[float, float],
    band_m: tuple[float, float] = (8.0, 400.0),
) -> float:
    """Wavelength [m] of the transverse waves: the spectral peak of the image along the track
    behind the ship (averaged over five parallel lines a pixel apart), refined parabolically.

    Args:
        image: (x, y) noise-free image, the ship at the centre.
        heading_deg: ship heading, from +x towards +y [deg].
        pixel_m: pixel spacing [m].
        radius_px: the stretch of the track used, in pixels from the ship.
        band_m: wavelengths searched [m], at most half the stretch read.
    """
    astern = math.radians(heading_deg) + math.pi
    n_x, n_y = image.shape
    normal = (-math.sin(astern), math.cos(astern))
    distances = np.arange(*radius_px, 0.5)
    spectrum = None
    for offset in (-2.0, -1.0, 0.0, 1.0, 2.0):
        x = 0.5 * n_x + distances * math.cos(astern) + offset * normal[0]
        y = 0.5 * n_y + distances * math.sin(astern) + offset * normal[1]
        profile = ndimage.map_coordinates(image, [x, y], order=1, mode="nearest")
        profile = (profile - profile.mean()) * np.hanning(len(profile))
        power = np.abs(np.fft.rfft(profile, n=8 * len(profile))) ** 2
        spectrum = power if spectrum is None else spectrum + power
    assert spectrum is not None
    frequencies = np.fft.rfftfreq(8 * len(distances), d=0.5 * pixel_m)  # cycles per metre
    with np.errstate(divide="ignore"):
        wavelengths = np.where(frequencies > 0, 1.0 / frequencies, np.inf)
    # A spectral peak needs at least two periods inside the stretch read.
    longest = min(band_m[1], 0.5 * (radius_px[1] - radius_px[0]) * pixel_m)
    inside = (wavelengths >= band_m[0]) & (wavelengths <= longest)
    candidates = np.flatnonzero(inside)
    peak = int(candidates[np.argmax(spectrum[candidates])])
    if 0 < peak < len(spectrum) - 1:  # parabolic refinement of the peak frequency
        a, b, c = np.log(spectrum[peak - 1 : peak + 2] + 1e-300)
        shift = 0.5 * (a - c) / (a - 2 * b + c) if a - 2 * b + c != 0 else 0.0
        frequency = frequencies[peak] + shift * (frequencies[1] - frequencies[0])
    else:
        frequency = frequencies[peak]
    return float(1.0 / frequency)
