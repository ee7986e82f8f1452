//! Cluster statistics on networks small enough to count by hand, the crystal thought experiment,
//! and the subdomain cut.

use photonet::analysis::network::{Network, SideRule, SpanRule};
use photonet::analysis::sweep::{self, Levels};
use photonet::analysis::{self, subdomain, AnalysisOptions, SizeGroup};
use photonet::frame::{Contacts, Domain, Frame, FrameMeta, Particles, Source, Units};
use photonet::synthetic;

/// Domain 10 × 4, radius ½, side tolerance 1.5 radii (δ = 0.75):
/// H: a horizontal chain of 10 at y = 2 from x = 0.5 to 9.5 (force 3) spanning left–right;
/// V: a vertical chain of 4 at x = 3 from y = 0.5 to 3.5 (force 2) spanning bottom–top;
/// P: a pair (force 1); three lone particles (force ½). Mean force 41.5/19.
fn hand_made() -> Network {
    let (mut x, mut y, mut f, mut edges) = (vec![], vec![], vec![], vec![]);
    let mut add = |px: f64, py: f64, pf: f64| {
        x.push(px);
        y.push(py);
        f.push(pf);
        x.len() - 1
    };
    let h: Vec<usize> = (0..10).map(|k| add(0.5 + k as f64, 2.0, 3.0)).collect();
    let v: Vec<usize> = (0..4).map(|k| add(3.0, 0.5 + k as f64, 2.0)).collect();
    let p = [add(6.5, 1.0, 1.0), add(7.5, 1.0, 1.0)];
    add(1.0, 3.0, 0.5);
    add(5.0, 3.0, 0.5);
    add(9.0, 3.0, 0.5);
    for chain in [&h[..], &v[..], &p[..]] {
        for w in chain.windows(2) {
            edges.push((w[0], w[1]));
        }
    }
    let n = x.len();
    let domain = Domain {
        x0: 0.0,
        y0: 0.0,
        x1: 10.0,
        y1: 4.0,
    };
    Network::new(x, y, vec![0.5; n], &f, &edges, domain, 1.5).unwrap()
}

#[test]
fn hand_counted_clusters_for_each_span_rule() {
    let net = hand_made();
    let levels = Levels::default();
    // (level, rule, kept, clusters, largest, spanning, S); f = force × 19/41.5.
    let cases = [
        (20, SpanRule::Any, 19, 6, 10, 2, 7.0 / 5.0),
        (20, SpanRule::X, 19, 6, 10, 1, 23.0 / 9.0),
        (20, SpanRule::Y, 19, 6, 10, 1, 107.0 / 15.0),
        (20, SpanRule::Both, 19, 6, 10, 0, 123.0 / 19.0),
        (50, SpanRule::Any, 14, 2, 10, 2, 0.0),
        (50, SpanRule::X, 14, 2, 10, 1, 4.0),
        (50, SpanRule::Both, 14, 2, 10, 0, 116.0 / 14.0),
        (100, SpanRule::Any, 10, 1, 10, 1, 0.0),
        (100, SpanRule::Y, 10, 1, 10, 0, 10.0),
        (150, SpanRule::Any, 0, 0, 0, 0, 0.0),
    ];
    for (k, rule, kept, clusters, largest, spanning, s) in cases {
        let st = sweep::sweep(&net, &levels, rule)[k];
        assert_eq!(
            (st.kept, st.clusters, st.largest, st.spanning),
            (kept, clusters, largest, spanning),
            "level {k} rule {rule:?}"
        );
        assert!(
            (st.mean_cluster_size() - s).abs() < 1e-12,
            "S at level {k} rule {rule:?}"
        );
    }
    // n_s at F̄ = 0.2 under `any`: one pair and three singles are the non-percolating clusters.
    let c = sweep::clusters_at(&net, 0.2, SpanRule::Any);
    let mut nonspanning: Vec<u32> = (0..c.size.len())
        .filter(|&i| !c.spans[i])
        .map(|i| c.size[i])
        .collect();
    nonspanning.sort_unstable();
    assert_eq!(nonspanning, vec![1, 1, 1, 2]);
}

