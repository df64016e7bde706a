#!/usr/bin/env python3
"""Identify the free parameters of the `validation-4m4t` preset from the paper's Table 3.

Everything but the 7N brake curve is fixed from public CRH2-class figures (masses, Davis,
a 1.5 s equivalent response time). The 7N curve is flat at `a_lo` up to `V_CORNER` km/h and falls
linearly to `a_hi` at 200 km/h: two free numbers, fitted by Newton's method to the two 7N tests.
The 6N curve is the default 6/7 of 7N, so the 6N test is a check, not a fit.

Usage: scripts/identify-validation.py [path/to/emu-brake]   (default: target/release/emu-brake)
It prints the fitted curve and the three errors; paste the curve into
src/presets/validation-4m4t.toml.
"""
import json, re, subprocess, sys, tempfile, pathlib

BIN = sys.argv[1] if len(sys.argv) > 1 else "target/release/emu-brake"
PRESET = pathlib.Path(__file__).resolve().parent.parent / "src/presets/validation-4m4t.toml"
V_CORNER = 120.0
TESTS = [("7N", 200.3, 1526.8), ("7N", 159.9, 953.0), ("6N", 139.5, 827.4)]


def config_text(a_lo, a_hi):
    text = PRESET.read_text()
    curve = f"7N = [[0.0, {a_lo:.6f}], [{V_CORNER}, {a_lo:.6f}], [200.0, {a_hi:.6f}]]"
    return re.sub(r"^7N = .*$", curve, text, flags=re.M)


def distances(a_lo, a_hi):
    with tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False) as f:
        f.write(config_text(a_lo, a_hi))
    out = []
    for level, v0, _ in TESTS:
        r = subprocess.run([BIN, "simulate", "--config", f.name, "--level", level,
                            "--v0", str(v0), "--json"], check=True, capture_output=True, text=True)
        out.append(json.loads(r.stdout)["stop_distance_m"])
    return out


def main():
    x = [1.0, 0.9]
    for it in range(20):
        d = distances(*x)
        res = [d[0] - TESTS[0][2], d[1] - TESTS[1][2]]
        if max(abs(r) for r in res) < 0.01:
            break
        h = 1e-4
        jac = []
        for j in range(2):
            xp = list(x); xp[j] += h
            dp = distances(*xp)
            jac.append([(dp[0] - d[0]) / h, (dp[1] - d[1]) / h])
        # jac[j][i] = d res_i / d x_j
        a, b, c, e = jac[0][0], jac[1][0], jac[0][1], jac[1][1]
        det = a * e - b * c
        dx0 = (-res[0] * e + res[1] * b) / det
        dx1 = (-res[1] * a + res[0] * c) / det
        x = [x[0] + dx0, x[1] + dx1]
    d = distances(*x)
    print(f"a_lo = {x[0]:.6f} m/s² (flat to {V_CORNER} km/h), a_hi = {x[1]:.6f} m/s² at 200 km/h")
    print(config_text(*x).splitlines()[[i for i, l in enumerate(config_text(*x).splitlines()) if l.startswith('7N')][0]])
    for (level, v0, test), s in zip(TESTS, d):
        print(f"{level} {v0:6.1f} km/h: test {test:7.1f} m, sim {s:7.1f} m, error {100*(s-test)/test:+.2f} %")


if __name__ == "__main__":
    main()
