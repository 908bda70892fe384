//! Charts (PNG, plotters): edge-length histograms of the initial, relaxed and final meshes (the
//! paper's Fig. 5), kink-angle and deviation distributions of a run, and from a sweep the panel
//! types against tolerance per variation (Figs. 13–14) and the deviation per variation.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::atomic::WriteError;
use super::palette::type_colour;
use super::png::{render_png, rgb};
use crate::pipeline::{CongruenceRow, RunResult, SweepRow};

const SIZE: (u32, u32) = (1000, 700);
const BINS: usize = 40;

/// One histogram series: a name, a colour and the sample.
struct Series<'a> {
    name: &'a str,
    colour: RGBColor,
    values: &'a [f64],
}

fn counts(values: &[f64], lo: f64, hi: f64) -> Vec<u32> {
    let mut c = vec![0u32; BINS];
    let w = (hi - lo) / BINS as f64;
    for v in values {
        let k = if w > 0.0 { (((v - lo) / w) as usize).min(BINS - 1) } else { 0 };
        c[k] += 1;
    }
    c
}

/// Stacked histograms (one panel per series) sharing the x range.
fn histograms(path: &Path, title: &str, x_label: &str, series: &[Series<'_>]) -> Result<(), WriteError> {
    let all = series.iter().flat_map(|s| s.values.iter().copied());
    let (mut lo, mut hi) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    if hi <= lo {
        hi = lo + 1.0;
    }
    render_png(path, SIZE, |root| {
        let e = |e: DrawingAreaErrorKind<_>| e.to_string();
        let (top, rest) = root.split_vertically(50);
        top.draw(&Text::new(title.to_string(), (20, 14), ("sans-serif", 24).into_font().color(&BLACK))).map_err(e)?;
        let areas = rest.split_evenly((series.len(), 1));
        for (s, area) in series.iter().zip(areas.iter()) {
            let c = counts(s.values, lo, hi);
            let ymax = c.iter().copied().max().unwrap_or(1).max(1);
            let mut chart = ChartBuilder::on(area)
                .margin(8)
                .x_label_area_size(36)
                .y_label_area_size(60)
                .caption(format!("{} ({} values)", s.name, s.values.len()), ("sans-serif", 18))
                .build_cartesian_2d(lo..hi, 0u32..ymax + ymax / 10 + 1)
                .map_err(e)?;
            chart.configure_mesh().x_desc(x_label).y_desc("count").label_style(("sans-serif", 14)).draw().map_err(e)?;
            let w = (hi - lo) / BINS as f64;
            chart
                .draw_series(c.iter().enumerate().map(|(k, n)| {
                    let x0 = lo + k as f64 * w;
                    Rectangle::new([(x0, 0), (x0 + w, *n)], s.colour.filled())
                }))
                .map_err(e)?;
        }
        Ok(())
    })
}

/// Writes `chart_edge_lengths.png`, `chart_kink.png` and `chart_deviation.png` for a run.
///
/// # Errors
/// [`WriteError`] naming the chart that failed.
pub fn write_run_charts(result: &RunResult, dir: &Path) -> Result<Vec<PathBuf>, WriteError> {
    let topo = result.layout.mesh.topology();
    let initial = topo.edge_lengths(&result.initial);
    let relaxed = topo.edge_lengths(&result.relaxed);
    let released = topo.edge_lengths(&result.layout.mesh);
    let blue = RGBColor(60, 110, 200);
    let green = RGBColor(60, 160, 90);
    let red = RGBColor(200, 80, 60);
    // what moved the panels: the paper's release, or the congruence solve
    let stage = if result.report.release.is_some() { "release" } else { "congruence solve" };
    let (after, before) = (format!("after the {stage}"), format!("before the {stage} (on the surface)"));
    let mut written = Vec::new();
    let p = dir.join("chart_edge_lengths.png");
    histograms(
        &p,
        &format!("Edge lengths: initial, relaxed, after the {stage}"),
        "edge length (mm)",
        &[
            Series { name: "initial tessellation", colour: blue, values: &initial },
            Series { name: "after relaxation", colour: green, values: &relaxed },
            Series { name: &after, colour: red, values: &released },
        ],
    )?;
    written.push(p);
    let kink_before = crate::analysis::kink_angles_deg(&result.relaxed, &topo);
    let kink_after = crate::analysis::kink_angles_deg(&result.layout.mesh, &topo);
    let p = dir.join("chart_kink.png");
    histograms(
        &p,
        "Kink angle between neighbouring panels",
        "kink angle (deg)",
        &[
            Series { name: &before, colour: blue, values: &kink_before },
            Series { name: &after, colour: red, values: &kink_after },
        ],
    )?;
    written.push(p);
    let p = dir.join("chart_deviation.png");
    histograms(
        &p,
        "Deviation of the nodes from the design surface",
        "deviation (mm)",
        &[Series { name: &after, colour: red, values: &result.node_deviation_mm }],
    )?;
    written.push(p);
    Ok(written)
}

/// Writes `chart_sweep_types.png` (panel types against tolerance, one line per variation count) and
/// `chart_sweep_deviation.png` (mean and max deviation per variation count).
///
/// # Errors
/// [`WriteError`] naming the chart that failed.
pub fn write_sweep_charts(rows: &[SweepRow], dir: &Path) -> Result<Vec<PathBuf>, WriteError> {
    let mut variations: Vec<usize> = rows.iter().map(|r| r.variations).collect();
    variations.sort_unstable();
    variations.dedup();
    let tol_max = rows.iter().map(|r| r.tolerance_mm).fold(0.0, f64::max).max(1e-9);
    let types_max = rows.iter().map(|r| r.panel_types.max(r.panel_types_before)).max().unwrap_or(1).max(1);
    let p = dir.join("chart_sweep_types.png");
    render_png(&p, SIZE, |root| {
        let e = |e: DrawingAreaErrorKind<_>| e.to_string();
        let mut chart = ChartBuilder::on(root)
            .margin(20)
            .caption("Panel types against tolerance", ("sans-serif", 26))
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..tol_max * 1.05, 0usize..types_max + types_max / 10 + 1)
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc("tolerance (mm)")
            .y_desc("panel types")
            .label_style(("sans-serif", 16))
            .draw()
            .map_err(e)?;
        let mut before: Vec<(f64, usize)> = rows
            .iter()
            .filter(|r| r.variations == variations[0])
            .map(|r| (r.tolerance_mm, r.panel_types_before))
            .collect();
        before.sort_by(|a, b| a.0.total_cmp(&b.0));
        chart
            .draw_series(LineSeries::new(before, BLACK.stroke_width(2)))
            .map_err(e)?
            .label("before (initial tessellation)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
        for (k, n) in variations.iter().enumerate() {
            let colour = rgb(type_colour(k));
            let mut pts: Vec<(f64, usize)> =
                rows.iter().filter(|r| r.variations == *n).map(|r| (r.tolerance_mm, r.panel_types)).collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            chart
                .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(3)))
                .map_err(e)?
                .label(format!("N = {n}"))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(3)));
            chart.draw_series(pts.iter().map(|p| Circle::new(*p, 4, colour.filled()))).map_err(e)?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font(("sans-serif", 16))
            .draw()
            .map_err(e)?;
        Ok(())
    })?;
    let mut written = vec![p];
    let p = dir.join("chart_sweep_deviation.png");
    let dev_max = rows.iter().map(|r| r.deviation_max_mm).fold(0.0, f64::max).max(1e-9);
    let n_lo = *variations.first().unwrap_or(&0) as f64 - 1.0;
    let n_hi = *variations.last().unwrap_or(&1) as f64 + 1.0;
    render_png(&p, SIZE, |root| {
        let e = |e: DrawingAreaErrorKind<_>| e.to_string();
        let mut chart = ChartBuilder::on(root)
            .margin(20)
            .caption("Deviation from the design surface per variation count", ("sans-serif", 26))
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(n_lo..n_hi, 0.0..dev_max * 1.1)
            .map_err(e)?;
        // the variation counts are whole numbers: a label at each whole number, none between
        let whole = |x: &f64| if (x - x.round()).abs() < 1e-9 { format!("{x:.0}") } else { String::new() };
        chart
            .configure_mesh()
            .x_desc("variations N")
            .y_desc("deviation (mm)")
            .x_labels((n_hi - n_lo) as usize + 1)
            .x_label_formatter(&whole)
            .label_style(("sans-serif", 16))
            .draw()
            .map_err(e)?;
        let per_n = |f: &dyn Fn(&SweepRow) -> f64| -> Vec<(f64, f64)> {
            variations
                .iter()
                .filter_map(|n| rows.iter().find(|r| r.variations == *n).map(|r| (*n as f64, f(r))))
                .collect()
        };
        let red = RGBColor(200, 80, 60);
        let blue = RGBColor(60, 110, 200);
        for (name, colour, pts) in
            [("max", red, per_n(&|r| r.deviation_max_mm)), ("mean", blue, per_n(&|r| r.deviation_mean_mm))]
        {
            chart
                .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(3)))
                .map_err(e)?
                .label(name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(3)));
            chart.draw_series(pts.iter().map(|p| Circle::new(*p, 5, colour.filled()))).map_err(e)?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font(("sans-serif", 16))
            .draw()
            .map_err(e)?;
        Ok(())
    })?;
    written.push(p);
    Ok(written)
}