/// The paper's thought experiment: equal forces on a perfect crystal.
#[test]
fn crystal_with_equal_forces_is_one_cluster_up_to_the_mean_force() {
    let frame = synthetic::square_crystal(64, 2.5);
    let net = Network::from_frame(&frame, SideRule::tolerance(1.5)).unwrap();
    let report = analysis::analyze(
        vec![SizeGroup {
            label: "crystal".into(),
            systems: vec![net.clone()],
        }],
        &AnalysisOptions::default(),
        &|| {},
    )
    .unwrap();
    let levels = Levels::default();
    let stats = sweep::sweep(&net, &levels, SpanRule::Any);
    for (k, st) in stats.iter().enumerate() {
        let expect_all = levels.value(k) <= 1.0;
        assert_eq!(
            st.largest,
            if expect_all { 64 * 64 } else { 0 },
            "level {k}"
        );
        assert_eq!(st.spanning, u32::from(expect_all));
        assert_eq!(
            report.sizes[0].curves.p[k],
            if expect_all { 1.0 } else { 0.0 }
        );
        assert_eq!(
            report.sizes[0].curves.s[k], 0.0,
            "no finite clusters at all"
        );
    }
    let f_p = report.sizes[0].curves.f_p.unwrap();
    assert!((f_p - 1.0).abs() <= 0.01, "f_p = {f_p}");
    let d_f = report.fractal.unwrap().summary.mean;
    assert!((d_f - 2.0).abs() < 0.02, "D_f = {d_f}");
    let q6 = report.structure.unwrap().q6;
    assert!(
        (q6 - 1.0).abs() > 0.5,
        "a square crystal is not hexatic: Q6 = {q6}"
    );
}

/// Builds a frame from particle tuples and contact pairs.
fn frame_of(particles: &[(f64, f64, f64)], contacts: &[(usize, usize)], domain: Domain) -> Frame {
    let mut p = Particles::default();
    for (k, &(x, y, f)) in particles.iter().enumerate() {
        p.push(k as u64, x, y, 0.5, f);
    }
    let mut c = Contacts::default();
    for &(i, j) in contacts {
        c.push(i, j, 1.0, 0.0);
    }
    Frame {
        meta: FrameMeta::new(Source::Image, Units::Pixels, domain),
        particles: p,
        contacts: c,
        walls: None,
    }
}

/// Cutting a frame into 4 gives the same clusters as four frames made by hand from its quarters.
#[test]
fn four_parts_equal_four_hand_made_frames() {
    let whole = synthetic::triangular(&synthetic::Triangular::square(
        40,
        synthetic::ForceModel::Contact,
        3,
    ));
    let d = whole.meta.domain;
    let parts = subdomain::split(&whole, 4, SideRule::tolerance(1.5))
        .unwrap()
        .systems;
    assert_eq!(parts.len(), 4);
    let (mx, my) = (0.5 * (d.x0 + d.x1), 0.5 * (d.y0 + d.y1));
    let p = &whole.particles;
    let quarter = |k: usize| (usize::from(p.x[k] >= mx), usize::from(p.y[k] >= my));
    let levels = Levels::default();
    for (q, part) in parts.iter().enumerate() {
        let (cx, cy) = (q % 2, q / 2);
        let members: Vec<usize> = (0..p.len()).filter(|&k| quarter(k) == (cx, cy)).collect();
        let local = |k: usize| members.iter().position(|&m| m == k);
        let tuples: Vec<(f64, f64, f64)> = members
            .iter()
            .map(|&k| (p.x[k], p.y[k], p.force[k]))
            .collect();
        let contacts: Vec<(usize, usize)> = whole
            .contacts
            .i
            .iter()
            .zip(&whole.contacts.j)
            .filter_map(|(&i, &j)| Some((local(i)?, local(j)?)))
            .collect();
        let domain = Domain {
            x0: if cx == 0 { d.x0 } else { mx },
            x1: if cx == 0 { mx } else { d.x1 },
            y0: if cy == 0 { d.y0 } else { my },
            y1: if cy == 0 { my } else { d.y1 },
        };
        let by_hand = Network::from_frame(
            &frame_of(&tuples, &contacts, domain),
            SideRule::tolerance(1.5),
        )
        .unwrap();
        assert_eq!(part.len(), by_hand.len(), "part {q}");
        assert_eq!(part.contacts(), by_hand.contacts(), "part {q}");
        for rule in [SpanRule::Any, SpanRule::X, SpanRule::Y, SpanRule::Both] {
            assert_eq!(
                sweep::sweep(part, &levels, rule),
                sweep::sweep(&by_hand, &levels, rule),
                "part {q}, rule {rule:?}"
            );
        }
    }
    // The cut drops only contacts that cross it.
    let kept: usize = parts.iter().map(Network::contacts).sum();
    let crossing = (0..whole.contacts.len())
        .filter(|&c| quarter(whole.contacts.i[c]) != quarter(whole.contacts.j[c]))
        .count();
    assert_eq!(kept + crossing, whole.contacts.len());
}

#[test]
fn frames_round_trip_through_files() {
    let frame = synthetic::triangular(&synthetic::Triangular::square(
        12,
        synthetic::ForceModel::Contact,
        9,
    ));
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("f");
    frame.write(&dir).unwrap();
    assert_eq!(Frame::read(&dir).unwrap(), frame);
}

