//! PNG figures of an analysis [`Report`], drawn with `plotters`: S(F̄) and P(F̄), the φ fit, the
//! collapse, the err landscape, n_s at f_p, the box-counting fit, g(r) and g_f(r); and the study's exponents and pressure against ρ.

mod network;
mod study;

pub use network::draw_network;
pub use study::draw_study;

use crate::analysis::Report;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::colors::colormaps::{ColorMap, ViridisRGB};
use std::path::Path;

/// A figure could not be drawn or saved.
#[derive(Debug, thiserror::Error)]
#[error("figure {file}: {message}")]
pub struct PlotError {
    pub(crate) file: String,
    pub(crate) message: String,
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
type Drawn = Result<(), Box<dyn std::error::Error>>;

const FONT: &str = "sans-serif";
// The figure font has no combining macron or angle brackets, so labels spell F̄ and ⟨F⟩ in ASCII.
const THRESHOLD_AXIS: &str = "force threshold F (units of the mean force <F>)";

/// Colour of the `k`-th of `n` series (small to large: blue to red).
fn series_colour(k: usize, n: usize) -> RGBColor {
    let t = if n <= 1 {
        0.0
    } else {
        k as f64 / (n - 1) as f64
    };
    viridis(0.9 * t)
}

/// The viridis colour map at `t` ∈ [0, 1] (plotters' eight-stop table, linearly interpolated).
fn viridis(t: f64) -> RGBColor {
    ViridisRGB.get_color(t.clamp(0.0, 1.0) as f32)
}

/// `(min, max)` of the finite values, padded so that the range is never empty.
fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if lo > hi {
        return (0.0, 1.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1.0)
    };
    (lo - pad, hi + pad)
}

/// Draws every figure the report supports into `dir`; returns the files written.
pub fn draw_all(report: &Report, dir: &Path) -> Result<Vec<String>, PlotError> {
    let mut written = Vec::new();
    let mut figure = |name: &str, size: (u32, u32), draw: &dyn Fn(&Area) -> Drawn| {
        let path = dir.join(name);
        let area = BitMapBackend::new(&path, size).into_drawing_area();
        let result = area
            .fill(&WHITE)
            .map_err(Into::into)
            .and_then(|_| draw(&area))
            .and_then(|_| area.present().map_err(Into::into));
        result.map_err(|e| PlotError {
            file: name.to_string(),
            message: e.to_string(),
        })?;
        written.push(name.to_string());
        Ok::<(), PlotError>(())
    };
    figure("s_curves.png", (1000, 450), &|a| s_curves(report, a))?;
    if report.phi.is_some() {
        figure("phi_fit.png", (600, 450), &|a| phi_fit(report, a))?;
    }
    if report.collapse.is_some() {
        figure("collapse.png", (600, 450), &|a| collapse(report, a))?;
        figure("err_landscape.png", (1100, 450), &|a| {
            err_landscape(report, a)
        })?;
    }
    if report.fisher.is_some() {
        figure("ns.png", (600, 450), &|a| ns(report, a))?;
    }
    if report.fractal.is_some() {
        figure("boxcount.png", (600, 450), &|a| boxcount(report, a))?;
    }
    if report.structure.is_some() {
        figure("structure.png", (1000, 400), &|a| structure(report, a))?;
    }
    Ok(written)
}

fn legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 14))
        .draw()
}

