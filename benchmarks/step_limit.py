"""Which cells limit the integrator's step: per-cell RKF45 error of one trial step.

    python benchmarks/step_limit.py [--seed 2] [--t 5.5h]

Grows the standard run to time t, then evaluates the embedded error estimate
of one Fehlberg step of sizes 0.1, 0.3 and 1 s (in numpy, on the engine's
force kernel) and lists the six cells with the largest error, with their
verticality, length, height, surface penetration and contact load.
"""

import argparse

import numpy as np
from verticalization import preset
from verticalization.abm.simulation import Simulation
from verticalization.abm import integrator as ig
from verticalization.abm.forces import velocities
from verticalization.units import parse_duration

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--seed", type=int, default=2)
ap.add_argument("--t", default="5.5h")
args = ap.parse_args()
p = preset("paper")
sim = Simulation(p, seed=args.seed)
sim.advance_to(parse_duration(args.t, "--t"))
n = sim.n_cells
pairs, npairs = sim._current_pairs()
prm = sim.prm
def f(pos, dirn, length):
    v = np.zeros((n,6)); d = np.zeros((n,8))
    dd = dirn / np.linalg.norm(dirn, axis=1)[:,None]
    velocities(pos, dd, length, n, pairs, npairs, prm, np.zeros((n,6)), v, d, np.zeros((4,3)))
    return v
pos = sim.pos[:n].copy(); dirn = sim.dirn[:n].copy(); L = sim.length[:n].copy()
# Fehlberg's tableau, as in the compiled loop.
A = [[], [ig._A21], [ig._A31, ig._A32], [ig._A41, ig._A42, ig._A43],
     [ig._A51, ig._A52, ig._A53, ig._A54], [ig._A61, ig._A62, ig._A63, ig._A64, ig._A65]]
E = [ig._E1, 0.0, ig._E3, ig._E4, ig._E5, ig._E6]
def errs(h):
    ks=[]
    for s in range(6):
        y = np.hstack([pos, dirn]).copy()
        for j,a in enumerate(A[s]): y += h*a*ks[j]
        ks.append(f(y[:,:3], y[:,3:], L))
    e = sum(h*E[j]*ks[j] for j in range(6))
    er = np.linalg.norm(e[:,:3],axis=1); en = np.linalg.norm(e[:,3:],axis=1)*L/2
    return np.maximum(er,en), er, en
c = sim.cells()
nz = np.abs(c["director"][:,2]); z = c["position"][:,2]
low = z - 0.5*L*nz
for h in (0.1, 0.3, 1.0):
    e, er, en = errs(h)
    k = np.argsort(e)[::-1][:6]
    print(f"h={h}: max err/atol={e.max()/p.atol:.3g}; worst cells:")
    for i in k:
        print(f"   i={i} err={e[i]/p.atol:.3g} (r {er[i]/p.atol:.3g}, n {en[i]/p.atol:.3g}) nz={nz[i]:.3f} l={L[i]:.2f} z={z[i]:.3f} penetration={(p.radius-low[i]):.4f}um contacts={c['n_contacts'][i]} f={c['force_inplane_sum'][i]:.1f}")
