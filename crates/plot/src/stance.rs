//! Figures of one stance: its stability polygon (contacts projected on the ground plane, inner
//! and outer polygons, support points), a morph (the paper's Fig. 2) and the κ-γ relation of a
//! contact (Fig. 4).

use plotters::prelude::*;

use crate::chart::{arrow, closed, equal_axes, world_chart, PALETTE};
use crate::PlotError;

/// Renders the polygon of `stance` as SVG text.
///
/// # Errors
/// [`PlotError::Draw`] if the SVG backend fails.
pub fn polygon_svg(
    stance: &geom::Stance,
    poly: &polygon::StabilityPolygon,
) -> Result<String, PlotError> {
    let mut pts: Vec<(f64, f64)> = poly
        .outer_vertices
        .iter()
        .chain(&poly.vertices)
        .map(|p| (p.x, p.y))
        .collect();
    for c in &stance.contacts {
        pts.extend(c.points.iter().map(|p| (p.x, p.y)));
    }
    let (left, bottom, top, right) = (70u32, 50u32, 40u32, 170u32);
    let plot_w = 640u32;
    let (xr, yr, plot_h) = equal_axes(&pts, plot_w);
    let size = (plot_w + left + right, plot_h + top + bottom);

    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE)?;
        let area = root.margin(0, 0, 0, right);
        let title = format!(
            "{}: inner {:.4} m², outer {:.4} m², {} SOCPs",
            stance.name, poly.area, poly.outer_area, poly.solves
        );
        let mut chart = world_chart(&area, title, (xr, yr), (left, bottom))?;

        let outer = closed(&poly.outer_vertices);
        chart.draw_series(std::iter::once(Polygon::new(
            outer.clone(),
            RGBColor(200, 200, 200).mix(0.35).filled(),
        )))?;
        chart.draw_series(LineSeries::new(
            outer,
            RGBColor(120, 120, 120).stroke_width(1),
        ))?;
        let inner = closed(&poly.vertices);
        if poly.vertices.len() >= 3 {
            chart.draw_series(std::iter::once(Polygon::new(
                inner.clone(),
                RGBColor(31, 119, 180).mix(0.25).filled(),
            )))?;
        }
        chart.draw_series(LineSeries::new(
            inner,
            RGBColor(31, 119, 180).stroke_width(2),
        ))?;
        chart.draw_series(
            poly.supports
                .iter()
                .map(|s| Circle::new((s.point.x, s.point.y), 2, BLACK.filled())),
        )?;
        for (i, c) in stance.contacts.iter().enumerate() {
            let color = PALETTE[(i + 1) % PALETTE.len()];
            chart.draw_series(
                c.points
                    .iter()
                    .map(|p| TriangleMarker::new((p.x, p.y), 5, color.filled())),
            )?;
        }
        // Legend in the right margin, in pixels of the whole picture.
        #[allow(clippy::cast_possible_wrap)]
        let x = (left + plot_w + 30) as i32;
        let font = ("sans-serif", 12).into_font();
        let mut y = 50;
        let entry =
            |label: String, y: i32| root.draw(&Text::new(label, (x + 16, y - 6), font.clone()));
        root.draw(&Rectangle::new(
            [(x, y - 5), (x + 10, y + 5)],
            RGBColor(200, 200, 200).filled(),
        ))?;
        entry("outer approximation".into(), y)?;
        y += 20;
        root.draw(&Rectangle::new(
            [(x, y - 5), (x + 10, y + 5)],
            RGBColor(31, 119, 180).mix(0.4).filled(),
        ))?;
        entry("stability polygon".into(), y)?;
        y += 20;
        root.draw(&Circle::new((x + 5, y), 2, BLACK.filled()))?;
        entry("support points".into(), y)?;
        for (i, c) in stance.contacts.iter().enumerate() {
            y += 20;
            let color = PALETTE[(i + 1) % PALETTE.len()];
            root.draw(&TriangleMarker::new((x + 5, y), 5, color.filled()))?;
            entry(format!("{} (z {:.2} m)", c.name, c.centroid().z), y)?;
        }
        root.present()?;
    }
    Ok(svg)
}