fn s_curves(report: &Report, area: &Area) -> Drawn {
    let levels = report.options.levels;
    let (left, right) = area.split_horizontally(500);
    let n = report.sizes.len();
    let s_hi = report
        .sizes
        .iter()
        .map(|s| s.curves.s_max)
        .fold(1.0, f64::max);
    // Show thresholds up to where every curve has died out (S below 1% of the highest peak, P = 0).
    let last_alive = report
        .sizes
        .iter()
        .flat_map(|s| {
            (0..levels.count)
                .rev()
                .find(|&k| s.curves.s[k] > 0.01 * s_hi || s.curves.p[k] > 0.0)
        })
        .max()
        .unwrap_or(levels.count - 1);
    let f_hi = (1.25 * levels.value(last_alive) + levels.step()).min(levels.max);
    let mut chart = ChartBuilder::on(&left)
        .caption("Mean cluster size S", (FONT, 20))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..f_hi, 0.0..1.05 * s_hi)?;
    chart
        .configure_mesh()
        .x_desc(THRESHOLD_AXIS)
        .y_desc("S (particles)")
        .draw()?;
    for (k, s) in report.sizes.iter().enumerate() {
        let colour = series_colour(k, n);
        chart
            .draw_series(LineSeries::new(
                (0..levels.count).map(|i| (levels.value(i), s.curves.s[i])),
                colour.stroke_width(2),
            ))?
            .label(format!(
                "{} (N = {:.0})",
                s.curves.label, s.curves.mean_contacts
            ))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
    }
    legend(&mut chart)?;
    let mut chart = ChartBuilder::on(&right)
        .caption("Percolation probability P", (FONT, 20))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..f_hi, 0.0..1.05)?;
    chart
        .configure_mesh()
        .x_desc(THRESHOLD_AXIS)
        .y_desc("P")
        .draw()?;
    for (k, s) in report.sizes.iter().enumerate() {
        let colour = series_colour(k, n);
        chart
            .draw_series(LineSeries::new(
                (0..levels.count).map(|i| (levels.value(i), s.curves.p[i])),
                colour.stroke_width(2),
            ))?
            .label(match s.curves.f_p {
                Some(f) => format!("{}: f_p = {f:.3}", s.curves.label),
                None => format!("{}: no f_p", s.curves.label),
            })
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
    }
    chart.draw_series(LineSeries::new([(0.0, 0.5), (f_hi, 0.5)], BLACK.mix(0.4)))?;
    legend(&mut chart)?;
    Ok(())
}

fn phi_fit(report: &Report, area: &Area) -> Drawn {
    let phi = report.phi.as_ref().ok_or("no φ fit")?;
    let pts: Vec<(f64, f64)> = report
        .sizes
        .iter()
        .map(|s| (s.curves.mean_contacts, s.curves.s_max))
        .collect();
    let (x0, x1) = bounds(pts.iter().map(|p| p.0));
    let (y0, y1) = bounds(pts.iter().map(|p| p.1));
    let (x0, x1) = (x0.max(pts[0].0 * 0.7), x1);
    let (y0, y1) = (y0.max(pts[0].1 * 0.5), y1 * 1.3);
    let title = match phi.ci95 {
        Some([lo, hi]) => format!("φ = {:.3}, 95% CI [{lo:.3}, {hi:.3}]", phi.phi),
        None => format!("φ = {:.3} (two sizes: no interval)", phi.phi),
    };
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 20))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?;
    chart
        .configure_mesh()
        .x_desc("N (particle–particle contacts)")
        .y_desc("S_max (particles)")
        .draw()?;
    let xs: Vec<f64> = (0..=50)
        .map(|k| (x0.ln() + (x1.ln() - x0.ln()) * k as f64 / 50.0).exp())
        .collect();
    let fit = phi.fit;
    let mean_ln_n = pts.iter().map(|p| p.0.ln()).sum::<f64>() / pts.len() as f64;
    let at = |slope: f64, x: f64| {
        (fit.intercept + fit.slope * mean_ln_n + slope * (x.ln() - mean_ln_n)).exp()
    };
    if let Some([lo, hi]) = phi.ci95 {
        let mut band: Vec<(f64, f64)> = xs.iter().map(|&x| (x, at(lo, x).max(at(hi, x)))).collect();
        band.extend(xs.iter().rev().map(|&x| (x, at(lo, x).min(at(hi, x)))));
        chart
            .draw_series(std::iter::once(Polygon::new(band, BLUE.mix(0.15))))?
            .label("95% band of the slope")
            .legend(|(x, y)| {
                Rectangle::new([(x, y - 5), (x + 20, y + 5)], BLUE.mix(0.15).filled())
            });
    }
    chart
        .draw_series(LineSeries::new(
            xs.iter().map(|&x| (x, at(fit.slope, x))),
            BLUE.stroke_width(2),
        ))?
        .label("least-squares fit")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
    chart
        .draw_series(pts.iter().map(|&p| Circle::new(p, 5, RED.filled())))?
        .label("peak of S per size")
        .legend(|(x, y)| Circle::new((x + 10, y), 5, RED.filled()));
    legend(&mut chart)?;
    Ok(())
}

