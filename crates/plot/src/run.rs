//! A simulation run: the paper's Fig. 10 (normal forces and κ over time) and Fig. 6 (the CoM path
//! in the morphing polygons).

use plotters::prelude::*;

use crate::chart::{closed, equal_axes, world_chart, PALETTE};
use crate::PlotError;

/// Fig. 10 and Fig. 6 of a simulation run: the normal force of every contact over time (measured
/// solid, commanded dashed-light) with κ below, and the CoM path (simulated) over the polygons at
/// the start and end of every phase.
///
/// # Errors
/// [`PlotError::Draw`] if the SVG backend fails.
pub fn run_svg(run: &scenario::Run) -> Result<String, PlotError> {
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (1100, 900)).into_drawing_area();
        root.fill(&WHITE)?;
        let (top, bottom) = root.split_vertically(560);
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
