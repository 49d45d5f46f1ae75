//! Unit tests that need the module's internals; the broad suite is `core/tests/core/delaunay.rs`.

use super::*;

#[test]
fn too_many_points_is_a_typed_error() {
    assert!(check_len(MAX_POINTS).is_ok());
    assert_eq!(
        check_len(MAX_POINTS + 1),
        Err(DelaunayError::TooManyPoints {
            len: MAX_POINTS + 1,
            max: MAX_POINTS
        })
    );
}

#[test]
fn single_tetrahedron_has_four_hull_faces() {
    let pts = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    let dt = Tetrahedralization::new(&pts).unwrap();
    assert_eq!(dt.tetrahedra().len(), 1);
    assert_eq!(dt.neighbors(), &[[NONE; 4]]);
    assert_eq!(dt.hull_faces().len(), 4);
    dt.sanity_check().unwrap();
    assert!((dt.volume() - 1.0 / 6.0).abs() < 1e-15);
}

#[test]
fn sanity_check_catches_a_corrupted_structure() {
    let cube: Vec<[f64; 3]> = (0..8)
        .map(|i| [(i & 1) as f64, ((i >> 1) & 1) as f64, (i >> 2) as f64])
        .collect();
    let good = Tetrahedralization::new(&cube).unwrap();
    good.sanity_check().unwrap();

    let mut flipped = good.clone();
    flipped.tets[0].swap(0, 1);
    assert!(
        flipped
            .sanity_check()
            .unwrap_err()
            .contains("positively oriented")
    );

    let mut cut = good.clone();
    let t = cut
        .nbrs
        .iter()
        .position(|n| n.iter().any(|&u| u != NONE))
        .unwrap();
    let f = cut.nbrs[t].iter().position(|&u| u != NONE).unwrap();
    cut.nbrs[t][f] = NONE;
    assert!(cut.sanity_check().is_err());

    let mut dropped = good.clone();
    dropped.tets.pop();
    dropped.nbrs.pop();
    assert!(dropped.sanity_check().is_err());
}
