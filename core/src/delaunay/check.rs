//! [`Tetrahedralization::sanity_check`]: an independent verification of the output.

use super::Tetrahedralization;
use super::build::{FACE, NONE};
use super::predicates::{in_sphere, in_sphere_sos, orient, orient4};

pub(super) fn check(dt: &Tetrahedralization) -> Result<(), String> {
    let pts = &dt.points;
    let n = pts.len();
    let tets = &dt.tets;
    let nbrs = &dt.nbrs;
    if tets.len() != nbrs.len() {
        return Err(format!(
            "{} tetrahedra but {} neighbour rows",
            tets.len(),
            nbrs.len()
        ));
    }
    if dt.rep.len() != n {
        return Err("representative map has the wrong length".into());
    }
    let p = |i: u32| &pts[i as usize];

    // Duplicate map.
    let mut dups = 0;
    for (i, &r) in dt.rep.iter().enumerate() {
        if r as usize >= n || dt.rep[r as usize] != r {
            return Err(format!(
                "representative of {i} is {r}, not a representative"
            ));
        }
        if r as usize != i {
            dups += 1;
            if r as usize > i {
                return Err(format!("point {i} is represented by the later point {r}"));
            }
            if pts[i] != pts[r as usize] {
                return Err(format!("point {i} is not equal to its representative {r}"));
            }
        }
    }
    if dups != dt.duplicates {
        return Err(format!(
            "{dups} duplicates mapped, {} reported",
            dt.duplicates
        ));
    }

    // Vertices and orientation.
    let mut used = vec![false; n];
    for (t, v) in tets.iter().enumerate() {
        for k in 0..4 {
            let i = v[k];
            if i as usize >= n || dt.rep[i as usize] != i {
                return Err(format!("tet {t} {v:?}: vertex {i} is not a representative"));
            }
            if v[..k].contains(&i) {
                return Err(format!("tet {t} {v:?} repeats a vertex"));
            }
            used[i as usize] = true;
        }
        if orient(p(v[0]), p(v[1]), p(v[2]), p(v[3])) <= 0.0 {
            return Err(format!(
                "tet {t} {v:?} is not positively oriented (orient3d <= 0)"
            ));
        }
    }
    if let Some(i) = (0..n).find(|&i| dt.rep[i] as usize == i && !used[i]) {
        return Err(format!("distinct point {i} is not a vertex"));
    }

    // Adjacency, local Delaunay, hull faces.
    let mut hull: Vec<[u32; 3]> = Vec::new();
    for (t, v) in tets.iter().enumerate() {
        for f in 0..4 {
            let u = nbrs[t][f];
            let face = FACE[f].map(|k| v[k]);
            if u == NONE {
                hull.push([face[0], face[2], face[1]]);
                continue;
            }
            if u as usize >= tets.len() {
                return Err(format!("tet {t} has neighbour {u} out of range"));
            }
            let Some(g) = nbrs[u as usize].iter().position(|&x| x as usize == t) else {
                return Err(format!("tet {t} -> {u} across face {f}, but not back"));
            };
            let w = tets[u as usize];
            let mut a = face;
            let mut b = FACE[g].map(|k| w[k]);
            a.sort_unstable();
            b.sort_unstable();
            if a != b {
                return Err(format!(
                    "tets {t} {v:?} and {u} {w:?} are linked but share no face"
                ));
            }
            let opposite = w[g];
            let mut c = v.map(p);
            c[f] = p(opposite);
            if orient4(c) >= 0.0 {
                return Err(format!(
                    "tets {t} and {u} are on the same side of their face"
                ));
            }
            let c = v.map(p);
            if in_sphere(c[0], c[1], c[2], c[3], p(opposite)) > 0.0 {
                return Err(format!(
                    "vertex {opposite} is strictly inside the sphere of tet {t}"
                ));
            }
            if in_sphere_sos(pts, &dt.rank, *v, opposite) {
                return Err(format!(
                    "face {face:?} between tets {t} and {u} is not locally Delaunay \
                     under the symbolic perturbation"
                ));
            }
        }
    }
    check_hull(pts, &hull)?;

    // Euler characteristic of a triangulated ball: V - E + F - T = 1.
    let vertices = n - dt.duplicates;
    let edges = dt.edges().len();
    let faces = (4 * tets.len() + hull.len()) / 2;
    let chi = vertices as i64 - edges as i64 + faces as i64 - tets.len() as i64;
    if chi != 1 {
        return Err(format!(
            "Euler characteristic {chi} (V {vertices}, E {edges}, F {faces}, T {})",
            tets.len()
        ));
    }

    empty_spheres(dt)
}

