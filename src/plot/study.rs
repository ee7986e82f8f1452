//! The study's figures across packing fractions: D_f and 1 + φ against ρ (the paper's Figs. 6
//! and 9), and the wall pressure P(ρ).

use super::{bounds, Area, Drawn, PlotError, FONT};
use crate::study::Row;
use plotters::prelude::*;
use std::path::Path;

/// Draws `exponents.png` and `pressure.png` for one system's rows into `dir`.
pub fn draw_study(system: &str, rows: &[Row], dir: &Path) -> Result<Vec<String>, PlotError> {
    let mut written = Vec::new();
    for (name, draw) in [
        (
            "exponents.png",
            exponents as fn(&str, &[Row], &Area) -> Drawn,
        ),
        ("pressure.png", pressure),
    ] {
        let path = dir.join(name);
        let area = BitMapBackend::new(&path, (700, 480)).into_drawing_area();
        area.fill(&WHITE)
            .map_err(Into::into)
            .and_then(|_| draw(system, rows, &area))
            .and_then(|_| area.present().map_err(Into::into))
            .map_err(|e| PlotError {
                file: name.to_string(),
                message: e.to_string(),
            })?;
        written.push(name.to_string());
    }
    Ok(written)
}

fn exponents(system: &str, rows: &[Row], area: &Area) -> Drawn {
    let d_f: Vec<(f64, f64, f64)> = rows
        .iter()
        .filter_map(|r| {
            let d = r.d_f?;
            let se = r.d_f_se.unwrap_or(0.0);
            Some((r.rho, d, 2.0 * se))
        })
        .collect();
    let one_plus_phi: Vec<(f64, f64, [f64; 2])> = rows
        .iter()
        .filter_map(|r| {
            let p = r.phi?;
            let [lo, hi] = r.phi_bootstrap_ci95.unwrap_or([p, p]);
            Some((r.rho + 0.0015, 1.0 + p, [1.0 + lo, 1.0 + hi]))
        })
        .collect();
    let (x0, x1) = bounds(rows.iter().map(|r| r.rho));
    let (x0, x1) = (x0 - 0.005, x1 + 0.005);
    let (y0, y1) = bounds(
        d_f.iter()
            .flat_map(|p| [p.1 - p.2, p.1 + p.2])
            .chain(one_plus_phi.iter().flat_map(|p| [p.2[0], p.2[1]]))
            .map(|v| v.clamp(1.0, 3.0)),
    );
    let mut chart = ChartBuilder::on(area)
        .caption(format!("{system}: D_f and 1 + φ against ρ"), (FONT, 20))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc("packing fraction ρ")
        .y_desc("exponent")
        .draw()?;
    let blue = RGBColor(31, 119, 180);
    let red = RGBColor(214, 39, 40);
    chart.draw_series(d_f.iter().map(|&(x, y, e)| {
        ErrorBar::new_vertical(x, (y - e).max(y0), y, (y + e).min(y1), blue.filled(), 6)
    }))?;
    chart
        .draw_series(
            d_f.iter()
                .map(|&(x, y, _)| Circle::new((x, y), 4, blue.filled())),
        )?
        .label("D_f (largest size, ± 2 s.e.)")
        .legend(move |(x, y)| Circle::new((x + 10, y), 4, blue.filled()));
    chart.draw_series(one_plus_phi.iter().map(|&(x, y, [lo, hi])| {
        ErrorBar::new_vertical(x, lo.max(y0), y, hi.min(y1), red.filled(), 6)
    }))?;
    chart
        .draw_series(
            one_plus_phi
                .iter()
                .map(|&(x, y, _)| Circle::new((x, y), 4, red.filled())),
        )?
        .label("1 + φ (bootstrap 95%)")
        .legend(move |(x, y)| Circle::new((x + 10, y), 4, red.filled()));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 14))
        .draw()?;
    Ok(())
}

fn pressure(system: &str, rows: &[Row], area: &Area) -> Drawn {
    let pts: Vec<(f64, f64, f64)> = rows
        .iter()
        .filter_map(|r| Some((r.rho, r.pressure?, 2.0 * r.pressure_se.unwrap_or(0.0))))
        .collect();
    let (x0, x1) = bounds(rows.iter().map(|r| r.rho));
    let (_, y1) = bounds(pts.iter().map(|p| p.1 + p.2));
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!("{system}: wall pressure P(ρ), largest size"),
            (FONT, 20),
        )
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(x0 - 0.005..x1 + 0.005, 0.0..y1.max(1e-9))?;
    chart
        .configure_mesh()
        .x_desc("packing fraction ρ")
        .y_desc("P (m g / d_ave)")
        .draw()?;
    let blue = RGBColor(31, 119, 180);
    chart.draw_series(pts.iter().map(|&(x, y, e)| {
        ErrorBar::new_vertical(x, (y - e).max(0.0), y, y + e, blue.filled(), 6)
    }))?;
    chart.draw_series(LineSeries::new(pts.iter().map(|p| (p.0, p.1)), blue))?;
    Ok(())
}
