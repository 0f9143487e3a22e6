#!/usr/bin/env bash
# Issue 13 point 4: the budget's choice against fixed settings, timed with `bench` in one
# run, alternating, over ROUNDS rounds (default 3); prints medians and ratios.
#
#   cargo run --release --example budget_cases > /tmp/budget_cases.txt
#   scripts/budget_bench.sh /tmp/budget_cases.txt [phong-raster binary]
#
# The cases file has lines `WxH budget {budget|fixed} mode slices stacks measured`
# (examples/budget_cases.rs). Added to them: the fixed default (Gouraud 128x64) at each
# budget at 160x120, and the 1000-sphere field of assets/scenes/lod_field.toml at
# 1920x1080 with a budget of 0.5 against single tessellations for every sphere.
set -euo pipefail
cases=${1:?cases file}
bin=${2:-target/release/phong-raster}
rounds=${ROUNDS:-3}
out=$(mktemp)
common=(--threads 2 --frames 300 --warmup 30 --json)
field=(--scene-file assets/scenes/lod_field.toml --size 1920x1080)
run() { # label, args...
    local label=$1; shift
    local ms
    ms=$("$bin" bench "$@" "${common[@]}" 2>/dev/null | python3 -c 'import sys, json; print(json.loads(sys.stdin.readline())["ms_median"])')
    echo "$label $ms" >>"$out"
}
for r in $(seq "$rounds"); do
    while read -r size budget kind mode slices stacks _; do
        if [ "$kind" = budget ]; then
            run "$size $budget budget" --size "$size" --max-error "$budget"
        else
            run "$size $budget fixed-$mode-${slices}x$stacks" --size "$size" --mode "$mode" --slices "$slices" --stacks "$stacks"
        fi
    done <"$cases"
    for budget in 0.3 1 3; do
        run "160x120 $budget default-gouraud-128x64" --size 160x120 --mode gouraud --slices 128 --stacks 64
    done
    run "field 0.5 budget" "${field[@]}" --max-error 0.5
    run "field 0.5 fixed-phong-128x64" "${field[@]}" --mode phong --slices 128 --stacks 64
    run "field 0.5 fixed-gouraud-96x48" "${field[@]}" --mode gouraud --slices 96 --stacks 48
    run "field 0.5 fixed-phong-64x32" "${field[@]}" --mode phong --slices 64 --stacks 32
done
python3 - "$out" <<'PY'
import sys, statistics, collections
ms = collections.defaultdict(list)
for line in open(sys.argv[1]):
    *label, v = line.split()
    ms[tuple(label)].append(float(v))
cases = collections.defaultdict(dict)
for (size, budget, what), v in ms.items():
    cases[(size, budget)][what] = statistics.median(v)
print(f"{'case':<18} {'budget ms':>9} {'best fixed':<26} {'ms':>7} {'budget/best':>11} {'default/budget':>14}")
for (size, budget), d in cases.items():
    b = d.pop("budget")
    default = d.pop("default-gouraud-128x64", None)
    best = min(d, key=d.get)
    extra = f"{default / b:14.2f}" if default else f"{'':>14}"
    print(f"{size + ' ' + budget:<18} {b:9.3f} {best:<26} {d[best]:7.3f} {b / d[best]:11.2f} {extra}")
    if size == "field":
        for k, v in sorted(d.items()):
            print(f"{'':<18} {'':>9} {k:<26} {v:7.3f} {'fixed/budget':>11} {v / b:.2f}")
PY
rm -f "$out"