/// The hull faces (oriented outward) must form a closed surface, every edge shared by two
/// faces traversing it in opposite directions, and be locally convex.
fn check_hull(pts: &[[f64; 3]], hull: &[[u32; 3]]) -> Result<(), String> {
    let mut dir: Vec<(u64, usize)> = Vec::with_capacity(hull.len() * 3);
    for (h, f) in hull.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            dir.push(((u64::from(a) << 32) | u64::from(b), h));
        }
    }
    dir.sort_unstable();
    if let Some(w) = dir.windows(2).find(|w| w[0].0 == w[1].0) {
        return Err(format!(
            "hull edge {:x} is used twice in one direction",
            w[0].0
        ));
    }
    let p = |i: u32| &pts[i as usize];
    for &(key, h) in &dir {
        let (a, b) = ((key >> 32) as u32, key as u32);
        let rev = (u64::from(b) << 32) | u64::from(a);
        let Ok(j) = dir.binary_search_by_key(&rev, |e| e.0) else {
            return Err(format!(
                "hull edge ({a}, {b}) has no twin: the hull is not closed"
            ));
        };
        let other = hull[dir[j].1];
        let far = *other
            .iter()
            .find(|&&x| x != a && x != b)
            .expect("a triangle");
        let f = hull[h];
        if orient(p(f[0]), p(f[1]), p(f[2]), p(far)) < 0.0 {
            return Err(format!("hull is not convex at edge ({a}, {b})"));
        }
    }
    Ok(())
}

/// No point strictly inside any tetrahedron's circumsphere (exact `insphere`). Candidate
/// points come from a uniform grid over the circumsphere's bounding box, enlarged by a
/// margin covering the floating-point circumcentre's error; badly conditioned tetrahedra
/// are checked against every point.
fn empty_spheres(dt: &Tetrahedralization) -> Result<(), String> {
    let pts = &dt.points;
    let verts: Vec<u32> = (0..pts.len() as u32)
        .filter(|&i| dt.rep[i as usize] == i)
        .collect();
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for &i in &verts {
        for k in 0..3 {
            lo[k] = lo[k].min(pts[i as usize][k]);
            hi[k] = hi[k].max(pts[i as usize][k]);
        }
    }
    let g = ((verts.len() as f64 / 2.0).cbrt().ceil() as usize).clamp(1, 128);
    let size: [f64; 3] =
        std::array::from_fn(|k| ((hi[k] - lo[k]) / g as f64).max(f64::MIN_POSITIVE));
    let cell_of = |x: f64, k: usize| -> usize {
        (((x - lo[k]) / size[k]).floor().max(0.0) as usize).min(g - 1)
    };
    let cell_index = |c: [usize; 3]| (c[0] * g + c[1]) * g + c[2];
    let mut start = vec![0usize; g * g * g + 1];
    for &i in &verts {
        let q = pts[i as usize];
        start[cell_index([cell_of(q[0], 0), cell_of(q[1], 1), cell_of(q[2], 2)]) + 1] += 1;
    }
    for c in 0..g * g * g {
        start[c + 1] += start[c];
    }
    let mut fill = start.clone();
    let mut items = vec![0u32; verts.len()];
    for &i in &verts {
        let q = pts[i as usize];
        let c = cell_index([cell_of(q[0], 0), cell_of(q[1], 1), cell_of(q[2], 2)]);
        items[fill[c]] = i;
        fill[c] += 1;
    }

    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    for (t, v) in dt.tets.iter().enumerate() {
        let c = v.map(|i| pts[i as usize]);
        let test = |i: u32| -> Result<(), String> {
            if v.contains(&i) {
                return Ok(());
            }
            let q = &pts[i as usize];
            if in_sphere(&c[0], &c[1], &c[2], &c[3], q) > 0.0 {
                return Err(format!(
                    "point {i} is strictly inside the circumsphere of tet {t} {v:?}"
                ));
            }
            Ok(())
        };
        let (u, w, x) = (sub(c[1], c[0]), sub(c[2], c[0]), sub(c[3], c[0]));
        let vw = cross(w, x);
        let det = dot(u, vw);
        let num: [f64; 3] = {
            let (a, b, d) = (vw, cross(x, u), cross(u, w));
            let (la, lb, ld) = (dot(u, u), dot(w, w), dot(x, x));
            std::array::from_fn(|k| la * a[k] + lb * b[k] + ld * d[k])
        };
        let off = num.map(|e| e / (2.0 * det));
        let r = dot(off, off).sqrt();
        let kappa = (dot(u, u) * dot(w, w) * dot(x, x)).sqrt() / det.abs();
        if !(r.is_finite() && kappa.is_finite() && kappa < 1e7) {
            for &i in &verts {
                test(i)?;
            }
            continue;
        }
        let scale = c[0].iter().fold(0.0f64, |m, e| m.max(e.abs()));
        let rr = r * (1.0 + 1e-9 * kappa) + (scale + r) * 1e-12;
        let centre: [f64; 3] = std::array::from_fn(|k| c[0][k] + off[k]);
        let range: [(usize, usize); 3] =
            std::array::from_fn(|k| (cell_of(centre[k] - rr, k), cell_of(centre[k] + rr, k)));
        for a in range[0].0..=range[0].1 {
            for b in range[1].0..=range[1].1 {
                for d in range[2].0..=range[2].1 {
                    let ci = cell_index([a, b, d]);
                    for &i in &items[start[ci]..start[ci + 1]] {
                        test(i)?;
                    }
                }
            }
        }
    }
    Ok(())
}
