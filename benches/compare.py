"""Reference implementations of skincal's hot loops, timed on this machine,
next to the figures skincal's own benches printed in the same run.

Run through benches/compare.sh, which installs numpy, Pillow and
scikit-learn into a throwaway virtual environment, runs the benches and
hands their output files to this script:

    python compare.py HALFTONE.txt PIGMENT.txt FIT.txt

References (the same work as the benches, same sizes):
- Floyd-Steinberg: Pillow's Image.convert('1') (C, one core) on the bench's
  5669 x 9449 plane of flat tiles, 8-bit.
- decomposition: numpy, a per-channel density table indexed by 16-bit codes
  and the 3 x 3 solve in double precision, on 12 Mpx.
- network LOO: scikit-learn's MLPRegressor (20, 30, 20), ReLU, Adam, batch 32,
  30 epochs on 899 patches; one fit timed, times 2 x 900 fits, and halved
  for the two cores.
"""

import re
import sys
import time
import warnings

import numpy as np
from PIL import Image


def best_of(runs, f):
    best = float("inf")
    for _ in range(runs):
        t = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t)
    return best


def pillow_floyd_steinberg():
    w, h = 5669, 9449
    x = np.arange(w) // 142
    y = np.arange(h) // 236
    level = ((x[None, :] * 31 + y[:, None] * 17) % 97) * 255 // 96
    img = Image.fromarray(level.astype(np.uint8))  # uint8 2-D: mode "L"
    seconds = best_of(3, lambda: img.convert("1"))
    return w * h / 1e6 / seconds


def numpy_decomposition():
    n = 4000 * 3000
    rng = np.random.default_rng(7)
    codes = rng.integers(2000, 62000, size=(n, 3), dtype=np.uint16)
    white = np.array([0.9, 0.8, 0.7])
    c = np.arange(65536) / 65535.0
    with np.errstate(divide="ignore"):
        lut = np.stack([-np.log(c / wc) for wc in white]).astype(np.float32)
    m = np.array([[0.4143, 0.2988, 1], [0.3570, 0.6838, 1], [0.8372, 0.6657, 1]])
    inv = np.linalg.inv(m)
    origin = np.array([0.1, 0.2, 0.3])
    offset = inv @ origin

    def run():
        d = np.stack([lut[k][codes[:, k]] for k in range(3)], axis=1).astype(np.float64)
        return (d @ inv.T - offset).astype(np.float32)

    seconds = best_of(3, run)
    return n / 1e6 / seconds


def sklearn_loo_seconds():
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.neural_network import MLPRegressor

    rng = np.random.default_rng(3)
    x = rng.uniform(0.2, 1.0, size=(899, 3))
    y = np.clip(np.column_stack([x[:, 0] * 0.3, x[:, 1] * 0.5, x[:, 2] * 0.4, x[:, 0] * x[:, 1]]), 0, 1)

    def fit():
        net = MLPRegressor(
            hidden_layer_sizes=(20, 30, 20),
            activation="relu",
            solver="adam",
            batch_size=32,
            learning_rate_init=1e-3,
            max_iter=30,
            tol=0.0,
            n_iter_no_change=1000,
            random_state=0,
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            net.fit(x, y)

    one = min(best_of(1, fit) for _ in range(5))
    return one, one * 2 * 900 / 2


def figure(path, pattern):
    text = open(path).read()
    m = re.search(pattern, text)
    if not m:
        sys.exit(f"compare.py: no figure matching {pattern!r} in {path}")
    return float(m.group(1))


def main():
    halftone, pigment, fit = sys.argv[1:4]
    fs_raster = figure(halftone, r"Raster, one plane .*one core: (\d+) Mpx/s")
    fs_serp = figure(halftone, r"Serpentine, one plane .*one core: (\d+) Mpx/s")
    fs_wave = figure(halftone, r"wavefront on \d+ threads: (\d+) Mpx/s")
    dec_lookup = figure(pigment, r"lookup path .*best (\d+) Mpx/s")
    dec_white = figure(pigment, r"white-image path .*best (\d+) Mpx/s")
    mlp = figure(fit, r"mlp\s+LOO both layers\s+([\d.]+) s")

    pil = pillow_floyd_steinberg()
    npy = numpy_decomposition()
    fit_one, fit_loo = sklearn_loo_seconds()

    rows = [
        ("Floyd-Steinberg raster, one core", f"{fs_raster:.0f} Mpx/s", f"Pillow {pil:.0f} Mpx/s", fs_raster / pil, ">= 2"),
        ("Floyd-Steinberg serpentine, one core", f"{fs_serp:.0f} Mpx/s", f"Pillow {pil:.0f} Mpx/s", fs_serp / pil, ""),
        ("Floyd-Steinberg raster, wavefront, all cores", f"{fs_wave:.0f} Mpx/s", f"Pillow {pil:.0f} Mpx/s", fs_wave / pil, ""),
        ("decomposition, 16-bit lookup", f"{dec_lookup:.0f} Mpx/s", f"numpy {npy:.0f} Mpx/s", dec_lookup / npy, ""),
        ("decomposition, white image", f"{dec_white:.0f} Mpx/s", f"numpy {npy:.0f} Mpx/s (lookup)", dec_white / npy, ""),
        (
            "network LOO, 2 layers x 900",
            f"{mlp:.1f} s",
            f"scikit-learn {fit_one * 1e3:.0f} ms a fit -> {fit_loo:.0f} s on 2 cores",
            fit_loo / mlp,
            "",
        ),
    ]
    print()
    print("| work | skincal | reference (same machine, same run) | speed ratio | target |")
    print("| --- | --- | --- | --- | --- |")
    for work, ours, ref, ratio, target in rows:
        print(f"| {work} | {ours} | {ref} | {ratio:.2f}x | {target} |")


if __name__ == "__main__":
    main()
