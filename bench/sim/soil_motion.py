#!/usr/bin/env python3
"""Where the soil goes during a pass: from a pass's snapshots (a preset with snapshot_interval_s
> 0 writes RESULT.snapshots.h5 beside the result), per snapshot, the tool's front, and the
spheres in motion (faster than 0.1 m/s) ahead of the point's tip and in the stretch behind it
where the shank meets the surface, with how high above the bed's surface the latter are, how
fast they rise, and how many are carried forward faster than 0.3 m/s; and the mean drift of
the soil more than 0.3 m ahead. docs/subsoiler.md, "The draft that keeps rising", quotes it.

    bench/sim/soil_motion.py RESULT.snapshots.h5 SURFACE_HEIGHT_M [BEHIND_FROM_M BEHIND_TO_M]

SURFACE_HEIGHT_M is the bed's (`furrow sim --json`: bed.surface_height_m). The stretch behind
the tip is 0.2-0.45 m by default (at 220 mm the default subsoiler's shank crosses the surface
0.30-0.43 m behind its tip). Needs only h5dump and the standard library.
"""
import math
import re
import subprocess
import sys
import tempfile


def dataset(h5, path):
    with tempfile.NamedTemporaryFile("r") as t:
        subprocess.run(["h5dump", "-d", path, "-y", "-w", "0", "-o", t.name, h5], stdout=subprocess.DEVNULL, check=True)
        return [float(v) for v in re.split(r"[,\s]+", t.read()) if v]


def main(argv):
    if len(argv) not in (3, 5):
        sys.exit(__doc__)
    h5, surface = argv[1], float(argv[2])
    behind_from, behind_to = (float(argv[3]), float(argv[4])) if len(argv) == 5 else (0.2, 0.45)
    listing = subprocess.run(["h5ls", h5 + "/snapshots"], capture_output=True, text=True, check=True).stdout.split()
    snaps = sorted(x for x in listing if x.isdigit())
    if len(snaps) < 2:
        sys.exit("%s: fewer than two snapshots" % h5)

    def state(s):
        ids = [int(v) for v in dataset(h5, "/snapshots/%s/id" % s)]
        p = dataset(h5, "/snapshots/%s/position" % s)
        v = dataset(h5, "/snapshots/%s/velocity" % s)
        front = max(dataset(h5, "/snapshots/%s/mesh_0/vertices" % s)[0::3])
        return {i: (p[3 * k:3 * k + 3], v[3 * k:3 * k + 3]) for k, i in enumerate(ids)}, front

    first, _ = state(snaps[0])
    print("| tip x / m | moving ahead of the tip | moving %.2f-%.2f m behind it | their height above the surface / mm "
          "| their rise / (m/s) | carried forward > 0.3 m/s | drift 0.3 m ahead and more / mm |" % (behind_from, behind_to))
    print("|---|---|---|---|---|---|---|")
    for s in snaps[1:]:
        now, front = state(s)
        moving = [i for i, (p, v) in now.items() if v[0] ** 2 + v[1] ** 2 + v[2] ** 2 > 0.01]
        ahead = [i for i in moving if now[i][0][0] > front]
        shank = [i for i in moving if front - behind_to <= now[i][0][0] < front - behind_from]
        carried = sum(1 for i in shank if now[i][1][0] > 0.3)
        far = [i for i in now if first[i][0][0] > front + 0.3]
        drift = (sum(math.dist(now[i][0], first[i][0]) for i in far) / len(far)) if far else float("nan")
        mean = (lambda xs: sum(xs) / len(xs) if xs else float("nan"))
        print("| %.2f | %d | %d | %.0f | %.2f | %d | %.1f |" % (
            front, len(ahead), len(shank), 1e3 * mean([now[i][0][2] - surface for i in shank]),
            mean([now[i][1][2] for i in shank]), carried, 1e3 * drift))


if __name__ == "__main__":
    main(sys.argv)
