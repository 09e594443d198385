"""Robustness sweep of both schedules: every built-in example and every scene in assets/scenes,
at h0 x each factor, for each seed, through `kmg mesh`; prints one line a run (exit code,
seconds, iterations, nodes, q_min) and, at the end, every run that did not exit 0.

    cargo build --release -p kmg-cli
    python3 tests/sweep/schedules.py target/release/kmg multilevel,paper 1,0.7,1.6,3 1,2
"""
import subprocess, json, sys, os, time, glob, tempfile
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
kmg = sys.argv[1]
scheds = sys.argv[2].split(',')
facs = [float(x) for x in sys.argv[3].split(',')]
seeds = [int(x) for x in sys.argv[4].split(',')]
cases = [('--example', e) for e in ['disc','disc-graded','lshape','polygon','hook','holes','cavity','two-circles']]
cases += [(None, f) for f in sorted(glob.glob(os.path.join(ROOT, 'assets/scenes/*.ron')))]
# base h0 per case
def base_h0(c):
    if c[0]:
        return {'disc':0.1,'disc-graded':0.05,'lshape':0.05,'polygon':0.055,'hook':0.0125,'holes':0.025,'cavity':0.0125,'two-circles':0.035}[c[1]]
    import re
    s=open(c[1]).read(); m=re.search(r'h0:\s*([0-9.eE+-]+)',s); return float(m.group(1)) if m else None
bad=[]
for c in cases:
    h=base_h0(c)
    for f in facs:
        for sd in seeds:
            for sc in scheds:
                js=tempfile.mktemp(suffix='.json')
                args=[kmg,'mesh','-q','--schedule',sc,'--seed',str(sd),'--stats-json',js]
                args += ([c[0],c[1]] if c[0] else [c[1]])
                if h: args += ['--h0', repr(h*f)]
                t=time.time(); r=subprocess.run(args,capture_output=True,text=True,timeout=300); dt=time.time()-t
                info=''
                try:
                    d=json.load(open(js)); os.unlink(js)
                    info=f"it={d.get('iterations')} n={d.get('nodes')} qmin={d.get('q_min', d.get('quality',{}).get('q_min') if isinstance(d.get('quality'),dict) else None)}"
                except Exception as e: info='nojson'
                line=f"{os.path.basename(c[1]):22s} f={f:<4} seed={sd} {sc:10s} rc={r.returncode} {dt:6.2f}s {info} {r.stderr.strip()[:150]}"
                print(line, flush=True)
                if r.returncode!=0: bad.append(line)
print("BAD:"); print("\n".join(bad))
