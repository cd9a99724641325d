#!/usr/bin/env python3
"""Issue #5 diagnostic: match the output's irregular vertices to the field's singularities.

Usage: tools/match_singularities.py OUT.obj REPORT.json [--radius R] [--list]
  OUT.obj     quadremesh output, best written with --no-smoothing (vertices where extraction put
              them; smoothing moves them but never changes a valence)
  REPORT.json its --report (field.auto.singularities: positions and indices; edge_length.h)

Each singularity of index k/4 should be one interior vertex of valence 4 - k. Per singularity
the nearest irregular vertex of that valence within R h (default 3) is taken, nearest pairs
first (so two cones never claim one vertex); it is "on" the cone within 0.25 h, "off" it
beyond. What is left on both sides is printed: singularities with no vertex of their valence
near ("none"), and extra irregular vertices, each with its nearest singularity, the nearest
other extra vertex (a valence-3/5 pair closer than 1.5 h is a dislocation) and whether it is on
the border. Border vertices are compared with valence 3 as the regular one (a border corner of
90 degrees has valence 2, which the report counts apart). Output is deterministic (sorted).
"""
import json
import math
import sys


def read_obj(path):
    """Vertices and polygons (0-based indices) of an OBJ file."""
    points, faces = [], []
    with open(path) as f:
        for line in f:
            if line.startswith('v '):
                points.append(tuple(float(x) for x in line.split()[1:4]))
            elif line.startswith('f '):
                faces.append([int(t.split('/')[0]) - 1 for t in line.split()[1:]])
    return points, faces


def valences(points, faces):
    """Per vertex: (number of incident edges, on the border?). An edge in one face is a border edge."""
    edge_faces = {}
    for face in faces:
        for i, a in enumerate(face):
            b = face[(i + 1) % len(face)]
            key = (min(a, b), max(a, b))
            edge_faces[key] = edge_faces.get(key, 0) + 1
    degree = [0] * len(points)
    border = [False] * len(points)
    for (a, b), count in edge_faces.items():
        degree[a] += 1
        degree[b] += 1
        if count == 1:
            border[a] = border[b] = True
    return degree, border


def index_quarters(text):
    """'1/4' -> 1, '-1/4' -> -1, '-2/4' -> -2 (index in quarter turns)."""
    num, den = text.split('/')
    return int(round(4 * int(num) / int(den)))