/// The paper's Fig. 2: start polygon (blue), target (red), interpolates at several κ (grey), the
/// motion of each point (green arrows) and the inward edge normals at `kappa` (black arrows).
///
/// # Errors
/// [`PlotError::Draw`] if the SVG backend fails; [`PlotError::Morph`] if the morph cannot be evaluated at κ.
pub fn morph_svg(m: &morph::Morph, kappa: f64) -> Result<String, PlotError> {
    let pts: Vec<(f64, f64)> = m
        .start_points()
        .iter()
        .chain(m.target_points())
        .map(|p| (p.x, p.y))
        .collect();
    let (left, bottom, top, right) = (70u32, 50u32, 40u32, 20u32);
    let plot_w = 640u32;
    let (xr, yr, plot_h) = equal_axes(&pts, plot_w);
    let span = (xr.1 - xr.0).max(yr.1 - yr.0);
    let mut svg = String::new();
    {
        let root =
            SVGBackend::with_string(&mut svg, (plot_w + left + right, plot_h + top + bottom))
                .into_drawing_area();
        root.fill(&WHITE)?;
        let title = format!(
            "morph: {} correspondences, cost {:.3} m, normals at kappa = {kappa}",
            m.len(),
            m.cost()
        );
        let mut chart = world_chart(&root, title, (xr, yr), (left, bottom))?;
        for i in 1..10 {
            let k = f64::from(i) / 10.0;
            let p = m.at(k)?;
            chart.draw_series(LineSeries::new(
                closed(p.vertices()),
                RGBColor(150, 150, 150).stroke_width(1),
            ))?;
        }
        chart.draw_series(LineSeries::new(
            closed(m.start().vertices()),
            RGBColor(31, 119, 180).stroke_width(3),
        ))?;
        chart.draw_series(LineSeries::new(
            closed(m.target().vertices()),
            RGBColor(214, 39, 40).stroke_width(3),
        ))?;
        let head = 0.02 * span;
        for (a, b) in m.start_points().iter().zip(m.target_points()) {
            chart.draw_series(LineSeries::new(
                arrow((a.x, a.y), (b.x, b.y), head),
                RGBColor(44, 160, 44).stroke_width(1),
            ))?;
        }
        let mut frame = morph::Frame::new(m);
        m.evaluate(kappa, 0.0, 0.0, &m.start().centroid(), &mut frame)?;
        for e in &frame.edges {
            let mid = (e.start[0] + e.end[0]) * 0.5;
            let tip = mid + e.unit_normal[0] * (0.06 * span);
            chart.draw_series(LineSeries::new(
                arrow((mid.x, mid.y), (tip.x, tip.y), head * 0.7),
                BLACK.stroke_width(1),
            ))?;
        }
        chart.draw_series(LineSeries::new(
            closed(
                &frame
                    .hull
                    .iter()
                    .map(|&i| frame.points[i])
                    .collect::<Vec<_>>(),
            ),
            BLACK.stroke_width(2),
        ))?;
        root.present()?;
    }
    Ok(svg)
}

/// The paper's Fig. 4: κ against γ, with the line κ = 1 − γ dashed.
///
/// # Errors
/// [`PlotError::Draw`] if the SVG backend fails.
pub fn kappa_gamma_svg(
    name: &str,
    contact: &str,
    t: &transition::KappaGamma,
) -> Result<String, PlotError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (640, 480)).into_drawing_area();
        root.fill(&WHITE)?;
        let gmax = t.rows.iter().map(|r| r.gamma).fold(1.0, f64::max);
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("{name}: kappa against gamma for {contact}"),
                ("sans-serif", 16),
            )
            .margin(20)
            .x_label_area_size(45)
            .y_label_area_size(55)
            .build_cartesian_2d(0.0..gmax, 0.0..1.05)?;
        chart
            .configure_mesh()
            .x_desc("gamma (force limit / m g)")
            .y_desc("kappa")
            .draw()?;
        chart.draw_series(DashedLineSeries::new(
            vec![(0.0, 1.0), (1.0_f64.min(gmax), 1.0 - 1.0_f64.min(gmax))],
            6,
            4,
            BLACK.into(),
        ))?;
        let pts: Vec<(f64, f64)> = t.rows.iter().map(|r| (r.gamma, r.kappa)).collect();
        chart.draw_series(LineSeries::new(
            pts.clone(),
            RGBColor(31, 119, 180).stroke_width(2),
        ))?;
        chart.draw_series(
            pts.iter()
                .map(|p| Circle::new(*p, 3, RGBColor(31, 119, 180).filled())),
        )?;
        root.present()?;
    }
    Ok(svg)
}
