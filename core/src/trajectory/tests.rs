use super::*;
use proptest::prelude::*;

fn opts(max_deviation: Real, dt: Real) -> TrajectoryOptions {
    TrajectoryOptions { max_deviation, dt }
}

/// Rest-to-rest time of a straight move of length `l` at scalar limits `v`, `a`.
fn straight_time(l: Real, v: Real, a: Real) -> Real {
    if l >= v * v / a {
        l / v + v / a
    } else {
        2.0 * (l / a).sqrt()
    }
}

fn dist_to_segment(p: &[Real], a: &[Real], b: &[Real]) -> Real {
    let ab: Real = a.iter().zip(b).map(|(x, y)| (y - x) * (y - x)).sum();
    let t = if ab > 0.0 {
        (p.iter()
            .zip(a)
            .zip(b)
            .map(|((p, a), b)| (p - a) * (b - a))
            .sum::<Real>()
            / ab)
            .clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.iter()
        .zip(a)
        .zip(b)
        .map(|((p, a), b)| {
            let q = a + t * (b - a);
            (p - q) * (p - q)
        })
        .sum::<Real>()
        .sqrt()
}

fn dist_to_polyline(p: &[Real], w: &[Vec<Real>]) -> Real {
    if w.len() == 1 {
        return path::dist(p, &w[0]);
    }
    w.windows(2)
        .map(|s| dist_to_segment(p, &s[0], &s[1]))
        .fold(Real::INFINITY, Real::min)
}

/// Every check the module documents, on the samples at `dt`.
#[allow(clippy::needless_range_loop)]
fn check_samples_valid(
    w: &[Vec<Real>],
    vmax: &[Real],
    amax: &[Real],
    max_dev: Real,
    t: &Trajectory,
) -> Result<(), String> {
    let s = t.samples();
    let n = vmax.len();
    let first = s.first().ok_or("no samples")?;
    let last = s.last().ok_or("no samples")?;
    if first.time != 0.0 || first.velocities.iter().any(|&v| v != 0.0) {
        return Err(format!("first sample not at rest at 0: {first:?}"));
    }
    if path::dist(&first.positions, &w[0]) > 1e-9 {
        return Err("first sample not at the first waypoint".into());
    }
    if last.time != t.duration() || last.velocities.iter().any(|&v| v != 0.0) {
        return Err(format!("last sample not at rest at the end: {last:?}"));
    }
    if path::dist(&last.positions, &w[w.len() - 1]) > 1e-9 {
        return Err("last sample not at the last waypoint".into());
    }
    for (i, p) in s.iter().enumerate() {
        for j in 0..n {
            if p.velocities[j].abs() > vmax[j] * (1.0 + 1e-6) {
                return Err(format!(
                    "sample {i} t={} joint {j}: |v| = {} > {}",
                    p.time, p.velocities[j], vmax[j]
                ));
            }
            if p.accelerations[j].abs() > amax[j] * (1.0 + 1e-6) {
                return Err(format!(
                    "sample {i} t={} joint {j}: |a| = {} > {}",
                    p.time, p.accelerations[j], amax[j]
                ));
            }
        }
        let d = dist_to_polyline(&p.positions, w);
        if d > max_dev + 1e-9 {
            return Err(format!("sample {i}: {d} from the polyline"));
        }
        if i > 0 {
            let q = &s[i - 1];
            let h = p.time - q.time;
            for j in 0..n {
                if (p.positions[j] - q.positions[j]).abs() > vmax[j] * h * (1.0 + 1e-6) + 1e-12 {
                    return Err(format!("samples {} and {i}: joint {j} jumps", i - 1));
                }
            }
        }
    }
    Ok(())
}

#[test]
fn trajectory_straight_segment_long_matches_closed_form() {
    // L >= v^2 / a: trapezoid. One joint, then 3 joints with the second limiting.
    let t = Trajectory::new(&[[0.0], [5.0]], &[2.0], &[1.0], &opts(0.01, 0.01)).unwrap();
    assert!((t.duration() - straight_time(5.0, 2.0, 1.0)).abs() < 1e-9);
    let wp = [vec![0.0, 0.0, 0.0], vec![1.0, 2.0, -0.5]];
    let vmax = [1.0, 0.5, 1.0];
    let amax = [2.0, 0.4, 3.0];
    let t = Trajectory::new(&wp, &vmax, &amax, &opts(0.01, 0.01)).unwrap();
    let l = path::dist(&wp[0], &wp[1]);
    // Scalar limits along the line: the tightest joint, scaled by its share of the length.
    let v = (0..3)
        .map(|j| vmax[j] * l / (wp[1][j] - wp[0][j]).abs())
        .fold(Real::INFINITY, Real::min);
    let a = (0..3)
        .map(|j| amax[j] * l / (wp[1][j] - wp[0][j]).abs())
        .fold(Real::INFINITY, Real::min);
    assert!(l >= v * v / a);
    assert!(
        (t.duration() - straight_time(l, v, a)).abs() < 1e-9,
        "{}",
        t.duration()
    );
    assert_eq!(t.time_scale(), 1.0);
    check_samples_valid(&wp, &vmax, &amax, 0.0, &t).unwrap();
}

#[test]
fn trajectory_straight_segment_short_matches_closed_form() {
    // L < v^2 / a: triangle, 2 sqrt(L / a).
    let t = Trajectory::new(
        &[[1.0, 1.0], [1.3, 1.0]],
        &[2.0, 2.0],
        &[1.0, 5.0],
        &opts(0.0, 0.01),
    )
    .unwrap();
    assert!(
        (t.duration() - 2.0 * (0.3f64).sqrt()).abs() < 1e-9,
        "{}",
        t.duration()
    );
    // Halfway in time is halfway along, at the peak speed sqrt(L a).
    let mid = t.point(t.duration() / 2.0);
    assert!((mid.positions[0] - 1.15).abs() < 1e-9);
    assert!((mid.velocities[0] - (0.3f64).sqrt()).abs() < 1e-9);
}

#[test]
fn trajectory_moveit_single_segment_reference() {
    // MoveIt's TOTG test 1 (reference value 40.080256821829849 with a 10 s time step):
    // one segment of length ~1, acceleration-limited throughout.
    let wp = [
        [1424.0, 984.999694824219, 2126.0, 0.0],
        [1423.0, 985.000244140625, 2126.0, 0.0],
    ];
    let t = Trajectory::new(
        &wp,
        &[1.3, 0.67, 0.67, 0.5],
        &[0.00249; 4],
        &opts(100.0, 0.1),
    )
    .unwrap();
    // Exactly 2 sqrt(L / a_L) with a_L = 0.00249 L / |dq_0| = 0.00249: our straight
    // pieces are integrated exactly; the reference's coarse step is 4e-7 slower.
    assert!(
        (t.duration() - 2.0 / (0.00249f64).sqrt()).abs() < 1e-9,
        "{}",
        t.duration()
    );
    assert!((t.duration() - 40.080_256_821_829_85).abs() / 40.08 < 1e-6);
}

#[test]
fn trajectory_moveit_blended_reference() {
    // MoveIt's TOTG test 2 (reference 1922.1418427445944 with a 10 s time step): four
    // segments, three large blends. Our 1 ms step (and exact straight pieces) is 0.13%
    // faster than the reference's 10 s step.
    let wp = [
        [1427.0, 368.0, 690.0, 90.0],
        [1427.0, 368.0, 790.0, 90.0],
        [952.499938964844, 433.0, 1051.0, 90.0],
        [452.5, 533.0, 1051.0, 90.0],
        [452.5, 533.0, 951.0, 90.0],
    ];
    let t = Trajectory::new(&wp, &[1.3, 0.67, 0.67, 0.5], &[0.002; 4], &opts(100.0, 0.1)).unwrap();
    let rel = (t.duration() - 1922.1418427445944).abs() / 1922.1418427445944;
    assert!(
        rel < 3e-3 && t.duration() < 1922.1418427445944,
        "{} ({rel})",
        t.duration()
    );
    assert!(t.time_scale() < 1.001, "{}", t.time_scale());
}

#[test]
fn trajectory_kunz_stilman_example() {
    // The example of the reference implementation (Example.cpp): 7 waypoints in 3 dof,
    // all limits 1, max deviation 0.1.
    let wp = [
        vec![0.0, 0.0, 0.0],
        vec![0.0, 0.2, 1.0],
        vec![0.0, 3.0, 0.5],
        vec![1.1, 2.0, 0.0],
        vec![1.0, 0.0, 0.0],
        vec![0.0, 1.0, 0.0],
        vec![0.0, 0.0, 1.0],
    ];
    let t = Trajectory::new(&wp, &[1.0; 3], &[1.0; 3], &opts(0.1, 0.01)).unwrap();
    check_samples_valid(&wp, &[1.0; 3], &[1.0; 3], 0.1, &t).unwrap();
    // Faster than stopping at every corner, slower than every segment at full speed.
    let stop = Trajectory::new(&wp, &[1.0; 3], &[1.0; 3], &opts(0.0, 0.01)).unwrap();
    let cruise: Real = wp
        .windows(2)
        .map(|s| {
            (0..3)
                .map(|j| (s[1][j] - s[0][j]).abs())
                .fold(0.0, Real::max)
        })
        .sum();
    assert!(t.duration() < stop.duration());
    assert!(t.duration() > cruise);
    assert!(t.time_scale() < 1.005, "{}", t.time_scale());
    assert_eq!(t.fallbacks(), 0);
}

#[test]
fn trajectory_collinear_segments_match_one_segment() {
    let one = Trajectory::new(
        &[[0.0, 0.0], [2.0, 1.0]],
        &[1.0, 1.0],
        &[1.0, 1.0],
        &opts(0.01, 0.01),
    )
    .unwrap();
    let two = Trajectory::new(
        &[[0.0, 0.0], [0.6, 0.3], [2.0, 1.0]],
        &[1.0, 1.0],
        &[1.0, 1.0],
        &opts(0.01, 0.01),
    )
    .unwrap();
    assert!((one.duration() - two.duration()).abs() < 1e-12);
    assert_eq!(two.path_segments().len(), 1);
    // Duplicates are merged too.
    let dup = Trajectory::new(
        &[[0.0, 0.0], [0.0, 0.0], [2.0, 1.0], [2.0, 1.0]],
        &[1.0, 1.0],
        &[1.0, 1.0],
        &opts(0.01, 0.01),
    )
    .unwrap();
    assert!((one.duration() - dup.duration()).abs() < 1e-12);
}

#[test]
fn trajectory_blend_converges_to_stop_from_below() {
    let wp = [vec![0.0, 0.0], vec![1.0, 0.0], vec![1.0, 1.0]];
    let (v, a) = ([1.0, 1.0], [1.0, 1.0]);
    let stop = Trajectory::new(&wp, &v, &a, &opts(0.0, 0.01)).unwrap();
    // Stopping at the corner: two unit moves, each 1 s + 1 s.
    assert!((stop.duration() - 2.0 * straight_time(1.0, 1.0, 1.0)).abs() < 1e-9);
    let mut prev = 0.0;
    for dev in [0.1, 0.03, 0.01, 3e-3, 1e-3] {
        let t = Trajectory::new(&wp, &v, &a, &opts(dev, 0.01)).unwrap();
        check_samples_valid(&wp, &v, &a, dev, &t).unwrap();
        assert!(t.duration() < stop.duration(), "{dev}: {}", t.duration());
        assert!(t.duration() > prev, "{dev}: not increasing");
        prev = t.duration();
    }
    assert!(stop.duration() - prev < 0.05, "{prev}");
    // Below MIN_BLEND_LENGTH of arc the corner stops.
    let tiny = Trajectory::new(&wp, &v, &a, &opts(1e-5, 0.01)).unwrap();
    assert_eq!(tiny.duration(), stop.duration());
}

#[test]
fn trajectory_samples_start_and_end_at_rest() {
    let wp = [
        vec![0.0, 0.5, -0.2],
        vec![1.0, -0.5, 0.3],
        vec![0.2, 0.1, 0.9],
    ];
    let t = Trajectory::new(&wp, &[1.0, 2.0, 1.5], &[3.0, 1.0, 2.0], &opts(0.05, 0.01)).unwrap();
    let s = t.samples();
    assert_eq!(s[0].positions, wp[0]);
    assert_eq!(s.last().unwrap().positions, wp[2]);
    assert_eq!(s.last().unwrap().time, t.duration());
    assert!(s.windows(2).all(|p| p[1].time > p[0].time));
    assert!(s.windows(2).all(|p| p[1].time - p[0].time <= 0.01 + 1e-12));
    assert_eq!(t.position(-1.0), wp[0]);
    assert_eq!(t.position(1e9), wp[2]);
    assert_eq!(t.velocity(Real::NAN), vec![0.0; 3]);
    // The path is one line, one arc, one line.
    let segs = t.path_segments();
    assert_eq!(segs.len(), 3);
    assert!(matches!(segs[1], PathSegment::Arc(_)));
    assert_eq!(t.arc_chord_deviations(1).len(), 1);
}

#[test]
fn trajectory_single_waypoint_is_at_rest() {
    let t = Trajectory::new(&[[0.3, 0.4]], &[1.0, 1.0], &[1.0, 1.0], &opts(0.01, 0.01)).unwrap();
    assert_eq!(t.duration(), 0.0);
    let s = t.samples();
    assert_eq!(s.len(), 1);
    assert_eq!(s[0].positions, vec![0.3, 0.4]);
    assert!(t.path_segments().is_empty());
}

#[test]
fn trajectory_reversal_stops() {
    // Going back along the same line cannot be blended: the trajectory stops and returns.
    let wp = [vec![0.0], vec![1.0], vec![0.5]];
    let t = Trajectory::new(&wp, &[1.0], &[1.0], &opts(0.1, 0.01)).unwrap();
    let expect = straight_time(1.0, 1.0, 1.0) + straight_time(0.5, 1.0, 1.0);
    assert!((t.duration() - expect).abs() < 1e-9);
    check_samples_valid(&wp, &[1.0], &[1.0], 0.1, &t).unwrap();
}

#[test]
fn trajectory_arc_geometry_is_consistent() {
    let wp = [
        vec![0.0, 0.0, 0.0],
        vec![1.0, 0.2, 0.0],
        vec![1.0, 1.0, 0.7],
    ];
    let t = Trajectory::new(&wp, &[1.0; 3], &[1.0; 3], &opts(0.05, 0.01)).unwrap();
    let segs = t.path_segments();
    let PathSegment::Arc(arc) = &segs[1] else {
        panic!("no arc")
    };
    let PathSegment::Line(l0) = &segs[0] else {
        panic!()
    };
    let PathSegment::Line(l1) = &segs[2] else {
        panic!()
    };
    assert!(path::dist(&l0.end, &arc.point(0.0)) < 1e-12);
    assert!(path::dist(&l1.start, &arc.point(arc.angle)) < 1e-12);
    // The arc's largest distance from the corner is max_deviation (the deviation bound is
    // what limits this blend).
    let mid = arc.point(arc.angle / 2.0);
    assert!((path::dist(&mid, &wp[1]) - 0.05).abs() < 1e-9);
    // The chord bound is attained at the middle of each piece and holds everywhere.
    for n in [1, 2, 5, 17] {
        let pts = arc.chord_points(n);
        assert_eq!(pts.len(), n + 1);
        let dev = arc.chord_deviation(n);
        let mut worst: Real = 0.0;
        for k in 0..=200 {
            let p = arc.point(arc.angle * k as Real / 200.0);
            let d = pts
                .windows(2)
                .map(|s| dist_to_segment(&p, &s[0], &s[1]))
                .fold(Real::INFINITY, Real::min);
            assert!(d <= dev + 1e-12);
            worst = worst.max(d);
        }
        let m = arc.point(arc.angle / (2 * n) as Real);
        assert!((dist_to_segment(&m, &pts[0], &pts[1]) - dev).abs() < 1e-12);
        assert!(worst <= dev + 1e-12);
        assert!(arc.chord_deviation(arc.pieces_for(dev * 1.0000001)) <= dev * 1.0000001);
    }
    assert!(arc.pieces_for(1e-6) > 1);
    assert_eq!(arc.pieces_for(0.0), 1_000_000);
}

#[test]
fn trajectory_rejects_bad_input_with_wire_fields() {
    let wp = [vec![0.0, 0.0], vec![1.0, 1.0]];
    let v = [1.0, 1.0];
    let o = opts(0.01, 0.01);
    let field = |e: TrajectoryError| e.field().unwrap_or_default();
    let empty: [Vec<Real>; 0] = [];
    assert_eq!(
        Trajectory::new(&empty, &v, &v, &o).unwrap_err(),
        TrajectoryError::NoWaypoints
    );
    assert!(matches!(
        Trajectory::new(&[Vec::<Real>::new()], &v, &v, &o).unwrap_err(),
        TrajectoryError::Dof { count: 0, .. }
    ));
    assert!(matches!(
        Trajectory::new(&[vec![0.0; 13]], &v, &v, &o).unwrap_err(),
        TrajectoryError::Dof { count: 13, .. }
    ));
    let e = Trajectory::new(&[vec![0.0, 0.0], vec![1.0]], &v, &v, &o).unwrap_err();
    assert_eq!(field(e), "waypoints[1]");
    let e = Trajectory::new(&[vec![0.0, 0.0], vec![1.0, Real::NAN]], &v, &v, &o).unwrap_err();
    assert_eq!(field(e), "waypoints[1][1]");
    let e = Trajectory::new(&[vec![0.0, 1e300], vec![1.0, 0.0]], &v, &v, &o).unwrap_err();
    assert_eq!(field(e), "waypoints[0][1]");
    let e = Trajectory::new(&wp, &[1.0], &v, &o).unwrap_err();
    assert!(matches!(
        e,
        TrajectoryError::WrongLength {
            field: "velocity",
            expected: 2,
            got: 1
        }
    ));
    let e = Trajectory::new(&wp, &v, &[1.0, 1.0, 1.0], &o).unwrap_err();
    assert_eq!(field(e), "acceleration");
    let e = Trajectory::new(&wp, &[1.0, Real::INFINITY], &v, &o).unwrap_err();
    assert_eq!(field(e), "velocity[1]");
    let e = Trajectory::new(&wp, &[-1.0, 1.0], &v, &o).unwrap_err();
    assert_eq!(field(e.clone()), "velocity[0]");
    assert!(matches!(e, TrajectoryError::NotPositive { .. }));
    let e = Trajectory::new(&wp, &v, &[1.0, 0.0], &o).unwrap_err();
    assert_eq!(field(e), "acceleration[1]");
    let e = Trajectory::new(&wp, &v, &[1.0, Real::NAN], &o).unwrap_err();
    assert_eq!(field(e), "acceleration[1]");
    for dt in [Real::NAN, 0.0, 5e-5, 1.5] {
        let e = Trajectory::new(&wp, &v, &v, &opts(0.01, dt)).unwrap_err();
        assert_eq!(field(e), "dt");
    }
    for dev in [Real::NAN, Real::INFINITY, -0.1] {
        let e = Trajectory::new(&wp, &v, &v, &opts(dev, 0.01)).unwrap_err();
        assert_eq!(field(e), "max_deviation");
    }
    // Too many samples: refused from the duration's lower bound, before integrating.
    let e = Trajectory::new(
        &[vec![0.0, 0.0], vec![100.0, 0.0]],
        &[1e-3, 1.0],
        &v,
        &opts(0.01, 1e-4),
    )
    .unwrap_err();
    assert!(matches!(e, TrajectoryError::TooManySamples { .. }), "{e}");
    // ... and from the duration after (acceleration-limited, so the bound is loose).
    let e = Trajectory::new(
        &[vec![0.0, 0.0], vec![1.0, 0.0]],
        &v,
        &[1e-6, 1.0],
        &opts(0.01, 1e-4),
    )
    .unwrap_err();
    assert!(matches!(e, TrajectoryError::TooManySamples { .. }), "{e}");
    let t = Trajectory::new(&wp, &v, &v, &o).unwrap();
    assert_eq!(field(t.sample(Real::NAN).unwrap_err()), "dt");
    assert!(t.sample(0.5).is_ok());
    // Messages print the field and value.
    let e = Trajectory::new(&wp, &v, &v, &opts(0.01, 2.0)).unwrap_err();
    assert_eq!(
        e.to_string(),
        "dt = 2 is outside the accepted range [0.0001, 1]"
    );
}

#[test]
fn trajectory_long_slow_path_fails_as_error_not_hang() {
    // Many tiny-radius-free corners with small limits: either parameterised within the
    // budget, or an Integration error; never a panic.
    let wp: Vec<Vec<Real>> = (0..200)
        .map(|i| vec![(i as Real * 0.7).sin() * 3.0, (i as Real * 1.3).cos() * 3.0])
        .collect();
    match Trajectory::new(&wp, &[0.01, 0.01], &[0.001, 0.001], &opts(1.0, 1.0)) {
        Ok(t) => assert!(t.duration() > 0.0),
        Err(e) => assert!(
            matches!(
                e,
                TrajectoryError::Integration { .. } | TrajectoryError::TooManySamples { .. }
            ),
            "{e}"
        ),
    }
}

fn case() -> impl Strategy<Value = (Vec<Vec<Real>>, Vec<Real>, Vec<Real>, Real)> {
    (2usize..=7, 2usize..=20).prop_flat_map(|(dof, m)| {
        (
            proptest::collection::vec(proptest::collection::vec(-3.0..3.0f64, dof), m),
            proptest::collection::vec(0.2..3.0f64, dof),
            proptest::collection::vec(0.5..10.0f64, dof),
            prop_oneof![Just(0.0), 1e-4..0.3f64],
        )
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn trajectory_limits_hold_on_random_paths((w, v, a, dev) in case()) {
        let t = Trajectory::new(&w, &v, &a, &opts(dev, 0.01)).map_err(|e| TestCaseError::fail(e.to_string()))?;
        check_samples_valid(&w, &v, &a, dev, &t).map_err(TestCaseError::fail)?;
        // The certificate's slowing: over 256 such cases the median was 1 + 2e-14, the 90th
        // percentile 1.005 and the largest 1.047 (next to switching points on tight
        // blends: the reference's first-order step error there).
        prop_assert!(t.time_scale() < 1.1, "time scale {}", t.time_scale());
    }
}