def main(argv):
    radius = 3.0
    listing = '--list' in argv
    args = [a for a in argv[1:] if a != '--list']
    if '--radius' in args:
        i = args.index('--radius')
        radius = float(args[i + 1])
        del args[i:i + 2]
    if len(args) != 2:
        sys.exit(__doc__)
    points, faces = read_obj(args[0])
    report = json.load(open(args[1]))
    h = report['edge_length']['h']
    sings = [(index_quarters(s['index']), tuple(s['position']))
             for s in report['field']['auto']['singularities']]
    degree, border = valences(points, faces)
    used = [d > 0 for d in degree]
    irregular = [v for v in range(len(points))
                 if used[v] and degree[v] != (3 if border[v] else 4)]

    def dist(p, q):
        return math.dist(p, q) / h

    # Candidate (cone, vertex) pairs of the right valence, nearest first.
    pairs = sorted((dist(p, points[v]), s, v) for s, (k, p) in enumerate(sings)
                   for v in irregular if not border[v] and degree[v] == 4 - k
                   and dist(p, points[v]) <= radius)
    cone_of, vertex_of = {}, {}
    for d, s, v in pairs:
        if s not in vertex_of and v not in cone_of:
            vertex_of[s], cone_of[v] = (v, d), s
    on = sum(1 for v, d in vertex_of.values() if d <= 0.25)
    off = len(vertex_of) - on
    lonely = [s for s in range(len(sings)) if s not in vertex_of]
    extra = [v for v in irregular if v not in cone_of]

    f = report.get('extract', {})
    igm = report.get('param', {}).get('igm', {}) or {}
    print(f"{args[1]}: h {h:.6g}; singularities {len(sings)}, irregular {len(irregular)} "
          f"(border {sum(border[v] for v in irregular)}); on the cone {on}, off it (<= {radius:g} h) "
          f"{off}, singularities with none {len(lonely)}, extra irregular {len(extra)}")
    print(f"  extract: wrapped_cones {f.get('wrapped_cones')} refined_cones {f.get('refined_cones')} "
          f"multi_singularity_regions {f.get('multi_singularity_regions')} dislocation_regions "
          f"{f.get('dislocation_regions')} singularity_irregular {f.get('singularity_irregular')} "
          f"polygon_regions {f.get('polygon_regions')} faces_by_size {report.get('faces_by_size')}; "
          f"param flipped {igm.get('flipped_faces')} fallback {report.get('param', {}).get('fallback')}")
    for s in lonely:
        k, p = sings[s]
        near = sorted((dist(p, points[v]), v) for v in extra)[:3]
        other = min((dist(p, q), t) for t, (kk, q) in enumerate(sings) if t != s) if len(sings) > 1 else (math.inf, -1)
        print(f"  singularity {s} index {k}/4 (wants valence {4 - k}) at {p}: no vertex of that "
              f"valence; nearest singularity {other[1]} (index {sings[other[1]][0]}/4) at {other[0]:.2f} h; "
              "nearest extra: " + ', '.join(f"v{v} val {degree[v]}{'b' if border[v] else ''} {d:.2f} h" for d, v in near))
    if listing:
        for s, (v, d) in sorted(vertex_of.items()):
            print(f"  singularity {s} index {sings[s][0]}/4 -> v{v} valence {degree[v]} at {d:.2f} h")
    # Why each singularity has no vertex: a non-quad face of index of its sign within 2 h (two
    # -1/4 in a hexagon), an extra vertex of the wrong valence but the same sign within 1.5 h (two
    # -1/4 as one valence 6, a +2/4 as two valence 3), else lost (wrapped star, fold, cluster).
    centres = [(4 - len(face), tuple(sum(points[v][i] for v in face) / len(face) for i in range(3)))
               for face in faces if len(face) != 4]
    causes = {'in a non-quad': 0, 'wrong valence': 0, 'lost': 0}
    for s in lonely:
        k, p = sings[s]
        if any(kf * k > 0 and dist(p, c) <= 2 for kf, c in centres):
            causes['in a non-quad'] += 1
        elif any((4 - degree[v]) * k > 0 and not border[v] and dist(p, points[v]) <= 1.5 for v in extra):
            causes['wrong valence'] += 1
        else:
            causes['lost'] += 1
    pairs_3_5 = sum(1 for v in extra for w in extra if v < w and not border[v] and not border[w]
                    and degree[v] + degree[w] == 8 and dist(points[v], points[w]) < 1.5)
    print(f"  summary: singularities without a vertex: " + ', '.join(f"{n} {c}" for c, n in causes.items())
          + f"; extra irregular {len(extra)}, of them in valence-3/5 pairs < 1.5 h: {pairs_3_5} pairs")
    for face in faces:
        if len(face) == 4:
            continue
        centre = tuple(sum(points[v][i] for v in face) / len(face) for i in range(3))
        near = sorted((dist(p, centre), s) for s, (k, p) in enumerate(sings))[:3]
        print(f"  face of {len(face)} sides (index {4 - len(face)}/4 at its centre): nearest "
              + ', '.join(f"singularity {s} ({sings[s][0]}/4, {'taken' if s in vertex_of else 'free'}) {d:.2f} h" for d, s in near))
    for v in extra:
        ds, s = min(((dist(p, points[v]), s) for s, (k, p) in enumerate(sings)), default=(math.inf, -1))
        dv, w = min(((dist(points[v], points[w]), w) for w in extra if w != v), default=(math.inf, -1))
        kind = 'dislocation pair' if w >= 0 and dv < 1.5 and degree[v] + degree[w] == 8 and not border[v] else ''
        cone = f"singularity {s} ({sings[s][0]}/4, {'taken' if s in vertex_of else 'free'}) at {ds:.2f} h" if s >= 0 else 'no singularity'
        print(f"  extra v{v} valence {degree[v]}{' border' if border[v] else ''}: nearest {cone}; "
              f"nearest extra v{w} (valence {degree[w] if w >= 0 else '-'}) at {dv:.2f} h {kind}")


if __name__ == '__main__':
    main(sys.argv)
