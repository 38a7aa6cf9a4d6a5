//! A simulation run: the paper's Fig. 10 (normal forces and κ over time) and Fig. 6 (the CoM path
//! in the morphing polygons).

use plotters::prelude::*;

use crate::chart::{closed, equal_axes, world_chart, PALETTE};
use crate::PlotError;

/// Fig. 10 and Fig. 6 of a simulation run: the normal force of every contact over time (measured
/// solid, commanded dashed-light) with κ below, and the CoM path (simulated) over the polygons at
/// the start and end of every phase; then, as the paper's Fig. 7 and 9, a strip of side views of
/// the robot (`snapshots`, from [`scenario::snapshots`]; none: no strip), one scale for all.
///
/// # Errors
/// [`PlotError::Draw`] if the SVG backend fails.
pub fn run_svg(run: &scenario::Run, snapshots: &[scenario::Snapshot]) -> Result<String, PlotError> {
    let mut out = String::new();
    {
        let strip = if snapshots.is_empty() { 0 } else { 280 };
        let root = SVGBackend::with_string(&mut out, (1100, 900 + strip)).into_drawing_area();
        root.fill(&WHITE)?;
        let (rest, strip_area) = root.split_vertically(900);
        if !snapshots.is_empty() {
            draw_snapshots(&strip_area, snapshots)?;
        }
        let (top, bottom) = rest.split_vertically(560);
        let (forces_area, kappa_area) = top.split_vertically(380);
        let t_end = run.samples.last().map_or(1.0, |s| s.t).max(1e-3);
        // At most about 1500 points a line (the SVG stays small; a 5 ms period is finer than a pixel).
        let stride = run.samples.len().div_ceil(1500).max(1);
        let every = || run.samples.iter().step_by(stride);
        let f_max = run
            .samples
            .iter()
            .flat_map(|s| s.measured.iter().chain(&s.commanded))
            .fold(10.0_f64, |a, b| a.max(*b))
            * 1.05;
        let mut chart = ChartBuilder::on(&forces_area)
            .caption(
                format!("{}: contact normal forces (Fig. 10)", run.name),
                ("sans-serif", 16),
            )
            .margin_right(20)
            .x_label_area_size(30)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..t_end, 0.0..f_max)?;
        chart
            .configure_mesh()
            .y_desc("normal force (N)")
            .light_line_style(WHITE.mix(0.0))
            .draw()?;
        for (i, name) in run.contacts.iter().enumerate() {
            let c = PALETTE[i % PALETTE.len()];
            chart
                .draw_series(LineSeries::new(
                    every().map(|s| (s.t, s.measured[i].max(0.0))),
                    c.stroke_width(2),
                ))?
                .label(format!("{name} (simulated)"))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
            chart
                .draw_series(LineSeries::new(
                    every().map(|s| (s.t, s.commanded[i].max(0.0))),
                    c.mix(0.4).stroke_width(1),
                ))?
                .label(format!("{name} (controller)"))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.mix(0.4).stroke_width(1))
                });
        }
        for &t in &run.phase_starts {
            chart.draw_series(LineSeries::new(vec![(t, 0.0), (t, f_max)], BLACK.mix(0.2)))?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK.mix(0.3))
            .draw()?;
        let mut kc = ChartBuilder::on(&kappa_area)
            .margin_right(20)
            .x_label_area_size(35)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..t_end, 0.0..1.05)?;
        kc.configure_mesh()
            .x_desc("time (s)")
            .y_desc("kappa")
            .light_line_style(WHITE.mix(0.0))
            .draw()?;
        kc.draw_series(LineSeries::new(
            every().map(|s| (s.t, s.kappa)),
            BLACK.stroke_width(2),
        ))?;

        // Fig. 6: the CoM path inside the polygons.
        let mut pts: Vec<(f64, f64)> = run
            .samples
            .iter()
            .flat_map(|s| s.polygon.iter().map(|p| (p[0], p[1])))
            .collect();
        pts.extend(run.samples.iter().map(|s| (s.com[0], s.com[1])));
        let (xr, yr, _) = equal_axes(&pts, 1000);
        let mut pc = world_chart(
            &bottom,
            format!("{}: CoM path in the morphing polygons (Fig. 6)", run.name),
            (xr, yr),
            (60, 35),
        )?;
        let mut last_phase = usize::MAX;
        for (k, s) in run.samples.iter().enumerate() {
            let next_phase = run.samples.get(k + 1).map_or(usize::MAX, |n| n.phase);
            if s.phase != last_phase || next_phase != s.phase {
                let c = PALETTE[s.phase % PALETTE.len()];
                let poly: Vec<geom::Point2<f64>> = s
                    .polygon
                    .iter()
                    .map(|p| geom::Point2::new(p[0], p[1]))
                    .collect();
                pc.draw_series(LineSeries::new(closed(&poly), c.mix(0.7).stroke_width(1)))?;
            }
            last_phase = s.phase;
        }
        pc.draw_series(LineSeries::new(
            every().map(|s| (s.com[0], s.com[1])),
            BLACK.stroke_width(2),
        ))?
        .label("CoM (simulated)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
        pc.configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK.mix(0.3))
            .draw()?;
        root.present()?;
    }
    Ok(out)
}

