"""Prints the integer constants of firmware/core/fixq.c (sin/cos kernels): 2/pi in 0.64 unsigned,
and the Taylor coefficients of sin(pi/2 f) / f and cos(pi/2 f) in w = f^2, as Q3.60 int64.
Exact rational arithmetic (pi from Machin's formula with 200 digits, tools/robot_bench/machin_pi.py), no
third-party packages.
Usage: robot-bench gen-fixq-consts"""
from fractions import Fraction

from robot_bench.machin_pi import pi_scaled
from robot_bench import options

NAME = "gen-fixq-consts"  # the subcommand (robot_bench/cli.py)


def pi_fraction(digits=200):
    return Fraction(pi_scaled(digits), 10 ** digits)


def rnd(fr):
    """Round a Fraction to the nearest integer, ties away from zero."""
    s = -1 if fr < 0 else 1
    a = abs(fr)
    return s * int(a + Fraction(1, 2))


def main(argv=None):
    options.parser(NAME, description=__doc__.splitlines()[0]).parse_args(argv)
    pi = pi_fraction()
    half_pi = pi / 2
    print("#define TWO_OVER_PI_U0_64 UINT64_C(%d)" % rnd(Fraction(2) / pi * 2 ** 64))
    fact = 1
    sin_c, cos_c = [], []
    for n in range(0, 16):
        if n > 0:
            fact *= n
        c = (-1) ** (n // 2) * half_pi ** n / fact
        (cos_c if n % 2 == 0 else sin_c).append(rnd(c * 2 ** 60))
    print("sin (k = 0..6):", ", ".join("INT64_C(%d)" % v for v in sin_c[:7]))
    print("cos (k = 0..7):", ", ".join("INT64_C(%d)" % v for v in cos_c[:8]))

