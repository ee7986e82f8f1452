//! Random site percolation, where the answers are known: independent Exp(1) particle forces on a
//! triangular lattice make the network at threshold F̄ site percolation with p = e^{−F̄}, and
//! p_c = ½ on the triangular lattice, so f_c = ln 2, ν = 4/3 and D_f = 91/48 as L → ∞.

use photonet::analysis::network::{Network, SideRule, SpanRule};
use photonet::analysis::sweep::{self, Levels};
use photonet::analysis::{self, fit::LinearFit, AnalysisOptions, Report, SizeGroup};
use photonet::synthetic::{triangular, ForceModel, Triangular};
use rayon::prelude::*;

fn ensemble(side: usize, realizations: u64) -> Vec<Network> {
    (0..realizations)
        .into_par_iter()
        .map(|r| {
            let frame = triangular(&Triangular::square(
                side,
                ForceModel::Site,
                1000 * side as u64 + r,
            ));
            Network::from_frame(&frame, SideRule::DEFAULT).unwrap()
        })
        .collect()
}

fn analyse(sides: &[usize], realizations: u64) -> Report {
    let groups = sides
        .iter()
        .map(|&side| SizeGroup {
            label: format!("L{side}"),
            systems: ensemble(side, realizations),
        })
        .collect();
    analysis::analyze(groups, &AnalysisOptions::default(), &|| {}).unwrap()
}

/// One ensemble of four sizes serves the threshold, the collapse and the box counting.
#[test]
fn site_percolation_gives_the_known_threshold_exponents_and_dimension() {
    let report = analyse(&[32, 64, 128, 256], 24);
    let ln2 = std::f64::consts::LN_2;
    // f_p of a finite box: both its shift from ln 2 and the width of P(F̄) scale as L^{−1/ν}, so
    // the ensemble's crossing lies within L^{−3/4} of ln 2 (0.074 at L = 32, 0.016 at L = 256).
    let f_p: Vec<f64> = report.sizes.iter().map(|s| s.curves.f_p.unwrap()).collect();
    eprintln!("f_p = {f_p:?}");
    for (s, &side) in f_p.iter().zip(&[32.0f64, 64.0, 128.0, 256.0]) {
        assert!((s - ln2).abs() < side.powf(-0.75), "L{side}: f_p = {s}");
    }
    let c = report.collapse.as_ref().unwrap();
    eprintln!(
        "f_c = {}, nu = {}, phi = {:?}",
        c.f_c,
        c.nu,
        report.phi.map(|p| p.phi)
    );
    assert!((c.f_c - ln2).abs() < 0.03, "f_c = {}", c.f_c);
    // ν: 4/3 exactly; 24 realizations and L ≤ 256 leave the minimum of err a few tenths wide.
    assert!((c.nu - 4.0 / 3.0).abs() < 0.25, "nu = {}", c.nu);
    // φ = γ/(2ν) = 43/48 ≈ 0.90; S_max from the non-percolating clusters of boxes of this size
    // comes out lower (corrections to scaling), but the 95% interval must be sensible.
    let phi = report.phi.unwrap();
    assert!(phi.phi > 0.7 && phi.phi < 1.0, "phi = {}", phi.phi);
    // Box counting from one diameter up (the paper's estimator) carries a lattice-scale term
    // ln c / ln L (c = boxes of side d per cluster particle, below 1 in dense patches) that decays
    // only logarithmically: measured 1.76, 1.79, 1.80, 1.82 at L = 48, 96, 192, 384 with this code.
    // So at L = 256 we ask for D_f between 1.76 and 91/48.
    let d_f = report.fractal.as_ref().unwrap().summary;
    assert!(
        d_f.mean > 1.76 && d_f.mean < 91.0 / 48.0,
        "D_f = {} ± {:?}",
        d_f.mean,
        d_f.se
    );
}

/// The mass of the incipient percolating cluster grows as L^{D_f} with D_f = 91/48: a check of
/// the clusters themselves, free of the box-counting bias.
#[test]
fn incipient_cluster_mass_scales_with_the_percolation_dimension() {
    let levels = Levels::default();
    let sides = [32usize, 64, 128, 256];
    let masses: Vec<f64> = sides
        .iter()
        .map(|&side| {
            let nets = ensemble(side, 32);
            let total: usize = nets
                .par_iter()
                .map(|net| {
                    let stats = sweep::sweep(net, &levels, SpanRule::Any);
                    analysis::incipient_cluster(net, &stats, &levels, SpanRule::Any)
                        .map_or(0, |c| c.len())
                })
                .sum();
            total as f64 / nets.len() as f64
        })
        .collect();
    let ln_l: Vec<f64> = sides.iter().map(|&l| (l as f64).ln()).collect();
    let ln_m: Vec<f64> = masses.iter().map(|m| m.ln()).collect();
    let fit = LinearFit::new(&ln_l, &ln_m).unwrap();
    assert!(
        (fit.slope - 91.0 / 48.0).abs() < 0.06,
        "mass dimension {} from {masses:?}",
        fit.slope
    );
}
