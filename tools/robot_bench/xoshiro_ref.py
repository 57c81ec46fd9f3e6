"""Reference outputs of xoshiro256** seeded by splitmix64, for tests/sim/test_sensors.c.

An independent implementation (Python integers) of Blackman & Vigna's reference C code, used to
check host_sim/sensors.c's PRNG bit for bit. Usage: robot-bench xoshiro-ref
"""

from robot_bench import options

NAME = "xoshiro-ref"  # the subcommand (robot_bench/cli.py)
M = (1 << 64) - 1


def splitmix64(x):
    x = (x + 0x9E3779B97F4A7C15) & M
    z = x
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & M
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & M
    return x, z ^ (z >> 31)


def rotl(x, k):
    return ((x << k) | (x >> (64 - k))) & M


def xoshiro_outputs(seed, n):
    x, s = seed, []
    for _ in range(4):
        x, z = splitmix64(x)
        s.append(z)
    out = []
    for _ in range(n):
        r = (rotl((s[1] * 5) & M, 7) * 9) & M
        t = (s[1] << 17) & M
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        s[3] = rotl(s[3], 45)
        out.append(r)
    return out


def main(argv=None):
    options.parser(NAME, description=__doc__.splitlines()[0]).parse_args(argv)
    for seed in (0, 12345):
        print(seed, ", ".join("0x%016xULL" % v for v in xoshiro_outputs(seed, 3)))
    return 0
