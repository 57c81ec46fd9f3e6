"""pi from Machin's formula, pi = 16 arctan(1/5) - 4 arctan(1/239), as an exact integer at a chosen
number of decimal digits: the one pi of the generators of exact constants (robot-bench gen-fixq-consts,
robot-bench gen-sincos-tab). Integer arithmetic only, no third-party packages.

Error: each arctan series is summed with 10 guard digits and truncated once, so pi_scaled(d) is
within 20 units of the last digit of pi * 10^d (the generators use 120 or 200 digits for
results of 64 to 128 bits)."""


def arctan_inv(x, digits):
    """arctan(1/x) * 10^digits as an integer (series, truncated), x >= 2."""
    scale = 10 ** (digits + 10)
    term = scale // x
    total, n, sign = term, 1, 1
    x2 = x * x
    while term:
        term //= x2
        n += 2
        sign = -sign
        total += sign * (term // n)
    return total // 10 ** 10


def pi_scaled(digits):
    """pi * 10^digits as an integer (Machin's formula)."""
    return 4 * (4 * arctan_inv(5, digits) - arctan_inv(239, digits))
