"""One error type for bad parameters, with the message users act on."""

from collections.abc import Iterable


class ParameterError(ValueError):
    """A parameter is out of its valid range or not one of its allowed values."""


def check_range(name: str, value: float, low: float, high: float, unit: str = "") -> float:
    """Return ``value`` if low <= value <= high, else raise a ParameterError naming all three.

    Args:
        name: the parameter's full config key, e.g. ``scene.wind_speed``.
        value: the value given.
        low, high: the inclusive valid range.
        unit: unit shown after the numbers.
    """
    suffix = f" {unit}" if unit else ""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ParameterError(
            f"{name} = {value!r} is not a number; valid range [{low:g}, {high:g}]{suffix}"
        ) from None
    if not (low <= number <= high):  # also rejects NaN
        raise ParameterError(
            f"{name} = {value!r}{suffix} is outside its valid range [{low:g}, {high:g}]{suffix}"
        )
    return number


def check_choice(name: str, value: object, choices: Iterable[object]) -> object:
    """Return ``value`` if it is one of ``choices``, else raise a ParameterError listing them."""
    options = list(choices)
    if value not in options:
        listed = ", ".join(str(c) for c in options)
        raise ParameterError(f"{name} = {value!r} is not one of: {listed}")
    return value
