#!/usr/bin/env python3
"""Three build-invariance statistics of the PHM09 study (docs/phm09-study.md, "What evidence
the chipped gear leaves at 50 Hz"), computed outside the tool to check whether anything tells
the chipped 24T at 50 Hz from the rebuilds of builds 4 and 6.

    python3 scripts/phm09_build_statistics.py DIR     # DIR: helical{1..6}_{30,50}hz_{High,Low}_{1,2}.zip

Needs numpy. Each file is resampled to the idler angle (idler = input / 3; the tachometer has
10 pulses per input revolution) and compared with build 1's training file (run 1 for split 1,
run 2 for split 2) of the same speed, load and channel. Prints, per statistic, split and
channel, the values of the held-out healthy file, the chipped gear at 50 Hz, the broken gears
and builds 4 and 6, and the AUC of the gear builds (2, 3, 5) against 4 and 6.
"""
import io
import sys
import zipfile

import numpy as np

FS = 200000 / 3  # sampling rate of the PHM09 files, Hz
N = 8192  # points per idler revolution
CASES = [(c, s, l, r) for c in range(1, 7) for s in (30, 50) for l in ("High", "Low") for r in (1, 2)]


def load(d, c, s, l, r):
    z = zipfile.ZipFile(f"{d}/helical{c}_{s}hz_{l}_{r}.zip")
    return np.loadtxt(io.TextIOWrapper(z.open(z.namelist()[0])))


def idler_resample(a):
    """Channels 0, 1 resampled to N points per idler revolution; revolutions; input speed (Hz)."""
    t = np.arange(len(a)) / FS
    tach = a[:, 2]
    thr = 0.5 * (tach.max() + tach.min())
    up = np.where((tach[:-1] < thr) & (tach[1:] >= thr))[0]
    tc = (up + (thr - tach[up]) / (tach[up + 1] - tach[up])) / FS
    idler = np.arange(len(tc)) / 30.0  # idler revolutions at each pulse
    nrev = int(np.floor(idler[-1]))
    tq = np.interp(np.arange(nrev * N) / N, idler, tc)
    return np.array([np.interp(tq, t, a[:, ch]) for ch in (0, 1)]), nrev, 0.1 / np.median(np.diff(tc))


def segment_of(k):
    i = np.round(k / 24).astype(int)
    return i, np.abs(k - 24 * i) <= 12


def modulation(x, nrev, nyq, parts=3):
    """Envelope energy at idler orders 1..30 not divisible by 3 over the squared mean envelope,
    the signal band-passed to the 24T's own segments (24i ± 12, odd i), one value per part."""
    X = np.fft.rfft(x)
    k = np.arange(len(X)) / nrev
    i, inseg = segment_of(k)
    m = inseg & (i % 2 == 1) & (k < nyq)
    Y = np.zeros(len(x), complex)
    Y[: len(X)][m] = 2 * X[m]
    env = np.abs(np.fft.ifft(Y)) ** 2
    own = [q for q in range(1, 31) if q % 3]
    out, nr = [], nrev // parts
    for p in range(parts):
        e = np.fft.rfft(env[p * nr * N : (p + 1) * nr * N].reshape(nr, N).mean(0)) / N
        out.append(2 * np.sum(np.abs(e[own]) ** 2) / e[0].real ** 2)
    return np.log(out)


def segments(x, nrev, nyq):
    """Energy of each segment 24i ± 12 of the whole-file SA, orders not divisible by 3."""
    s = np.abs(np.fft.rfft(x.reshape(nrev, N).mean(0))) ** 2
    return np.array([s[[q for q in range(24 * i - 12, 24 * i + 12) if q % 3]].sum() for i in range(1, int(nyq // 24))])


def sync_parts(x, nrev, nyq, revs=4):
    """Synchronous (debiased) and non-synchronous energy at the 24T's own orders in blocks of
    `revs` idler revolutions, and the energy at non-integer orders in its own segments."""
    nb = nrev // revs
    X = np.fft.rfft(x[: nb * revs * N].reshape(nb, revs * N), axis=1)
    j = np.arange(X.shape[1])
    k = j / revs
    i, inseg = segment_of(k)
    odd = inseg & (i % 2 == 1) & (k < nyq)
    integer = j % revs == 0
    own = odd & integer & (np.round(k).astype(int) % 3 != 0)
    p = (np.abs(X) ** 2).mean(0)
    m = np.abs(X.mean(0)) ** 2
    coh = m - (p - m) / (nb - 1)
    return np.array([coh[own].sum(), (p - coh)[own].sum(), p[odd & ~integer].sum()])


def auc(pos, neg):
    return np.mean([(a > b) + 0.5 * (a == b) for a in pos for b in neg])


def main(d):
    mod, seg, syn = {}, {}, {}
    for key in CASES:
        xs, nrev, speed = idler_resample(load(d, *key))
        nyq = 0.9 * (FS / 2) / (speed / 3)  # 90 % of the Nyquist order of the idler
        mod[key] = [modulation(xs[ch], nrev, nyq) for ch in (0, 1)]
        seg[key] = [segments(xs[ch], nrev, nyq) for ch in (0, 1)]
        syn[key] = [sync_parts(xs[ch], nrev, nyq) for ch in (0, 1)]

    def neighbours(x, ref):
        n = min(len(x), len(ref))
        dd = 10 * np.log10(x[:n] / ref[:n])  # dd[j]: segment i = j + 1
        return max(dd[j] - 0.5 * (dd[j - 1] + dd[j + 1]) for j in range(2, n - 1, 2))

    stats = {
        "modulation z": lambda key, ch, tr: (mod[key][ch].mean() - mod[(1,) + key[1:3] + (tr,)][ch].mean())
        / mod[(1,) + key[1:3] + (tr,)][ch].std(ddof=1),
        "segment minus neighbours, dB": lambda key, ch, tr: neighbours(seg[key][ch], seg[(1,) + key[1:3] + (tr,)][ch]),
    }
    for q, name in enumerate(("synchronous own, dB", "non-synchronous own, dB", "non-integer own segments, dB")):
        stats[name] = lambda key, ch, tr, q=q: 10 * np.log10(syn[key][ch][q] / syn[(1,) + key[1:3] + (tr,)][ch][q])
    for name, f in stats.items():
        print(f"== {name}")
        for tr in (1, 2):
            for ch, chan in enumerate(("input_side", "output_side")):
                v = {key: f(key, ch, tr) for key in CASES if not (key[0] == 1 and key[3] == tr)}
                pick = lambda cond: np.round([x for key, x in v.items() if cond(key)], 1)
                gear = [x for key, x in v.items() if key[0] in (2, 3, 5)]
                other = [x for key, x in v.items() if key[0] in (4, 6)]
                print(f"split {tr} {chan}: AUC gear vs 4, 6 = {auc(gear, other):.2f}")
                print(f"  held-out healthy {pick(lambda k: k[0] == 1)}")
                print(f"  chipped 50 Hz    {pick(lambda k: k[0] == 2 and k[1] == 50)}")
                print(f"  broken (3, 5)    {pick(lambda k: k[0] in (3, 5))}")
                print(f"  builds 4, 6      {np.sort(pick(lambda k: k[0] in (4, 6)))}")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
