//! Roadmap parameters: everything besides the robot and obstacles that changes a roadmap.

use crate::all_pairs::Engine;
use crate::defaults;
use crate::math::Real;

/// Roadmap parameters, defaults from [`crate::defaults`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoadmapParams {
    /// Valid Monte-Carlo samples (end-effector points) to keep.
    pub samples: usize,
    /// Sampler seed.
    pub seed: u64,
    /// Safety margin added to every link radius.
    pub margin: Real,
    /// Configurations per point (IK sheets), 1..=[`MAX_SHEETS`].
    pub sheets: usize,
    /// Approach angles per point for the analytic IK.
    pub phi_grid: usize,
    /// Largest per-joint difference of a kept edge (radians).
    pub max_edge_step: Real,
    /// All-pairs engine.
    pub engine: Engine,
}

/// The most sheets a roadmap may have.
pub const MAX_SHEETS: usize = 4;
/// The most approach angles per point.
pub const MAX_PHI_GRID: usize = 360;

impl Default for RoadmapParams {
    fn default() -> Self {
        Self {
            samples: defaults::SAMPLES,
            seed: defaults::SEED,
            margin: defaults::MARGIN,
            sheets: defaults::SHEETS,
            phi_grid: defaults::PHI_GRID,
            max_edge_step: defaults::MAX_EDGE_STEP,
            engine: Engine::Auto,
        }
    }
}

/// A parameter outside its accepted range; `field` is the wire name.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("roadmap.{field}: {reason}")]
pub struct ParamsError {
    /// The parameter.
    pub field: &'static str,
    /// What is wrong.
    pub reason: String,
}

/// The most nodes a roadmap of `samples` points on `sheets` sheets can have: one per
/// point and sheet, plus the sampled layer (one point in
/// [`defaults::SAMPLED_LAYER_EVERY`]).
pub fn max_nodes(samples: u64, sheets: u64) -> u64 {
    let layer = samples.div_ceil(defaults::SAMPLED_LAYER_EVERY as u64);
    samples.saturating_mul(sheets).saturating_add(layer)
}

impl RoadmapParams {
    /// Checks the ranges.
    ///
    /// # Errors
    /// [`ParamsError`] naming the parameter.
    pub fn validate(&self) -> Result<(), ParamsError> {
        let err = |field, reason: String| Err(ParamsError { field, reason });
        if self.samples < 4 || self.samples > defaults::MAX_SAMPLES {
            return err(
                "samples",
                format!("{} is outside 4..={}", self.samples, defaults::MAX_SAMPLES),
            );
        }
        if !self.margin.is_finite() || self.margin < 0.0 || self.margin > 1e6 {
            return err(
                "margin",
                format!("{} must be a finite number >= 0", self.margin),
            );
        }
        if self.sheets == 0 || self.sheets > MAX_SHEETS {
            return err(
                "sheets",
                format!("{} is outside 1..={MAX_SHEETS}", self.sheets),
            );
        }
        if self.phi_grid == 0 || self.phi_grid > MAX_PHI_GRID {
            return err(
                "phi_grid",
                format!("{} is outside 1..={MAX_PHI_GRID}", self.phi_grid),
            );
        }
        if !self.max_edge_step.is_finite() || self.max_edge_step <= 0.0 || self.max_edge_step > 10.0
        {
            return err(
                "max_edge_step",
                format!("{} must be in (0, 10] radians", self.max_edge_step),
            );
        }
        Ok(())
    }
}
