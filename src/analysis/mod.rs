//! The force-network analysis of the paper's §III, on frames.
//!
//! Systems are grouped into sizes ([`SizeGroup`]); for every system, [`sweep`] gives the cluster
//! statistics at all thresholds in one pass; per size, [`ensemble`] averages them into S(F̄),
//! P(F̄), f_p and S_max; across sizes, φ is the slope of ln S_max against ln N ([`fit`]), f_c and ν
//! come from the [`collapse`], ν again from the drift of f_p ([`finite_size`]); at the thresholds,
//! [`boxcount`] gives D_f and [`fisher`] τ; [`structure`] adds g(r), g_f(r) and Q₆.

pub mod bootstrap;
pub mod boxcount;
pub mod collapse;
pub mod corners;
pub mod ensemble;
pub mod finite_size;
pub mod fisher;
pub mod fit;
pub mod network;
pub mod structure;
pub mod subdomain;
pub mod sweep;

use boxcount::{BoxCount, BoxCountParams};
use collapse::{Collapse, CollapseCurve, CollapseParams};
use ensemble::SizeCurves;
use finite_size::ThresholdDrift;
use fisher::Fisher;
use fit::LinearFit;
use network::{Network, SideRule, SpanRule};
use rayon::prelude::*;
use std::collections::BTreeMap;
use structure::{Structure, StructureParams, StructureSums};
use sweep::{LevelStats, Levels};

/// Why a system cannot be analysed.
#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    /// A system without particles or without force.
    #[error("{0}")]
    Empty(String),
    /// A part of a cut domain cannot be analysed.
    #[error("{part}: {source}")]
    Part {
        /// Which part.
        part: String,
        /// Why.
        source: Box<AnalysisError>,
    },
    /// Nothing to analyse.
    #[error("no systems to analyse")]
    NoSystems,
    /// A system's rasters would not fit in memory.
    #[error(transparent)]
    TooLarge(#[from] photonet_sim::memory::TooLarge),
}

/// Refuses a system whose box-counting raster (one per worker thread at a time) would not fit
/// in memory: a frame whose domain is vast against its disks.
pub fn check_memory(net: &Network, options: &AnalysisOptions) -> Result<(), AnalysisError> {
    let threads = rayon::current_num_threads() as f64;
    photonet_sim::memory::check(
        || {
            format!(
                "a domain of {:.3e} × {:.3e} mean diameters with {} disks",
                net.domain.width() / net.mean_diameter(),
                net.domain.height() / net.mean_diameter(),
                net.len()
            )
        },
        threads * boxcount::raster_bytes(net, &options.boxcount),
    )?;
    Ok(())
}

/// Every setting of the analysis.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct AnalysisOptions {
    /// Threshold levels.
    pub levels: Levels,
    /// Percolation rule.
    pub span: SpanRule,
    /// Which particles touch which side of the domain.
    pub sides: SideRule,
    /// Collapse search.
    pub collapse: CollapseParams,
    /// Box counting.
    pub boxcount: BoxCountParams,
    /// g(r) and g_f(r).
    pub structure: StructureParams,
}

impl Default for AnalysisOptions {
    fn default() -> Self {
        AnalysisOptions {
            levels: Levels::default(),
            span: SpanRule::Any,
            sides: SideRule::DEFAULT,
            collapse: CollapseParams::default(),
            boxcount: BoxCountParams::default(),
            structure: StructureParams::default(),
        }
    }
}

/// The systems of one size.
#[derive(Clone, Debug)]
pub struct SizeGroup {
    /// Name (`L50`, `1/4`, `full`, …).
    pub label: String,
    /// Its systems.
    pub systems: Vec<Network>,
}

/// A mean with its standard error over systems.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct MeanSe {
    /// Mean.
    pub mean: f64,
    /// Standard error of the mean, s/√n (`None` for one value).
    pub se: Option<f64>,
    /// Number of values.
    pub n: usize,
}

impl MeanSe {
    /// Mean and standard error of `values` (`None` when empty).
    pub fn of(values: &[f64]) -> Option<MeanSe> {
        let n = values.len();
        if n == 0 {
            return None;
        }
        let mean = values.iter().sum::<f64>() / n as f64;
        let se = (n > 1).then(|| {
            let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
            (var / n as f64).sqrt()
        });
        Some(MeanSe { mean, se, n })
    }
}

