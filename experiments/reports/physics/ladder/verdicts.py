"""python verdicts.py ROOT OUT.csv files... : analyze each layout (default method, no time limit) with the legocp at ROOT."""
import sys, time, csv, os
sys.path.insert(0, sys.argv[1])
import numpy as np
from legocp.layout import read_layout
from legocp.physics import analyze
out = sys.argv[2]
new = not os.path.exists(out)
with open(out, 'a', newline='') as fh:
    w = csv.writer(fh)
    if new: w.writerow(['layout', 'bricks', 'stable', 'method', 'max_utilisation', 'kind', 'failing_joints', 'failing_bricks', 'cpu_s', 'wall_s', 'load'])
    for p in sys.argv[3:]:
        lay = read_layout(p)[0]
        t = time.process_time(); t0 = time.perf_counter()
        r = analyze(lay, 'table')
        cpu, wall = time.process_time() - t, time.perf_counter() - t0
        mu = r.max_utilisation
        w.writerow([os.path.basename(p)[:-5], lay.n_bricks, r.stable, r.method, None if mu is None or mu != mu else round(float(mu), 4), getattr(r, 'utilisation_kind', ''), len(r.failing_joints), len(r.failing_bricks), round(cpu, 3), round(wall, 3), os.getloadavg()[0]])
        fh.flush()
