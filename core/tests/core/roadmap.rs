//! Roadmap builds: connectivity on the paper scene and on a 6-DOF arm, determinism,
//! engine agreement and the storage round trip.

use armplan_core::all_pairs::Engine;
use armplan_core::roadmap::{self, RoadmapParams, storage};
use armplan_core::robot::{Convention, Joint, Robot};
use armplan_core::scene::{Obstacle, Scene};
use armplan_core::termination::Termination;
use std::f64::consts::PI;

pub fn paper(seed: u64, samples: usize) -> Scene {
    Scene::paper(RoadmapParams {
        seed,
        samples,
        ..Default::default()
    })
}

pub(crate) fn build(scene: &Scene) -> roadmap::Roadmap {
    let checker = scene.checker().unwrap();
    roadmap::build(
        &checker,
        scene.obstacles(),
        scene.params(),
        &Termination::never(),
    )
    .unwrap()
}

pub(crate) fn bytes(scene: &Scene, r: &roadmap::Roadmap) -> Vec<u8> {
    let mut out = Vec::new();
    storage::write(r, &scene.hash().0, &mut out).unwrap();
    out
}

#[test]
fn paper_scene_is_one_component_for_seeds_1_2_3() {
    for seed in 1..=3 {
        let scene = paper(seed, 2000);
        let r = build(&scene);
        let s = r.stats();
        eprintln!("seed {seed}: {s:?}");
        assert_eq!(s.points, 2000);
        assert!(s.nodes >= 3000, "{} nodes", s.nodes);
        assert!(
            s.largest_component * 100 >= s.nodes * 99,
            "largest component {} of {} nodes",
            s.largest_component,
            s.nodes
        );
    }
}

fn ur5_like() -> Robot {
    let joints = armplan_testkit::fixtures::UR5_DH
        .iter()
        .map(|&(alpha, a, d)| Joint::new(alpha, a, d, -PI, PI))
        .collect();
    Robot::new(Convention::Standard, joints, &[0.04]).unwrap()
}

#[test]
fn six_dof_standard_arm_has_one_dominant_component() {
    let obstacles = vec![
        Obstacle::HalfSpace {
            normal: [0.0, 0.0, 1.0],
            offset: -0.08,
        },
        Obstacle::Box {
            center: [0.5, 0.2, 0.3],
            size: [0.2, 0.2, 0.2],
            rotation: [1.0, 0.0, 0.0, 0.0],
        },
    ];
    let scene = Scene::new(
        ur5_like(),
        obstacles,
        RoadmapParams {
            samples: 1500,
            ..Default::default()
        },
    )
    .unwrap();
    let r = build(&scene);
    let s = r.stats();
    eprintln!("ur5-like: {s:?}");
    assert!(
        s.largest_component * 100 >= s.nodes * 95,
        "largest component {} of {} nodes",
        s.largest_component,
        s.nodes
    );
}

#[test]
fn builds_are_byte_identical_with_one_or_two_threads() {
    let scene = paper(4, 600);
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| bytes(&scene, &build(&scene)))
    };
    let (a, b) = (run(1), run(2));
    // The stats block holds wall times, which differ run to run, and so do the checksums
    // over them: compare everything else.
    let timings = 96 + 12 * 8..96 + 18 * 8;
    let scene_time = 96 + 22 * 8..96 + 23 * 8;
    let checksums = 80..96;
    assert_eq!(a.len(), b.len());
    let differ: Vec<usize> = (0..a.len())
        .filter(|&i| {
            a[i] != b[i]
                && !timings.contains(&i)
                && !scene_time.contains(&i)
                && !checksums.contains(&i)
        })
        .collect();
    assert!(
        differ.is_empty(),
        "bytes differ at {:?}",
        &differ[..differ.len().min(10)]
    );
}