/// Results for one size.
#[derive(Clone, Debug)]
pub struct SizeResult {
    /// Averaged curves and thresholds.
    pub curves: SizeCurves,
    /// The level nearest f_p at which n_s was counted.
    pub ns_level: Option<usize>,
    /// Cluster-size histogram at that level over all systems: non-percolating clusters.
    pub ns: BTreeMap<u32, u64>,
    /// The same for percolating clusters.
    pub ns_spanning: BTreeMap<u32, u64>,
    /// Wall pressure over the systems that have walls.
    pub pressure: Option<MeanSe>,
    /// The corner disks' share of the wall force ([`corners`]), over the systems with walls.
    pub corner_share: Option<MeanSe>,
    /// How many of the systems found some of their sides from wall contacts.
    pub sides_from_walls: usize,
}

/// φ from ln S_max = φ ln N + c.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct PhiFit {
    /// The fit.
    pub fit: LinearFit,
    /// φ.
    pub phi: f64,
    /// 95% confidence interval of the regression (needs three sizes).
    pub ci95: Option<[f64; 2]>,
    /// 95% bootstrap interval over the systems of each size ([`bootstrap`]).
    pub bootstrap_ci95: Option<[f64; 2]>,
}

/// D_f over the systems of the largest size.
#[derive(Clone, Debug)]
pub struct Fractal {
    /// D_f of each system that percolates at some level.
    pub per_system: Vec<f64>,
    /// Mean and standard error.
    pub summary: MeanSe,
    /// The box count of the first such system, for the figure.
    pub example: BoxCount,
}

/// Everything the analysis found.
#[derive(Clone, Debug)]
pub struct Report {
    /// The options used.
    pub options: AnalysisOptions,
    /// Per size, smallest mean contact number first.
    pub sizes: Vec<SizeResult>,
    /// φ (two sizes or more).
    pub phi: Option<PhiFit>,
    /// f_c and ν (two sizes or more).
    pub collapse: Option<Collapse>,
    /// D_f at the percolation threshold, largest size.
    pub fractal: Option<Fractal>,
    /// τ at f_p, largest size.
    pub fisher: Option<Fisher>,
    /// ν from the drift of f_p (three sizes or more).
    pub drift: Option<ThresholdDrift>,
    /// g(r), g_f(r), Q₆ of the largest size.
    pub structure: Option<Structure>,
}

/// The largest percolating cluster of `net` at the highest level where one exists (the system's
/// own percolation threshold: at the ensemble's f_p half of the systems have none), as particle
/// indices.
pub fn incipient_cluster(
    net: &Network,
    stats: &[LevelStats],
    levels: &Levels,
    rule: SpanRule,
) -> Option<Vec<usize>> {
    let k = stats.iter().rposition(|s| s.spanning > 0)?;
    let clusters = sweep::clusters_at(net, levels.value(k), rule);
    let best = (0..clusters.size.len())
        .filter(|&c| clusters.spans[c])
        .max_by_key(|&c| clusters.size[c])? as u32;
    Some(
        (0..net.len())
            .filter(|&v| clusters.label[v] == Some(best))
            .collect(),
    )
}