/// Writes `chart_sweep_congruence.png`: panel types against the deviation budget, one line per
/// tolerance, with the initial tessellation's types at each tolerance as a dashed reference.
///
/// # Errors
/// [`WriteError`] naming the chart.
pub fn write_congruence_sweep_chart(rows: &[CongruenceRow], dir: &Path) -> Result<PathBuf, WriteError> {
    let mut tolerances: Vec<f64> = rows.iter().map(|r| r.tolerance_mm).collect();
    tolerances.sort_by(f64::total_cmp);
    tolerances.dedup();
    let b_max = rows.iter().map(|r| r.max_deviation_budget_mm).fold(0.0, f64::max).max(1e-9);
    let types_max = rows.iter().map(|r| r.panel_types.max(r.panel_types_before)).max().unwrap_or(1).max(1);
    let p = dir.join("chart_sweep_congruence.png");
    render_png(&p, SIZE, |root| {
        let e = |e: DrawingAreaErrorKind<_>| e.to_string();
        let mut chart = ChartBuilder::on(root)
            .margin(20)
            .caption("Congruence: panel types against the deviation budget", ("sans-serif", 26))
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..b_max * 1.05, 0usize..types_max + types_max / 10 + 1)
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc("deviation budget (mm)")
            .y_desc("panel types")
            .label_style(("sans-serif", 16))
            .draw()
            .map_err(e)?;
        for (k, tol) in tolerances.iter().enumerate() {
            let colour = rgb(type_colour(k));
            let mut pts: Vec<(f64, usize)> = rows
                .iter()
                .filter(|r| r.tolerance_mm == *tol)
                .map(|r| (r.max_deviation_budget_mm, r.panel_types))
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let before = rows.iter().find(|r| r.tolerance_mm == *tol).map_or(0, |r| r.panel_types_before);
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(0.0, before), (b_max * 1.05, before)],
                    8,
                    6,
                    colour.stroke_width(1),
                ))
                .map_err(e)?;
            chart
                .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(3)))
                .map_err(e)?
                .label(format!("tolerance {tol} mm (dashed: initial tessellation)"))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(3)));
            chart.draw_series(pts.iter().map(|p| Circle::new(*p, 4, colour.filled()))).map_err(e)?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font(("sans-serif", 16))
            .draw()
            .map_err(e)?;
        Ok(())
    })?;
    Ok(p)
}
