//! The compression protocol (paper §II): walls move inward at v_c from ρ_start to ρ_end, a frame
//! is written when ρ reaches each target, and with relaxation the walls stop every Δρ (and at each
//! target, whose frame is then the relaxed state) until the kinetic energy per disk falls below
//! `relax_ke` or `relax_max_time` has passed.
//!
//! The run advances in chunks of at most [`CHUNK`] steps that end exactly where an event falls;
//! between chunks it checks for a blow-up (a non-finite coordinate, a disk outside the box, or an
//! overlap beyond [`MAX_OVERLAP`]) and offers a checkpoint. Every decision depends on the state alone, so a run
//! resumed from a checkpoint takes the same steps as one that was never stopped.

use crate::frame::Frame;
use crate::params::Params;
use crate::system::{Scratch, System};
use serde::{Deserialize, Serialize};

/// Most steps between checks.
pub const CHUNK: u64 = 1000;
/// An overlap beyond this (d_ave) means the integration has broken down (the largest overlaps
/// of sound runs, in the corners where two walls squeeze a disk, reach about 0.27 d_ave at ρ = 0.87).
pub const MAX_OVERLAP: f64 = 0.5;

/// Why a run stopped early.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The parameters are out of range.
    #[error("invalid parameters: {0}")]
    Params(#[from] crate::params::InvalidSetting),
    /// The integration broke down.
    #[error("blow-up at step {steps} (ρ = {rho:.4}): {what}; parameters {params}")]
    BlowUp {
        /// Steps taken.
        steps: u64,
        /// Packing fraction then.
        rho: f64,
        /// What went wrong.
        what: String,
        /// The parameters, as JSON.
        params: String,
    },
    /// The observer failed (writing a frame or a checkpoint).
    #[error("{0}")]
    Output(String),
}

/// The seed of realization `r` of wall length `l` in an ensemble with seed `base`: the three
/// mixed by SplitMix64, so neighbouring indices give unrelated streams.
///
/// ```
/// # use photonet_sim::protocol::realization_seed;
/// assert_ne!(realization_seed(1, 50, 0), realization_seed(1, 50, 1));
/// assert_eq!(realization_seed(1, 50, 7), realization_seed(1, 50, 7));
/// ```
pub fn realization_seed(base: u64, l: u64, r: u64) -> u64 {
    let mut z = base
        .wrapping_add(l << 32)
        .wrapping_add(r)
        .wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Receives what a run produces.
pub trait Observer {
    /// A frame for target `index` of the run's targets.
    fn frame(&mut self, index: usize, frame: Frame) -> Result<(), SimError>;
    /// Called after every chunk.
    fn progress(&mut self, _run: &Run) {}
    /// Called after every chunk; write a checkpoint if it is time.
    fn checkpoint(&mut self, _run: &Run) -> Result<(), SimError> {
        Ok(())
    }
}

/// A run in progress: the system and where the protocol stands.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Run {
    /// The box.
    pub system: System,
    /// Target packing fractions, ascending.
    pub targets: Vec<f64>,
    /// The next target to write.
    pub next_target: usize,
    /// The next relaxation stop, k in ρ_start + k Δρ.
    pub next_relax: u64,
    /// While relaxing: the time it started and whether a target's frame waits for its end.
    pub relaxing: Option<(f64, Option<usize>)>,
    /// Seed of the realization.
    pub seed: u64,
    /// Index of the realization.
    pub realization: u64,
    /// Whether the run has reached ρ_end.
    pub done: bool,
}

impl Run {
    /// A new run from the lattice start.
    pub fn new(
        params: Params,
        targets: &[f64],
        seed: u64,
        realization: u64,
    ) -> Result<Run, SimError> {
        params.check()?;
        if params.vc <= 0.0 {
            return Err(SimError::Params(crate::params::InvalidSetting(
                "vc must be > 0 for a compression".into(),
            )));
        }
        let mut targets = targets.to_vec();
        targets.sort_by(f64::total_cmp);
        if let Some(t) = targets
            .iter()
            .find(|&&t| t <= params.rho_start || t > params.rho_end)
        {
            return Err(SimError::Params(crate::params::InvalidSetting(format!(
                "target ρ = {t} lies outside ({}, {}]",
                params.rho_start, params.rho_end
            ))));
        }
        Ok(Run {
            system: System::new(params, seed),
            targets,
            next_target: 0,
            next_relax: 1,
            relaxing: None,
            seed,
            realization,
            done: false,
        })
    }

