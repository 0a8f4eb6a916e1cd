# The thesis script's 1000-sphere oedometer drainage in YADE 2023.02a, timed (issue 13 Deliver 5
# / issue 14; BENCHMARKS.md "Explicit DEM, same-run side-by-side with YADE 2023.02a").
#
# The scene, consolidation and drainage are those of YADE's example
# examples/FluidCouplingPFV/drainage-2PFV-Yuan_and_Chareyre_2017.py (Debian yade 2023.02a:
# /usr/share/doc/yade/examples/FluidCouplingPFV/), line for line, without its plots, VTK and text
# output: seed 1, 1000 spheres, 15° compaction, 30° relaxation, reference state, oedometer
# (stressMask 2, bottom fixed), UnsaturatedEngine with trapping, 150 steps pg = 1e-5 + 0.1·k,
# each relaxed in 1000-iteration rounds to unbalancedForce < 0.01. This is the run that produced
# tests/fixtures/yade-mech (its README; the same command repeats bit for bit), so the printed
# contacts, porosity, final s_w and peak ε_yy check the state against the fixture.
#
#   yade -j1 -n -x benches/yade/oedometer_drainage.py
# prints the consolidation and drainage wall times, iterations, and a check line.
#
#   TRAP=0 OUT=steps.csv yade -j1 -n -x benches/yade/oedometer_drainage.py
# also writes one row per step (step, pg, pc, sw, eps_yy, cs_yy, unb; the columns of the
# fixture's steps file: cs_yy = Σ f_y·(contact point − centre)_y / V_box over the spheres, V_box
# the reference wall box) — the data of tests/fixtures/yade-mech-rerun (TRAP=0: without-trap,
# isPhaseTrapped = False; default 1). Writing the rows adds a Python loop per step: time the
# run without OUT. COMP=deg sets the compaction friction (default the script's 15°; 0 gives a
# dense packing); STATE=prefix writes the reference state as prefix_packing.txt (`# xmin=..`
# header of the wall faces, `x y z r` lines) and prefix_contacts.csv (the fixture's formats,
# for `porestudy dem import`). EOED=0.01 measures the oedometric modulus (top stress +1 %)
# instead of the drainage. ZEROVEL=1 sets every velocity to zero at the reference state (as a
# state read from the files, which hold none).
import math
import os
import time

from yade import pack, utils
from yade.wrapper import *  # noqa: F401,F403 (also preloaded by yade)
from yade.minieigenHP import Vector3
import numpy

t_start = time.time()
seed, num_spheres, compFricDegree, confiningS = 1, 1000, float(os.environ.get('COMP', '15')), -1e5
psdSizes, psdCumm = [.599, 0.6, 0.849, 0.85, 1.0, 1.40], [0., 0.35, 0.35, 0.70, .70, 1.]
sp = pack.SpherePack()
mn, mx = Vector3(0, 0, 0), Vector3(10, 10, 10)
sp.makeCloud(minCorner=mn, maxCorner=mx, psdSizes=psdSizes, psdCumm=psdCumm, distributeMass=True, num=num_spheres, seed=seed)
O.materials.append(FrictMat(young=15e7, poisson=.4, frictionAngle=math.radians(compFricDegree), density=2600, label='spheres'))
O.materials.append(FrictMat(young=15e7, poisson=.4, frictionAngle=0, density=0, label='frictionless'))
O.bodies.append(utils.aabbWalls((mn, mx), thickness=0, material='frictionless'))
O.bodies.append([utils.sphere(center, rad, material='spheres') for center, rad in sp])
triax = TriaxialStressController(internalCompaction=True, goal1=confiningS, goal2=confiningS, goal3=confiningS, max_vel=10, label="triax")
newton = NewtonIntegrator(damping=0.4)
O.engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Box_Aabb()]),
        InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Box_Sphere_ScGeom()], [Ip2_FrictMat_FrictMat_FrictPhys()],
                        [Law2_ScGeom_FrictPhys_CundallStrack()]),
        GlobalStiffnessTimeStepper(active=1, timeStepUpdateInterval=100, timestepSafetyCoefficient=0.8), triax, newton
]
while 1:
    O.run(1000, True)
    if utils.unbalancedForce() < 0.01 and abs(triax.goal1 - triax.meanStress) / abs(triax.goal1) < 0.001:
        break
triax.internalCompaction = False
utils.setContactFriction(math.radians(30))
while 1:
    O.run(1000, True)
    if utils.unbalancedForce() < 0.001 and abs(triax.goal1 - triax.meanStress) / abs(triax.goal1) < 0.001:
        break