fn collapse(report: &Report, area: &Area) -> Drawn {
    let c = report.collapse.as_ref().ok_or("no collapse")?;
    let phi = report.phi.ok_or("no φ")?.phi;
    let levels = report.options.levels;
    let n = report.sizes.len();
    let curves: Vec<Vec<(f64, f64)>> = report
        .sizes
        .iter()
        .map(|s| {
            let nn = s.curves.mean_contacts;
            (0..levels.count)
                .map(|k| {
                    (
                        (levels.value(k) - c.f_c) * nn.powf(1.0 / (2.0 * c.nu)),
                        s.curves.s[k] * nn.powf(-phi),
                    )
                })
                .collect()
        })
        .collect();
    let windows: Vec<(f64, f64)> = report
        .sizes
        .iter()
        .map(|s| {
            let (a, b) = crate::analysis::collapse::window(
                &s.curves.s,
                &levels,
                report.options.collapse.window_fraction,
            );
            let e = s.curves.mean_contacts.powf(1.0 / (2.0 * c.nu));
            ((a - c.f_c) * e, (b - c.f_c) * e)
        })
        .collect();
    let span = windows.iter().fold((f64::MAX, f64::MIN), |acc, w| {
        (acc.0.min(w.0), acc.1.max(w.1))
    });
    let width = span.1 - span.0;
    let (x0, x1) = (span.0 - 0.5 * width, span.1 + 0.5 * width);
    let y1 = curves
        .iter()
        .flatten()
        .filter(|p| p.0 >= x0 && p.0 <= x1)
        .map(|p| p.1)
        .fold(0.0, f64::max);
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!(
                "Collapse: f_c = {:.2}, ν = {:.2}, φ = {phi:.3}",
                c.f_c, c.nu
            ),
            (FONT, 20),
        )
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, 0.0..1.1 * y1.max(1e-9))?;
    chart
        .configure_mesh()
        .x_desc("x = (F − f_c) N^(1/(2ν)),  F the threshold in units of <F>")
        .y_desc("Ŝ = S N^(−φ)")
        .draw()?;
    for (k, (pts, s)) in curves.iter().zip(&report.sizes).enumerate() {
        let colour = series_colour(k, n);
        chart
            .draw_series(LineSeries::new(
                pts.iter().copied().filter(|p| p.0 >= x0 && p.0 <= x1),
                colour.stroke_width(2),
            ))?
            .label(s.curves.label.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
    }
    legend(&mut chart)?;
    Ok(())
}

