import sys, time, os
sys.path.insert(0, sys.argv[1])
from legocp.layout import read_layout
from legocp.physics import analyze
for p in sys.argv[3:]:
    lay = read_layout(p)[0]
    t = time.process_time()
    r = analyze(lay, 'table', method=sys.argv[2])
    print(os.path.basename(p)[:-5], lay.n_bricks, round(time.process_time() - t, 4), r.stable, round(os.getloadavg()[0], 1), flush=True)
