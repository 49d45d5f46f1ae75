//! Seeded Monte-Carlo sampling of collision-free joint configurations (paper section 4).
//!
//! Joints are drawn uniformly within their limits. Candidates come in fixed chunks of
//! [`CHUNK`] draws; chunk `k` draws from its own ChaCha8 stream `k` of the seed, so the
//! candidates do not depend on how many threads check them. Chunks are checked in parallel
//! (rayon) and their valid samples concatenated in chunk order, then cut at the requested
//! count: the same seed gives the same samples, byte for byte, with any thread count.

use crate::collision::CollisionChecker;
use crate::math::Real;
use crate::termination::Termination;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Candidates per chunk (one RNG stream each).
pub const CHUNK: usize = 512;

/// Collision-free samples: configurations (row-major, `dof` values each) and their
/// end-effector points, in draw order.
#[derive(Clone, Debug, PartialEq)]
pub struct Samples {
    /// Joints per configuration.
    pub dof: usize,
    /// `len * dof` joint values.
    pub configs: Vec<Real>,
    /// End-effector point of each configuration.
    pub points: Vec<[Real; 3]>,
    /// Candidates drawn (valid or not) up to the last chunk used.
    pub attempts: u64,
}

impl Samples {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Configuration `i`.
    pub fn config(&self, i: usize) -> &[Real] {
        &self.configs[i * self.dof..(i + 1) * self.dof]
    }
}

/// Why sampling stopped short.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SamplingError {
    /// The attempt budget ran out (the free space is too small, or blocked).
    #[error("found only {found} of {requested} collision-free samples in {attempts} attempts")]
    TooFew {
        /// Valid samples found.
        found: usize,
        /// Samples requested.
        requested: usize,
        /// Candidates drawn.
        attempts: u64,
    },
    /// The termination condition fired.
    #[error("sampling was cancelled")]
    Cancelled,
}

/// Draws `count` collision-free configurations with at most `max_attempts` candidates.
///
/// # Errors
/// [`SamplingError::TooFew`] with the number found when the budget runs out;
/// [`SamplingError::Cancelled`] when `term` fires.
///
/// # Complexity
/// `O(attempts * is_valid)`, parallel over chunks.
///
/// ```
/// use armplan_core::{collision::CollisionChecker, robot::Robot, sampling, termination::Termination};
/// let c = CollisionChecker::new(Robot::pi_5dof(), &[], 0.0).unwrap();
/// let a = sampling::sample(&c, 100, 7, 10_000, &Termination::never()).unwrap();
/// let b = sampling::sample(&c, 100, 7, 10_000, &Termination::never()).unwrap();
/// assert_eq!(a, b);
/// assert_eq!(a.len(), 100);
/// ```
pub fn sample(
    checker: &CollisionChecker,
    count: usize,
    seed: u64,
    max_attempts: u64,
    term: &Termination,
) -> Result<Samples, SamplingError> {
    let robot = checker.robot();
    let dof = robot.dof();
    let mut out = Samples {
        dof,
        configs: Vec::with_capacity(count * dof),
        points: Vec::with_capacity(count),
        attempts: 0,
    };
    let max_chunks = max_attempts.div_ceil(CHUNK as u64);
    let batch = (rayon::current_num_threads() * 4).max(4) as u64;
    let mut next_chunk = 0u64;
    while out.len() < count && next_chunk < max_chunks {
        if term.should_stop() {
            return Err(SamplingError::Cancelled);
        }
        // Estimate how many chunks are still needed from the acceptance rate so far.
        let rate = if out.attempts > 0 {
            (out.len() as f64 / out.attempts as f64).max(1e-3)
        } else {
            0.5
        };
        let needed = (((count - out.len()) as f64 / rate) / CHUNK as f64).ceil() as u64 + 1;
        let end = (next_chunk + needed.clamp(1, batch)).min(max_chunks);
        let chunks: Vec<(Vec<Real>, Vec<[Real; 3]>)> = (next_chunk..end)
            .into_par_iter()
            .map(|k| draw_chunk(checker, seed, k))
            .collect();
        for (configs, points) in chunks {
            out.attempts += CHUNK as u64;
            let take = (count - out.len()).min(points.len());
            out.configs.extend_from_slice(&configs[..take * dof]);
            out.points.extend_from_slice(&points[..take]);
            if out.len() == count {
                break;
            }
        }
        next_chunk = end;
    }
    if out.len() < count {
        return Err(SamplingError::TooFew {
            found: out.len(),
            requested: count,
            attempts: out.attempts,
        });
    }
    Ok(out)
}

