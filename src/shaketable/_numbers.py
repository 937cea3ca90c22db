"""Numbers as a calibration certificate writes them: a value and its standard uncertainty."""

from __future__ import annotations

import math

__all__ = ["with_uncertainty"]


def with_uncertainty(value: float, u: float | None, *, digits: int = 2, _scaled: bool = False) -> str:
    """``value +- u`` rounded as GUM 7.2.6 asks.

    ``value +- u`` with u to ``digits`` significant digits and the value to the same decimal place
    (GUM 7.2.6): ``with_uncertainty(4.000237, 0.000312)`` is ``"4.00024 +- 0.00031"``. Without a finite,
    positive u the value alone, to 6 significant digits; a u below about 1e-9 of the value (a noiseless record)
    after the value to 10 significant digits.
    """
    value = float(value)
    if not math.isfinite(value):
        return f"{value}"
    if u is None or not math.isfinite(u) or u <= 0:
        return f"{value:.6g}"
    if u < 1e-290 or 0 < abs(value) < 1e-290:  # so small that rounding to u's place leaves the float range
        return f"{value:.6g} +- {u:.2g}"
    place = math.floor(math.log10(u)) - (digits - 1)  # the decimal place of u's last digit
    if value != 0 and place < math.floor(math.log10(abs(value))) - 9:  # u below ~1e-9 of the value: a rounding's
        return f"{value:.10g} +- {u:.2g}"
    u_rounded = round(u, -place)
    if u_rounded >= 10.0 ** (place + digits):  # 0.0996 -> 0.10: one place fewer
        place += 1
        u_rounded = round(u, -place)
    decimals = max(-place, 0)
    big = max(abs(value), u_rounded)
    if not _scaled and (big >= 1e6 or (decimals > 6 and big < 1e-3)):  # a common power of ten: (1.000 +- 0.032)e-05
        exponent = math.floor(math.log10(big))
        scale = 10.0 ** exponent
        inner = with_uncertainty(value / scale, u / scale, digits=digits, _scaled=True)
        return f"({inner})e{exponent:+03d}"
    return f"{round(value, -place):.{decimals}f} +- {u_rounded:.{decimals}f}"