/// Runs the whole analysis; `tick` is called once per system swept.
pub fn analyze(
    mut groups: Vec<SizeGroup>,
    options: &AnalysisOptions,
    tick: &(dyn Fn() + Sync),
) -> Result<Report, AnalysisError> {
    groups.retain(|g| !g.systems.is_empty());
    if groups.is_empty() {
        return Err(AnalysisError::NoSystems);
    }
    for net in groups.iter().flat_map(|g| &g.systems) {
        check_memory(net, options)?;
    }
    let mean_contacts = |g: &SizeGroup| {
        g.systems.iter().map(|s| s.contacts()).sum::<usize>() as f64 / g.systems.len() as f64
    };
    groups.sort_by(|a, b| mean_contacts(a).total_cmp(&mean_contacts(b)));
    let levels = options.levels;
    let last = groups.len() - 1;

    let mut sizes = Vec::with_capacity(groups.len());
    let mut all_sweeps = Vec::with_capacity(groups.len());
    let mut fractal_values = Vec::new();
    let mut example = None;
    for (g, group) in groups.iter().enumerate() {
        let sweeps: Vec<Vec<LevelStats>> = group
            .systems
            .par_iter()
            .map(|net| {
                let s = sweep::sweep(net, &levels, options.span);
                tick();
                s
            })
            .collect();
        let contacts: Vec<usize> = group.systems.iter().map(Network::contacts).collect();
        let particles: Vec<usize> = group.systems.iter().map(Network::len).collect();
        let curves = SizeCurves::new(&group.label, &sweeps, &contacts, &particles, &levels);
        let ns_level = curves.f_p.map(|f| levels.nearest(f));
        let (mut ns, mut ns_spanning) = (BTreeMap::new(), BTreeMap::new());
        if let Some(k) = ns_level {
            for net in &group.systems {
                let c = sweep::clusters_at(net, levels.value(k), options.span);
                for (&size, &spans) in c.size.iter().zip(&c.spans) {
                    let h = if spans { &mut ns_spanning } else { &mut ns };
                    *h.entry(size).or_insert(0u64) += 1;
                }
            }
        }
        if g == last {
            let counts: Vec<Option<BoxCount>> = group
                .systems
                .par_iter()
                .zip(&sweeps)
                .map(|(net, st)| {
                    let members = incipient_cluster(net, st, &levels, options.span)?;
                    boxcount::box_count(net, &members, &options.boxcount)
                })
                .collect();
            for bc in counts.into_iter().flatten() {
                fractal_values.push(bc.dimension);
                example.get_or_insert(bc);
            }
        }
        let pressures: Vec<f64> = group
            .systems
            .iter()
            .filter_map(|s| s.wall_pressure)
            .collect();
        sizes.push(SizeResult {
            curves,
            ns_level,
            ns,
            ns_spanning,
            pressure: MeanSe::of(&pressures),
            corner_share: MeanSe::of(
                &group
                    .systems
                    .iter()
                    .filter_map(|s| s.corner_share)
                    .collect::<Vec<_>>(),
            ),
            sides_from_walls: group.systems.iter().filter(|s| s.sides_from_walls).count(),
        });
        all_sweeps.push(sweeps);
    }

    let phi = if sizes.len() >= 2 {
        let ln_n: Vec<f64> = sizes.iter().map(|s| s.curves.mean_contacts.ln()).collect();
        let ln_s: Vec<f64> = sizes.iter().map(|s| s.curves.s_max.ln()).collect();
        LinearFit::new(&ln_n, &ln_s).map(|fit| PhiFit {
            phi: fit.slope,
            ci95: fit.slope_ci95(),
            bootstrap_ci95: bootstrap::phi_ci95(&all_sweeps, &ln_n),
            fit,
        })
    } else {
        None
    };
    let collapse = phi.and_then(|phi| {
        let curves: Vec<CollapseCurve> = sizes
            .iter()
            .map(|s| CollapseCurve {
                s: &s.curves.s,
                contacts: s.curves.mean_contacts,
            })
            .collect();
        collapse::collapse(&curves, &levels, phi.phi, &options.collapse)
    });
    let with_fp: Vec<(f64, f64)> = sizes
        .iter()
        .filter_map(|s| s.curves.f_p.map(|f| (s.curves.mean_contacts, f)))
        .collect();
    let nu_grid = collapse::grid(options.collapse.nu_range, options.collapse.step);
    let drift = finite_size::threshold_drift(
        &with_fp.iter().map(|p| p.0).collect::<Vec<_>>(),
        &with_fp.iter().map(|p| p.1).collect::<Vec<_>>(),
        &nu_grid,
    );
    let largest = &sizes[last];
    let fisher = largest
        .ns_level
        .and_then(|_| fisher::fisher(&largest.ns, largest.curves.frames));
    let fractal = MeanSe::of(&fractal_values).and_then(|summary| {
        Some(Fractal {
            per_system: fractal_values.clone(),
            summary,
            example: example?,
        })
    });
    let mut sums = StructureSums::new(options.structure);
    for net in &groups[last].systems {
        sums.add(net);
    }
    Ok(Report {
        options: *options,
        sizes,
        phi,
        collapse,
        fractal,
        fisher,
        drift,
        structure: Some(sums.finish()),
    })
}
