# Explicit DEM iterations per second in YADE 2023.02a on the states of benches/dem.rs
# (issue 13 Deliver 5, same-run side-by-side; BENCHMARKS.md "Explicit DEM, same-run
# side-by-side with YADE 2023.02a").
#
# States: written by `cargo bench --no-default-features --bench dem -- write-states DIR`
# (bench_<N>_packing.txt: header box = the six wall planes, `x y z r` per sphere in body order;
# bench_<N>_contacts.csv: YADE CSV columns, forces on id2; empty for the tiled states).
#
# Scene = the thesis script's (examples/FluidCouplingPFV/drainage-2PFV-Yuan_and_Chareyre_2017.py,
# research note dem.md §13.1) with benches/dem.rs's settings: spheres FrictMat(E = 15e7,
# poisson (= ks/kn) 0.4, friction 30°, density 2600), walls aabbWalls(thickness=0,
# frictionless FrictMat); ForceResetter, InsertionSortCollider[Bo1_Sphere_Aabb, Bo1_Box_Aabb],
# InteractionLoop[Ig2_Sphere_Sphere_ScGeom, Ig2_Box_Sphere_ScGeom][Ip2_FrictMat_FrictMat_FrictPhys]
# [Law2_ScGeom_FrictPhys_CundallStrack], GlobalStiffnessTimeStepper(interval 100, safety 0.8),
# TriaxialStressController (internalCompaction off, stressMask 2: only the top wall y_max servoed
# to -1e5 Pa, max_vel 10; every other wall deactivated = at rest, like the bench's fixed walls),
# NewtonIntegrator(damping 0.4) — ExplicitParams::default() with max_vel 10 (dem.md §§5-8).
# The 1k state's contacts are created by hand with YADE's kn, ks and shear forces (as
# io::read_yade does); the tiled states start without contacts (created from the overlaps on
# the first step, as in the bench).
#
# Protocol per state, as in benches/dem.rs: `relax` untimed iterations (0 for 1k, 2000 for the
# tiled states; YADE gets at least 1 so the collider's initial sort is not timed, the bench
# builds its Verlet list in Explicit::new), then `iters` timed iterations, O.run(iters, True).
#
#   yade -j1 -n -x benches/yade/explicit_iterations.py DIR N [RELAX] [ITERS]
# prints one table row: | N | contacts before / after | threads | dt | ms/iter | CPU ms/iter (all threads) | ns per sphere·iter | ...
import math
import sys
import time

from yade import utils
from yade.wrapper import *  # noqa: F401,F403 (O, engines and materials; also preloaded by yade)
from yade.minieigenHP import Vector3

args = sys.argv[1:]
if len(args) < 2:
    raise SystemExit("usage: yade -jT -n -x explicit_iterations.py DIR N [RELAX] [ITERS]")
state_dir, n = args[0], int(args[1])
relax = int(args[2]) if len(args) > 2 else (0 if n == 1000 else 2000)
iters = int(args[3]) if len(args) > 3 else 1000

# --- state ---------------------------------------------------------------------------------
with open("%s/bench_%d_packing.txt" % (state_dir, n)) as f:
    header = f.readline()
    box = dict(kv.split("=") for kv in header[1:].split())
    spheres = [tuple(float(v) for v in l.split()) for l in f if l.strip()]
if len(spheres) != n:
    raise SystemExit("expected %d spheres, found %d" % (n, len(spheres)))
mn = Vector3(float(box["xmin"]), float(box["ymin"]), float(box["zmin"]))
mx = Vector3(float(box["xmax"]), float(box["ymax"]), float(box["zmax"]))

O.materials.append(FrictMat(young=15e7, poisson=.4, frictionAngle=math.radians(30), density=2600, label='spheres'))
O.materials.append(FrictMat(young=15e7, poisson=.4, frictionAngle=0, density=0, label='frictionless'))
O.bodies.append(utils.aabbWalls((mn, mx), thickness=0, material='frictionless'))
O.bodies.append([utils.sphere(Vector3(x, y, z), r, material='spheres') for x, y, z, r in spheres])

triax = TriaxialStressController(
        internalCompaction=False, stressMask=2, goal1=0, goal2=-1e5, goal3=0, max_vel=10, thickness=0, label='triax'
)
triax.wall_bottom_activated = False
triax.wall_left_activated = triax.wall_right_activated = False
triax.wall_back_activated = triax.wall_front_activated = False
O.engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Box_Aabb()]),
        InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Box_Sphere_ScGeom()], [Ip2_FrictMat_FrictMat_FrictPhys()],
                        [Law2_ScGeom_FrictPhys_CundallStrack()]),
        GlobalStiffnessTimeStepper(active=1, timeStepUpdateInterval=100, timestepSafetyCoefficient=0.8),
        triax,
        NewtonIntegrator(damping=0.4),
]
O.dt = 0.8 * utils.PWaveTimeStep()  # GlobalStiffnessTimeStepper's defaultDt (dem.md §6)

# Contacts of the 1k state: YADE's own kn, ks and shear forces (forces in the CSV act on id2).
n_loaded = 0
with open("%s/bench_%d_contacts.csv" % (state_dir, n)) as f:
    f.readline()
    for l in f:
        v = l.strip().split(",")
        if len(v) != 14:
            continue
        id1, id2 = int(v[0]), int(v[1])
        fn = Vector3(*[float(x) for x in v[2:5]])
        fs = Vector3(*[float(x) for x in v[5:8]])
        i = utils.createInteraction(id1, id2)
        sgn = 1.0 if i.id2 == id2 else -1.0
        i.phys.kn, i.phys.ks = float(v[12]), float(v[13])
        i.phys.normalForce = fn * sgn
        i.phys.shearForce = fs * sgn
        n_loaded += 1

warm = max(relax, 1)
O.run(warm, True)
before = O.interactions.countReal()
t0, c0 = time.time(), time.process_time()  # wall; CPU of all threads
O.run(iters, True)
el, cpu = time.time() - t0, time.process_time() - c0
after = O.interactions.countReal()
per = el / iters
print(
        "| %d | %d / %d | %d | %.4e | %.3f | %.3f | %.0f | warm-up %d, loaded contacts %d, unb %.3e, top stress %.1f Pa |" %
        (n, before, after, O.numThreads, O.dt, per * 1e3, cpu / iters * 1e3, per * 1e9 / n, warm, n_loaded, utils.unbalancedForce(), triax.stress(3)[1])
)
sys.stdout.flush()