/// At most this many side views in the strip (evenly picked when there are more).
const MAX_SNAPSHOTS: usize = 12;
/// Height of a side view's caption (px).
const LABEL_H: u32 = 36;

/// The side views side by side, each centred on its robot, all at one scale (m per pixel).
fn draw_snapshots<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    snapshots: &[scenario::Snapshot],
) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    let n = snapshots.len().min(MAX_SNAPSHOTS);
    let picked: Vec<&scenario::Snapshot> = (0..n)
        .map(|i| &snapshots[i * (snapshots.len() - 1) / (n - 1).max(1)])
        .collect();
    let finite = |v: f64| v.is_finite();
    let span = |f: &dyn Fn(&[f64; 2]) -> f64, outlines: &[Vec<[f64; 2]>]| {
        outlines
            .iter()
            .flatten()
            .map(f)
            .filter(|v| finite(*v))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            })
    };
    // One scale: the tallest robot and the widest one set it.
    let mut z = (f64::INFINITY, f64::NEG_INFINITY);
    let mut width: f64 = 0.0;
    for s in &picked {
        let (z0, z1) = span(&|p| p[1], &s.robot);
        let (x0, x1) = span(&|p| p[0], &s.robot);
        z = (z.0.min(z0), z.1.max(z1));
        width = width.max(x1 - x0);
    }
    if !(z.1 > z.0 && width.is_finite()) {
        return Ok(());
    }
    let margin = 0.1 * (z.1 - z.0);
    let (z0, z1) = (z.0 - margin, z.1 + margin);
    let (w, h) = area.dim_in_pixel();
    let cell_w = f64::from(w) / n as f64;
    let label_h = f64::from(LABEL_H);
    // m per pixel, the same for every view and both axes.
    let scale = ((z1 - z0) / (f64::from(h) - label_h)).max((width + 2.0 * margin) / cell_w);
    let half_x = 0.5 * cell_w * scale;
    let cells = area.split_evenly((1, n));
    for (cell, s) in cells.iter().zip(&picked) {
        let (x0, x1) = span(&|p| p[0], &s.robot);
        let cx = 0.5 * (x0 + x1);
        let (top, view) = cell.split_vertically(LABEL_H);
        top.draw(&Text::new(
            format!("t = {:.2} s", s.t),
            (6, 2),
            ("sans-serif", 13).into_font(),
        ))?;
        let label: String = s.label.chars().take(28).collect();
        top.draw(&Text::new(label, (6, 18), ("sans-serif", 12).into_font()))?;
        let z_top = z0 + (f64::from(h) - label_h) * scale;
        let mut chart =
            ChartBuilder::on(&view).build_cartesian_2d(cx - half_x..cx + half_x, z0..z_top)?;
        let clip = |o: &Vec<[f64; 2]>| -> Vec<(f64, f64)> {
            o.iter()
                .map(|p| (p[0].clamp(cx - half_x, cx + half_x), p[1].clamp(z0, z_top)))
                .collect()
        };
        for o in &s.environment {
            chart.draw_series(std::iter::once(Polygon::new(
                clip(o),
                RGBColor(160, 140, 115).mix(0.5).filled(),
            )))?;
        }
        for o in &s.robot {
            chart.draw_series(std::iter::once(Polygon::new(
                clip(o),
                RGBColor(70, 90, 130).mix(0.55).filled(),
            )))?;
        }
    }
    Ok(())
}