/// One configuration drawn uniformly within the joint limits (one `random_range` per
/// joint, in joint order) and redrawn until `checker` finds it valid, at most `max_draws`
/// times; `None` if no draw was valid. The seeded query sets of tests, benchmarks and
/// examples use it, so their sequences agree. Costs one validity check per draw.
///
/// ```
/// use armplan_core::{roadmap::RoadmapParams, sampling, scene::Scene};
/// use rand::SeedableRng;
/// let c = Scene::paper(RoadmapParams::default()).checker().unwrap();
/// let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
/// let q = sampling::random_valid(&c, &mut rng, 1_000).unwrap();
/// assert!(c.is_valid(&q));
/// ```
pub fn random_valid<R: rand::Rng + ?Sized>(
    checker: &CollisionChecker,
    rng: &mut R,
    max_draws: usize,
) -> Option<Vec<Real>> {
    (0..max_draws).find_map(|_| {
        let q: Vec<Real> = checker
            .robot()
            .limits()
            .iter()
            .map(|&(lo, hi)| rng.random_range(lo..=hi))
            .collect();
        checker.is_valid(&q).then_some(q)
    })
}

/// The valid candidates of chunk `k`.
fn draw_chunk(checker: &CollisionChecker, seed: u64, k: u64) -> (Vec<Real>, Vec<[Real; 3]>) {
    let robot = checker.robot();
    let dof = robot.dof();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(k);
    let mut configs = Vec::new();
    let mut points = Vec::new();
    let mut q = vec![0.0; dof];
    let mut posture = crate::robot::body::Posture::new();
    for _ in 0..CHUNK {
        for (v, &(lo, hi)) in q.iter_mut().zip(robot.limits()) {
            *v = if hi > lo {
                rng.random_range(lo..=hi)
            } else {
                lo
            };
        }
        robot.pose_into(&q, &mut posture);
        if checker.is_valid_posture(&posture) {
            configs.extend_from_slice(&q);
            points.push(posture.tip.into());
        }
    }
    (configs, points)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry as scene;
    use crate::robot::Robot;

    #[test]
    fn same_samples_with_one_or_two_threads() {
        let c = CollisionChecker::new(Robot::pi_5dof(), &[scene::paper_box()], 0.0).unwrap();
        let run = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| sample(&c, 3000, 3, 1_000_000, &Termination::never()).unwrap())
        };
        let a = run(1);
        let b = run(2);
        assert_eq!(a, b);
        assert!(a.configs.iter().all(|v| v.is_finite()));
        for i in 0..a.len() {
            assert!(c.is_valid(a.config(i)));
        }
    }

    #[test]
    fn too_few_reports_how_many() {
        // A box around the whole base column: nothing is valid.
        let cage = scene::Obstacle::Box {
            center: [0.0, 0.0, 5.0],
            size: [4.0, 4.0, 4.0],
            rotation: scene::IDENTITY_ROTATION,
        };
        let c = CollisionChecker::new(Robot::pi_5dof(), &[cage], 0.0).unwrap();
        let e = sample(&c, 10, 1, 5_000, &Termination::never()).unwrap_err();
        assert!(matches!(
            e,
            SamplingError::TooFew {
                found: 0,
                requested: 10,
                ..
            }
        ));
    }

    #[test]
    fn cancellation_is_honoured() {
        let c = CollisionChecker::new(Robot::pi_5dof(), &[], 0.0).unwrap();
        let t = Termination::after(std::time::Duration::ZERO);
        assert_eq!(sample(&c, 10, 1, 5_000, &t), Err(SamplingError::Cancelled));
    }
}
