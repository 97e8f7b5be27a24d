#!/usr/bin/env python3
"""Summary of benchmarks/barotropic_study.sh: per cruise size, package lag and
reference, the median over seeds of each segment's RMS (a, b) error against
the truth (deg) for the grid, the joint sinusoid, the hard-iron walk and the
recommended model; the pooled coverage of the joint, hard-iron and
recommended 95% ellipses; the mean fitted noise scale."""
import collections, glob, re, sys

root = sys.argv[1]
err = collections.defaultdict(list)
cov = collections.defaultdict(list)
segments = []
for f in sorted(glob.glob(root + '/l*_s*_n*/run_*.txt')):
    lag, seed, n, ref = re.search(r'l(\d+)_s(\d+)_n(\d+)/run_(\w+)\.txt', f).groups()
    key = (int(n), int(lag), ref)
    text = open(f).read()
    for seg, model, _, v in re.findall(
            r'^  (\S+)\s+(grid|joint|hard_iron|recommended)\s+n=(\d+)\s+([\d.]+)', text, re.M):
        err[key + (model, seg)].append(float(v))
        if seg not in segments:
            segments.append(seg)
    for name, v in re.findall(r"(?:Truth|True field) inside the (joint|hard-iron walk's|"
                              r"recommended model's) 95% ellipse: ([\d.]+)%", text):
        cov[key + (name.split()[0].split("'")[0],)].append(float(v) / 100)
    m = re.search(r'noise scale ([\d.]+)', text)
    if m:
        cov[key + ('noise',)].append(float(m.group(1)))


def median(x):
    x = sorted(x)
    return x[len(x) // 2] if x else float('nan')


print('n   lag ref    | grid | joint | hard_iron walk | recommended  (per segment: %s) | '
      'coverage joint / walk / recommended, noise scale' % ', '.join(segments))
for key in sorted({k[:3] for k in err}, key=lambda k: (k[0], k[1], k[2] != 'window')):
    cols = [' '.join('%5.2f' % median(err[key + (m, s)]) for s in segments)
            for m in ('grid', 'joint', 'hard_iron', 'recommended')]
    c = ' / '.join('%.3f' % (sum(cov[key + (k,)]) / max(1, len(cov[key + (k,)])))
                   for k in ('joint', 'hard-iron', 'recommended'))
    noise = sum(cov[key + ('noise',)]) / max(1, len(cov[key + ('noise',)]))
    print('%-3d %3d %-6s | %s | %s, %.2f' % (key[0], key[1], key[2], ' | '.join(cols), c, noise))