fn err_landscape(report: &Report, area: &Area) -> Drawn {
    let c = report.collapse.as_ref().ok_or("no collapse")?;
    let (left, right) = area.split_horizontally(600);
    let finite: Vec<f64> = c
        .err
        .iter()
        .copied()
        .filter(|e| e.is_finite() && *e > 0.0)
        .collect();
    let (lo, hi) = bounds(finite.iter().map(|e| e.log10()));
    let (f0, f1) = (c.f_c_grid[0], *c.f_c_grid.last().ok_or("empty grid")?);
    let (n0, n1) = (c.nu_grid[0], *c.nu_grid.last().ok_or("empty grid")?);
    let mut chart = ChartBuilder::on(&left)
        .caption("log₁₀ err(f_c, ν)", (FONT, 20))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(f0..f1, n0..n1)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("f_c")
        .y_desc("ν")
        .draw()?;
    let step = c.nu_grid.len().div_ceil(300).max(1);
    let df = c.f_c_grid.get(1).map_or(0.01, |v| v - f0);
    let dn = c.nu_grid.get(1).map_or(0.01, |v| v - n0) * step as f64;
    let mut cells = Vec::new();
    for (i, &f) in c.f_c_grid.iter().enumerate() {
        for j in (0..c.nu_grid.len()).step_by(step) {
            let e = c.err[(i, j)];
            let colour = if e.is_finite() && e > 0.0 {
                viridis((e.log10() - lo) / (hi - lo))
            } else {
                RGBColor(220, 220, 220)
            };
            let nu = c.nu_grid[j];
            cells.push(Rectangle::new(
                [(f, nu), (f + df, nu + dn)],
                colour.filled(),
            ));
        }
    }
    chart.draw_series(cells)?;
    chart
        .draw_series(std::iter::once(Cross::new(
            (c.f_c, c.nu),
            8,
            RED.stroke_width(3),
        )))?
        .label(format!(
            "minimum err = {:.3} at ({:.2}, {:.2})",
            c.err_min, c.f_c, c.nu
        ))
        .legend(|(x, y)| Cross::new((x + 10, y), 6, RED.stroke_width(3)));
    legend(&mut chart)?;

    let profile: Vec<(f64, f64, f64)> = c
        .f_c_grid
        .iter()
        .zip(&c.profile)
        .filter(|(_, p)| p.0.is_finite())
        .map(|(&f, &(e, nu))| (f, e, nu))
        .collect();
    let (e0, e1) = bounds(profile.iter().map(|p| p.1));
    let mut chart = ChartBuilder::on(&right)
        .caption("min over ν of err, and its ν", (FONT, 20))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .right_y_label_area_size(50)
        .build_cartesian_2d(f0..f1, e0.max(0.0)..e1)?
        .set_secondary_coord(f0..f1, n0..n1);
    chart
        .configure_mesh()
        .x_desc("f_c")
        .y_desc("err_min(f_c)")
        .draw()?;
    chart
        .configure_secondary_axes()
        .y_desc("ν at the minimum")
        .draw()?;
    chart
        .draw_series(LineSeries::new(
            profile.iter().map(|p| (p.0, p.1)),
            RED.stroke_width(2),
        ))?
        .label("err_min")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(2)));
    chart
        .draw_secondary_series(LineSeries::new(
            profile.iter().map(|p| (p.0, p.2)),
            GREEN.stroke_width(2),
        ))?
        .label("ν (right axis)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], GREEN.stroke_width(2)));
    legend(&mut chart)?;
    Ok(())
}

fn ns(report: &Report, area: &Area) -> Drawn {
    let f = report.fisher.as_ref().ok_or("no τ")?;
    let largest = report.sizes.last().ok_or("no sizes")?;
    let systems = largest.curves.frames as f64;
    let raw: Vec<(f64, f64)> = largest
        .ns
        .iter()
        .map(|(&s, &n)| (s as f64, n as f64 / systems))
        .collect();
    let (x0, x1) = (0.8, raw.iter().map(|p| p.0).fold(2.0, f64::max) * 1.5);
    let y_lo = raw
        .iter()
        .chain(
            f.s.iter()
                .zip(&f.n_s)
                .map(|(a, b)| (*a, *b))
                .collect::<Vec<_>>()
                .iter(),
        )
        .map(|p| p.1)
        .fold(f64::MAX, f64::min);
    let y_hi = raw.iter().map(|p| p.1).fold(f64::MIN, f64::max);
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!(
                "n_s at f_p ({}): τ = {:.2}{}",
                largest.curves.label,
                f.tau,
                f.tau_se.map(|s| format!(" ± {s:.2}")).unwrap_or_default()
            ),
            (FONT, 20),
        )
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d((x0..x1).log_scale(), (y_lo * 0.5..y_hi * 2.0).log_scale())?;
    chart
        .configure_mesh()
        .x_desc("cluster size s (particles)")
        .y_desc("n_s (clusters per system)")
        .draw()?;
    chart
        .draw_series(
            raw.iter()
                .map(|&p| Circle::new(p, 2, BLUE.mix(0.4).filled())),
        )?
        .label("n_s")
        .legend(|(x, y)| Circle::new((x + 10, y), 3, BLUE.filled()));
    chart
        .draw_series(
            f.s.iter()
                .zip(&f.n_s)
                .map(|(&s, &n)| Circle::new((s, n), 5, RED.filled())),
        )?
        .label("logarithmic bins (fitted)")
        .legend(|(x, y)| Circle::new((x + 10, y), 5, RED.filled()));
    legend(&mut chart)?;
    Ok(())
}