#[test]
fn engines_agree_on_the_roadmap_tables() {
    let fw = paper(5, 500);
    let fw = Scene::new(
        fw.robot().clone(),
        fw.obstacles().to_vec(),
        RoadmapParams {
            engine: Engine::FloydWarshall,
            ..*fw.params()
        },
    )
    .unwrap();
    let dj = Scene::new(
        fw.robot().clone(),
        fw.obstacles().to_vec(),
        RoadmapParams {
            engine: Engine::Dijkstra,
            ..*fw.params()
        },
    )
    .unwrap();
    let (a, b) = (build(&fw), build(&dj));
    let (ta, tb) = (a.tables().unwrap(), b.tables().unwrap());
    assert_eq!(a.node_count(), b.node_count());
    for (x, y) in ta.dist_slice().iter().zip(tb.dist_slice()) {
        assert_eq!(x.is_finite(), y.is_finite());
        if x.is_finite() {
            assert!((x - y).abs() <= 1e-5 * x.abs().max(1.0), "{x} vs {y}");
        }
    }
}

#[test]
fn storage_round_trips_bit_exactly_and_rejects_damage() {
    let scene = paper(6, 400);
    let r = build(&scene);
    let a = bytes(&scene, &r);
    let (back, hash) = storage::read(&mut a.as_slice(), Some(&scene.hash().0)).unwrap();
    assert_eq!(hash, scene.hash().0);
    assert_eq!(bytes(&scene, &back), a);
    // Truncated.
    assert!(matches!(
        storage::read(&mut &a[..a.len() - 3], None),
        Err(storage::StorageError::Truncated)
    ));
    // A flipped payload byte.
    let mut bad = a.clone();
    let mid = bad.len() / 2;
    bad[mid] ^= 0x40;
    assert!(matches!(
        storage::read(&mut bad.as_slice(), None),
        Err(storage::StorageError::Checksum(_))
    ));
    // Another version.
    let mut old = a.clone();
    old[8] = 99;
    assert!(matches!(
        storage::read(&mut old.as_slice(), None),
        Err(storage::StorageError::Version { found: 99 })
    ));
    // Another scene.
    assert!(matches!(
        storage::read(&mut a.as_slice(), Some(&[7; 32])),
        Err(storage::StorageError::OtherScene)
    ));
    // Not a roadmap at all, and an empty file.
    assert!(matches!(
        storage::read(&mut &b"hello world, this is not a roadmap file at all......................................................."[..], None),
        Err(storage::StorageError::BadMagic)
    ));
    assert!(matches!(
        storage::read(&mut &[][..], None),
        Err(storage::StorageError::Truncated)
    ));
    // Trailing bytes.
    let mut long = a.clone();
    long.push(0);
    assert!(storage::read(&mut long.as_slice(), None).is_err());
}

/// Recomputes both checksums so that a mutation reaches the structural validation.
pub(crate) fn reseal(bytes: &mut [u8]) {
    use xxhash_rust::xxh3::xxh3_64;
    let payload = xxh3_64(&bytes[96..]);
    bytes[80..88].copy_from_slice(&payload.to_le_bytes());
    let header = xxh3_64(&bytes[..88]);
    bytes[88..96].copy_from_slice(&header.to_le_bytes());
}

/// Mutated and resealed files (so checksums pass and the structural checks must catch the
/// damage), and truncations at every kind of offset: `read` answers a typed error or a
/// consistent roadmap, never a panic or a huge allocation.
#[test]
fn damaged_files_never_panic() {
    use rand::{RngExt, SeedableRng};
    let scene = paper(7, 60);
    let r = build(&scene);
    let good = bytes(&scene, &r);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(99);
    let (mut rejected, mut accepted) = (0, 0);
    for case in 0..3000 {
        let mut b = good.clone();
        let edits = rng.random_range(1..4);
        for _ in 0..edits {
            // Header fields half of the time: counts, widths, lengths.
            let i = if case % 2 == 0 {
                rng.random_range(8..80)
            } else {
                rng.random_range(96..b.len())
            };
            b[i] = rng.random();
        }
        reseal(&mut b);
        if case % 5 == 0 {
            let cut = rng.random_range(0..b.len());
            b.truncate(cut);
        }
        match storage::read(&mut b.as_slice(), None) {
            Ok((m, _)) => {
                accepted += 1;
                // What loads is consistent enough to plan on.
                assert_eq!(m.tables().unwrap().n(), m.node_count());
                for n in 0..m.node_count() {
                    assert!(m.node_point(n) < m.points().len());
                }
            }
            Err(_) => rejected += 1,
        }
    }
    eprintln!("damaged files: {rejected} rejected, {accepted} accepted (payload edits in values)");
    assert!(rejected > 1000);
}
