#!/usr/bin/env python3
"""Issue 13 point 4: the cheapest choice the error model allows for the 1000-sphere field
of assets/scenes/lod_field.toml (and lod_field_moving.toml, the same places), against
Gouraud 96x48 for every sphere, under a cost model you give.

    scripts/field_bound.py [T_IN_NS T_DRAW_NS T_PHONG_PX_NS] [BUDGET]

Every sphere in view gets a level (slices = 2 * stacks, 8 to 256, silhouette within
0.5 px) and a mode (Gouraud or Phong) so that the frame's RMSE,
sqrt(sum P e^2 / sum P), meets BUDGET (default 0.5) at the least total cost
(a Lagrange multiplier found by bisection). The errors are src/budget.rs's fitted model
(RMSE^2 = (a x)^2 + b x, x = step^2); the cost of a sphere of P pixels and level s is

    t_in * T  +  t_draw * T_f (1 - exp(-P / T_f))  [+ t_px * P for Phong]

with T = s^2 triangles and T_f = T / 2 front ones, of which about T_f (1 - exp(-P/T_f))
cover a pixel centre. Defaults: the still field's one-thread fit on a 2-core AMD EPYC VM
(0.53 ns in, 115 ns drawn) with Phong's perspective pixel at 12 ns. Prints the best
choice's modelled time, Gouraud 96x48's and their ratio, without the frame's fixed
part (5.9 ms in that fit), which brings the ratio closer to 1. Standard library only.
"""
import math
import sys


def spheres():
    """Projected (pixels, radius) of the field's spheres in view at 1920x1080."""
    eye, target = (0.0, 1.5, 3.0), (0.0, 0.0, -30.0)
    sub = lambda a, b: tuple(x - y for x, y in zip(a, b))
    dot = lambda a, b: sum(x * y for x, y in zip(a, b))
    unit = lambda a: tuple(x / math.sqrt(dot(a, a)) for x in a)
    cross = lambda a, b: (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
    fw = unit(sub(target, eye))
    rt = unit(cross(fw, (0.0, 1.0, 0.0)))
    up = cross(rt, fw)
    f = 540 / math.tan(math.radians(25))
    out = []
    for i in range(40):
        for k in range(25):
            d = sub((-39.0 + 2 * i, 0.0, -98.0 + 4 * k), eye)
            z = dot(d, fw)
            px, py, r = 960 + f * dot(d, rt) / z, 540 - f * dot(d, up) / z, f * 0.5 / z
            if -r < px < 1920 + r and -r < py < 1080 + r:
                out.append((math.pi * r * r, r))
    return out


FIT = {"gouraud": (50.96, 29.24), "phong": (12.07, 6.20)}
LEVELS = [8, 12, 16, 24, 32, 48, 64, 96, 128, 192, 256]


def error(mode, s):
    a, b = FIT[mode]
    x = (2 * math.pi / s) ** 2
    return math.sqrt((a * x) ** 2 + b * x)


def cost(mode, s, p, t_in, t_draw, t_px):
    tris = s * s
    front = tris / 2
    drawn = front * (1 - math.exp(-p / front))
    return t_in * tris + t_draw * drawn + (t_px * p if mode == "phong" else 0.0)


def main():
    args = [float(a) for a in sys.argv[1:]]
    t_in, t_draw, t_px = (x * 1e-9 for x in (args[:3] if len(args) >= 3 else [0.53, 115, 12]))
    budget = args[3] if len(args) >= 4 else 0.5
    field = spheres()
    total = sum(p for p, _ in field)
    options = []
    for p, r in field:
        # The silhouette's worst deviation, R (Δφ² + Δθ²) / 8 (src/budget.rs).
        fine = [s for s in LEVELS if r * ((2 * math.pi / s) ** 2 + (math.pi / (s / 2)) ** 2) / 8 <= 0.5]
        options.append([(cost(m, s, p, t_in, t_draw, t_px), p * error(m, s) ** 2) for s in fine for m in FIT])
    pick = lambda lam: [min(o, key=lambda c: c[0] + lam * c[1]) for o in options]
    lo, hi = 1e-15, 1e-2
    for _ in range(100):
        lam = math.sqrt(lo * hi)
        if sum(c[1] for c in pick(lam)) > budget * budget * total:
            lo = lam
        else:
            hi = lam
    best = pick(hi)
    t_best = sum(c[0] for c in best)
    rmse = math.sqrt(sum(c[1] for c in best) / total)
    t_fixed = sum(cost("gouraud", 96, p, t_in, t_draw, t_px) for p, _ in field)
    print(f"{len(field)} spheres in view; best choice {t_best * 1e3:.1f} ms (frame RMSE {rmse:.2f}), "
          f"Gouraud 96x48 {t_fixed * 1e3:.1f} ms: {t_fixed / t_best:.2f}x")


if __name__ == "__main__":
    main()