triax.depth0, triax.height0, triax.width0 = triax.depth, triax.height, triax.width
n_contacts_ref = O.interactions.countReal()
O.run(1000, True)
ei1 = -triax.strain[1]
if os.environ.get('STATE'):
    pre = os.environ['STATE']
    w = [O.bodies[k].state.pos[k // 2] for k in range(6)]
    sph = [b for b in O.bodies if isinstance(b.shape, Sphere)]
    with open(pre + '_packing.txt', 'w') as fh:
        fh.write('# xmin=%.12g ymin=%.12g zmin=%.12g xmax=%.12g ymax=%.12g zmax=%.12g n=%d seed=%d comp_fric_deg=%g\n'
                 % (w[0], w[2], w[4], w[1], w[3], w[5], len(sph), seed, compFricDegree))
        for b in sph:
            fh.write('%.12e %.12e %.12e %.12e\n' % (b.state.pos[0], b.state.pos[1], b.state.pos[2], b.shape.radius))
    with open(pre + '_contacts.csv', 'w') as fh:
        fh.write('id1,id2,fn_x,fn_y,fn_z,fs_x,fs_y,fs_z,cp_x,cp_y,cp_z,penetration_depth,kn,ks\n')
        for i in O.interactions:
            if not i.isReal:
                continue
            fn, fs, cp = i.phys.normalForce, i.phys.shearForce, i.geom.contactPoint
            fh.write('%d,%d,%.10e,%.10e,%.10e,%.10e,%.10e,%.10e,%.12e,%.12e,%.12e,%.10e,%.10e,%.10e\n'
                     % (i.id1, i.id2, fn[0], fn[1], fn[2], fs[0], fs[1], fs[2], cp[0], cp[1], cp[2],
                        i.geom.penetrationDepth, i.phys.kn, i.phys.ks))
t_consolidation = time.time() - t_start
iter_consolidation = O.iter

if os.environ.get('ZEROVEL'):
    # Start the drainage at rest, as a state read from the packing and contacts files (they
    # hold no velocities): a check of what the files leave out.
    for b in O.bodies:
        b.state.vel = Vector3(0, 0, 0)
        b.state.angVel = Vector3(0, 0, 0)
triax.stressMask = 2
triax.goal1 = triax.goal3 = 0
triax.goal2 = triax.stress(3)[1]
triax.wall_bottom_activated = 0
if os.environ.get('EOED'):
    # Oedometric modulus instead of the drainage (the fixture's test, README §2): top goal
    # ×(1 + EOED) (e.g. 0.01), 1000-iteration rounds to unbalancedForce < 0.01, E = −Δσ_top/Δε_yy
    # (stress negative in compression, eps_yy positive).
    f = float(os.environ['EOED'])
    s0, e0 = triax.stress(3)[1], -triax.strain[1]
    triax.goal2 = s0 * (1.0 + f)
    while 1:
        O.run(1000, True)
        if utils.unbalancedForce() < 0.01:
            break
    print("eoed: E = %.6e Pa (top stress %.6e -> %.6e Pa, d eps_yy %.6e, %d iterations)" %
          (-(triax.stress(3)[1] - s0) / (-triax.strain[1] - e0), s0, triax.stress(3)[1], -triax.strain[1] - e0, O.iter - iter_consolidation))
    import sys
    sys.exit(0)
unsat = UnsaturatedEngine()
meanDiameter = (O.bodies[-1].shape.radius + O.bodies[6].shape.radius) / 2.
unsat.bndCondIsPressure = [0, 0, 1, 1, 0, 0]
unsat.bndCondValue = [0, 0, -1e8, 0, 0, 0]
unsat.isPhaseTrapped = os.environ.get('TRAP', '1') == '1'
out_path = os.environ.get('OUT')
rows = []
V_box = triax.width * triax.height * triax.depth
unsat.initialization()
unsat.surfaceTension = 10
t0 = time.time()
t_dem = 0.0
eps_peak, step_peak = -1.0, -1
for k, pg in enumerate(numpy.arange(1.0e-5, 15.0, 0.1)):
    unsat.bndCondValue = [0, 0, (-1.0) * pg * unsat.surfaceTension / meanDiameter, 0, 0, 0]
    unsat.invasion()
    unsat.computeCapillaryForce()
    for b in O.bodies:
        O.forces.setPermF(b.id, unsat.fluidForce(b.id))
    td = time.time()
    while 1:
        O.run(1000, True)
        if utils.unbalancedForce() < 0.01:
            break
    t_dem += time.time() - td
    eps = -(triax.strain[1] + ei1)  # eps_yy of the fixture's steps file (compression > 0)
    if out_path:
        cs = 0.0
        for i in O.interactions:
            if not i.isReal:
                continue
            f = i.phys.normalForce + i.phys.shearForce  # on id2; −f on id1
            cp = i.geom.contactPoint
            for bid, sgn in ((i.id1, -1.0), (i.id2, 1.0)):
                b = O.bodies[bid]
                if isinstance(b.shape, Sphere):
                    cs += sgn * f[1] * (cp[1] - b.state.pos[1])
        rows.append((k, pg, -unsat.bndCondValue[2], unsat.getSaturation(False), eps, cs / V_box,
                     utils.unbalancedForce()))
    if eps > eps_peak:
        eps_peak, step_peak = eps, k
t_drainage = time.time() - t0
it_drainage = O.iter - iter_consolidation
print("| YADE 2023.02a | %d | consolidation %.1f s (%d it.) | drainage %.1f s (%d it., DEM %.1f s = %.3f ms/it.) | total %.1f s |" %
      (O.numThreads, t_consolidation, iter_consolidation, t_drainage, it_drainage, t_dem, t_dem / it_drainage * 1e3, time.time() - t_start))
print("check: contacts at the reference state %d (fixture 2250), final s_w %.4f (fixture 0.1613), peak eps_yy %.4e at step %d (fixture 2.054e-6 at 43)" %
      (n_contacts_ref, unsat.getSaturation(False), eps_peak, step_peak))
if out_path:
    with open(out_path, 'w') as fh:
        fh.write('step,pg,pc,sw,eps_yy,cs_yy,unb\n')
        for r in rows:
            fh.write('%d,%.10g,%.10g,%.10g,%.10g,%.10g,%.6g\n' % r)