fn boxcount(report: &Report, area: &Area) -> Drawn {
    let fr = report.fractal.as_ref().ok_or("no D_f")?;
    let bc = &fr.example;
    let (x0, x1) = (
        bc.eps[0] * 0.8,
        bc.eps.last().copied().unwrap_or(1.0) * 1.25,
    );
    let (y0, y1) = bounds(bc.count.iter().copied());
    let title = format!(
        "Box counting: D_f = {:.3}{} over {} systems",
        fr.summary.mean,
        fr.summary
            .se
            .map(|s| format!(" ± {s:.3}"))
            .unwrap_or_default(),
        fr.summary.n
    );
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 20))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(
            (x0..x1).log_scale(),
            ((y0.max(0.1) * 0.5)..(y1 * 2.0)).log_scale(),
        )?;
    chart
        .configure_mesh()
        .x_desc("box side ε (frame length unit)")
        .y_desc("N(ε) boxes")
        .draw()?;
    chart
        .draw_series(
            bc.eps
                .iter()
                .zip(&bc.count)
                .map(|(&e, &n)| Circle::new((e, n), 2, BLUE.filled())),
        )?
        .label("one system's percolating cluster")
        .legend(|(x, y)| Circle::new((x + 10, y), 3, BLUE.filled()));
    let fit = bc.fit;
    chart
        .draw_series(LineSeries::new(
            [bc.eps[0], *bc.eps.last().unwrap_or(&1.0)]
                .map(|e| (e, (fit.intercept + fit.slope * e.ln()).exp())),
            RED.stroke_width(2),
        ))?
        .label(format!("fit: slope −{:.3}", bc.dimension))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(2)));
    legend(&mut chart)?;
    Ok(())
}

fn structure(report: &Report, area: &Area) -> Drawn {
    let st = report.structure.as_ref().ok_or("no structure")?;
    let (left, right) = area.split_horizontally(500);
    let r_max = report.options.structure.r_max;
    let panels: [(&Area, &str, &str, &[f64]); 2] = [
        (&left, "Pair correlation g(r)", "g(r)", &st.g),
        (
            &right,
            "Force correlation g_f(r)",
            "g_f(r) (units of <F>²)",
            &st.g_f,
        ),
    ];
    for (panel, title, y_desc, values) in panels {
        let (y0, y1) = bounds(values.iter().copied());
        let mut chart = ChartBuilder::on(panel)
            .caption(format!("{title}, Q₆ = {:.3}", st.q6), (FONT, 20))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..r_max, y0..y1)?;
        chart
            .configure_mesh()
            .x_desc("r (mean diameters)")
            .y_desc(y_desc)
            .draw()?;
        chart.draw_series(LineSeries::new(
            st.r.iter()
                .zip(values)
                .filter(|p| p.1.is_finite())
                .map(|(&r, &v)| (r, v)),
            BLUE.stroke_width(2),
        ))?;
    }
    Ok(())
}