#[test]
fn wall_pressure_is_wall_force_per_perimeter_length() {
    let mut frame = synthetic::square_crystal(4, 1.0);
    frame.walls = Some(photonet::frame::WallContacts {
        particle: vec![0, 3, 12],
        wall: vec![
            photonet::frame::Wall::Left,
            photonet::frame::Wall::Right,
            photonet::frame::Wall::Top,
        ],
        normal: vec![2.0, 3.0, 3.0],
        tangential: vec![0.0, 0.1, -0.1],
        extra: Vec::new(),
    });
    let net = Network::from_frame(&frame, SideRule::tolerance(1.5)).unwrap();
    // Perimeter 4 × 4 = 16, total wall force 8.
    assert_eq!(net.wall_pressure, Some(0.5));
    let tmp = tempfile::tempdir().unwrap();
    frame.write(&tmp.path().join("f")).unwrap();
    assert_eq!(
        Frame::read(&tmp.path().join("f")).unwrap().walls,
        frame.walls
    );
}

/// A chain of 10 touching unit disks along y = 2 across a box 10 × 4, disk k carrying
/// `force(k)`.
fn chain(force: impl Fn(usize) -> f64) -> Frame {
    let tuples: Vec<(f64, f64, f64)> = (0..10).map(|k| (0.5 + k as f64, 2.0, force(k))).collect();
    let contacts: Vec<(usize, usize)> = (0..9).map(|k| (k, k + 1)).collect();
    let domain = Domain {
        x0: 0.0,
        y0: 0.0,
        x1: 10.0,
        y1: 4.0,
    };
    frame_of(&tuples, &contacts, domain)
}

/// A chain of 10 unit disks across a box 10 wide: its end disks lie at both side walls, but
/// only the left one presses on its wall. By the wall rule the chain touches the left side only
/// and does not percolate; by the tolerance it spans; a frame without walls falls back to the
/// tolerance; in a cut into 2 the wall rule holds on the outer sides only.
#[test]
fn wall_contacts_decide_which_sides_a_cluster_touches() {
    use photonet::analysis::network::side;
    use photonet::frame::{Wall, WallContacts};
    let mut frame = chain(|_| 1.0);
    let levels = Levels::default();
    let spans = |net: &Network| sweep::sweep(net, &levels, SpanRule::X)[0].spanning;

    let no_walls = Network::from_frame(&frame, SideRule::DEFAULT).unwrap();
    assert!(!no_walls.sides_from_walls);
    assert_eq!(
        spans(&no_walls),
        1,
        "without walls.csv the tolerance decides"
    );

    frame.walls = Some(WallContacts {
        particle: vec![0],
        wall: vec![Wall::Left],
        normal: vec![1.0],
        tangential: vec![0.0],
        extra: Vec::new(),
    });
    let by_walls = Network::from_frame(&frame, SideRule::DEFAULT).unwrap();
    assert!(by_walls.sides_from_walls);
    assert_eq!(by_walls.sides[0], side::LEFT);
    assert_eq!(
        by_walls.sides[9], 0,
        "near the right wall but not pressing on it"
    );
    assert_eq!(spans(&by_walls), 0);
    let by_tolerance = Network::from_frame(&frame, SideRule::tolerance(1.5)).unwrap();
    assert_eq!(spans(&by_tolerance), 1);

    // Cut in 2 at x = 5: the left part's left side is a wall, its right side a cut.
    let parts = subdomain::split(&frame, 2, SideRule::DEFAULT)
        .unwrap()
        .systems;
    let lower_left = &parts[0];
    assert_eq!(lower_left.len(), 5);
    assert_eq!(
        lower_left.sides[0] & side::LEFT,
        side::LEFT,
        "presses on the wall"
    );
    assert_eq!(
        lower_left.sides[4] & side::RIGHT,
        side::RIGHT,
        "within the tolerance of the cut"
    );
    assert_eq!(spans(lower_left), 1);
    let lower_right = &parts[1];
    assert_eq!(
        lower_right.sides[4] & side::RIGHT,
        0,
        "the wall rule on the outer side"
    );
    assert_eq!(spans(lower_right), 0);
}

/// A chain whose right half carries no force: cut into 2, the right part is left out and
/// counted, the left one analysed; cut into 4 along x, two parts are left out.
#[test]
fn a_part_without_force_is_left_out_and_counted() {
    let frame = chain(|k| if k < 5 { 1.0 } else { 0.0 });
    let halves = subdomain::split(&frame, 2, SideRule::DEFAULT).unwrap();
    assert_eq!(halves.without_force, 1);
    assert_eq!(halves.systems.len(), 1);
    assert_eq!(halves.systems[0].len(), 5);
    let quarters = subdomain::split(&frame, 4, SideRule::DEFAULT).unwrap();
    assert_eq!(quarters.without_force + quarters.systems.len(), 4);
    assert!(quarters.without_force >= 2);
}
