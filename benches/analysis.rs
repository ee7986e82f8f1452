//! Criterion benchmarks of the analysis hot paths on fixed, seeded inputs. `photonet bench
//! analysis` times the same work beside the Python peer; this is the statistically careful view.

// criterion's macros generate undocumented functions.
#![allow(missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion};
use photonet::analysis::collapse::{self, CollapseCurve, CollapseParams};
use photonet::analysis::ensemble::SizeCurves;
use photonet::analysis::network::{Network, SideRule, SpanRule, DEFAULT_SIDE_TOL};
use photonet::analysis::sweep::{self, Levels};
use photonet::synthetic::{triangular, ForceModel, Triangular};

fn network(side: usize, seed: u64) -> Network {
    let frame = triangular(&Triangular::square(side, ForceModel::Site, seed));
    Network::from_frame(&frame, SideRule::tolerance(DEFAULT_SIDE_TOL))
        .expect("a generated frame is valid")
}

fn sweeps(c: &mut Criterion) {
    let levels = Levels::default();
    let mut group = c.benchmark_group("sweep_501_levels");
    group.sample_size(20);
    for side in [100usize, 316] {
        let net = network(side, 12345);
        group.bench_function(format!("{}_particles", net.len()), |b| {
            b.iter(|| sweep::sweep(&net, &levels, SpanRule::Any))
        });
    }
    group.finish();
}

fn collapse_grid(c: &mut Criterion) {
    let levels = Levels::default();
    let curves: Vec<SizeCurves> = [24usize, 48, 96, 192]
        .iter()
        .map(|&side| {
            let nets: Vec<Network> = (0..10).map(|r| network(side, r)).collect();
            let stats: Vec<_> = nets
                .iter()
                .map(|n| sweep::sweep(n, &levels, SpanRule::Any))
                .collect();
            let contacts: Vec<usize> = nets.iter().map(Network::contacts).collect();
            let particles: Vec<usize> = nets.iter().map(Network::len).collect();
            SizeCurves::new("L", &stats, &contacts, &particles, &levels)
        })
        .collect();
    let input: Vec<CollapseCurve> = curves
        .iter()
        .map(|c| CollapseCurve {
            s: &c.s,
            contacts: c.mean_contacts,
        })
        .collect();
    let params = CollapseParams::default();
    let mut group = c.benchmark_group("collapse");
    group.sample_size(10);
    group.bench_function("grid_201x1351_4_sizes", |b| {
        b.iter(|| collapse::collapse(&input, &levels, 0.9, &params))
    });
    group.finish();
}

criterion_group!(benches, sweeps, collapse_grid);
criterion_main!(benches);