    /// The packing fraction of relaxation stop k.
    fn relax_rho(&self, k: u64) -> Option<f64> {
        let p = &self.system.params;
        (p.relax_every > 0.0).then_some(p.rho_start + k as f64 * p.relax_every)
    }

    fn check(&self, scratch: &Scratch) -> Result<(), SimError> {
        let s = &self.system;
        let bad = |what: String| SimError::BlowUp {
            steps: s.steps,
            rho: s.rho(),
            what,
            params: serde_json::to_string(&s.params).unwrap_or_default(),
        };
        if s.x.r[0].iter().chain(&s.y.r[0]).any(|v| !v.is_finite()) {
            return Err(bad("a coordinate is not finite".into()));
        }
        let (lo, hi) = s.faces();
        let outside = |v: &f64| *v < lo - 1.0 || *v > hi + 1.0;
        if s.walls && s.x.r[0].iter().chain(&s.y.r[0]).any(outside) {
            return Err(bad("a disk left the box".into()));
        }
        if scratch.max_overlap > MAX_OVERLAP {
            return Err(bad(format!(
                "overlap {:.3} d_ave > {MAX_OVERLAP}",
                scratch.max_overlap
            )));
        }
        Ok(())
    }

    /// Runs to the end, handing frames, progress and checkpoint chances to `observer`.
    pub fn advance(&mut self, observer: &mut dyn Observer) -> Result<(), SimError> {
        let mut scratch = Scratch::default();
        let params = self.system.params;
        let dt = params.dt_internal();
        let tau = params.tau_c();
        let speed = params.vc / tau;
        while !self.done {
            if let Some((started, pending)) = self.relaxing {
                for _ in 0..100 {
                    self.system.step(&mut scratch);
                }
                self.check(&scratch)?;
                let elapsed = (self.system.time - started) / tau;
                if self.system.kinetic_energy_per_disk() < params.relax_ke
                    || elapsed > params.relax_max_time
                {
                    self.relaxing = None;
                    self.system.wall_speed = speed;
                    if let Some(index) = pending {
                        observer.frame(index, self.system.to_frame(self.seed, self.realization))?;
                    }
                }
            } else {
                let mut stop = self.system.shift_for_rho(params.rho_end);
                if let Some(&t) = self.targets.get(self.next_target) {
                    stop = stop.min(self.system.shift_for_rho(t));
                }
                if let Some(r) = self.relax_rho(self.next_relax) {
                    stop = stop.min(self.system.shift_for_rho(r));
                }
                let to_go = ((stop - self.system.wall_shift) / (speed * dt))
                    .ceil()
                    .max(1.0) as u64;
                for _ in 0..to_go.min(CHUNK) {
                    self.system.step(&mut scratch);
                }
                self.check(&scratch)?;
                self.handle_events(observer)?;
            }
            observer.progress(self);
            observer.checkpoint(self)?;
        }
        Ok(())
    }

    /// Writes frames, starts relaxations and ends the run where ρ has reached them.
    fn handle_events(&mut self, observer: &mut dyn Observer) -> Result<(), SimError> {
        let rho = self.system.rho();
        let relaxing = self.system.params.relax_every > 0.0;
        while let Some(r) = self.relax_rho(self.next_relax) {
            if rho < r {
                break;
            }
            self.next_relax += 1;
            self.start_relaxing(None);
        }
        while let Some(&t) = self.targets.get(self.next_target) {
            if rho < t {
                break;
            }
            let index = self.next_target;
            self.next_target += 1;
            if relaxing {
                self.start_relaxing(Some(index));
            } else {
                observer.frame(index, self.system.to_frame(self.seed, self.realization))?;
            }
        }
        if rho >= self.system.params.rho_end && self.relaxing.is_none() {
            self.done = true;
        }
        Ok(())
    }

    fn start_relaxing(&mut self, pending: Option<usize>) {
        let pending = pending.or(self.relaxing.and_then(|r| r.1));
        self.relaxing = Some((self.system.time, pending));
        self.system.wall_speed = 0.0;
    }
}
