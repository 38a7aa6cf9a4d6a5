//! A stance library as small multiples: every stance's polygon and each transition's morph on
//! one scale.

use plotters::prelude::*;

use crate::chart::{closed, equal_axes, PALETTE};
use crate::PlotError;

/// Small multiples of a stance library: one panel per stance (its polygon filled, the polygons
/// without each contact in red, contact points as triangles) and one per transition (start,
/// target and the interpolates at κ = 0.25, 0.5, 0.75). One scale for every panel, equal axes.
///
/// # Errors
/// [`PlotError::Draw`] if the SVG backend fails; [`PlotError::Empty`] for a library without polygons.
pub fn library_svg(c: &library::Contents) -> Result<String, PlotError> {
    let mut pts: Vec<(f64, f64)> = c
        .polygons
        .iter()
        .flat_map(|p| p.polygon.vertices.iter().map(|v| (v[0], v[1])))
        .collect();
    for s in &c.stances {
        for ct in &s.stance.contacts {
            pts.extend(ct.points.iter().map(|p| (p[0], p[1])));
        }
    }
    if pts.is_empty() {
        return Err(PlotError::Empty("the library holds no polygon"));
    }
    let panel_w = 260u32;
    let (xr, yr, panel_plot_h) = equal_axes(&pts, panel_w - 50);
    let panel_h = panel_plot_h + 60;
    let transitions: Vec<&library::MorphMsg> =
        c.morphs.iter().filter(|m| m.kind == "transition").collect();
    let panels = c.stances.len() + transitions.len();
    let cols = 4usize.min(panels.max(1));
    let rows = panels.div_ceil(cols);
    #[allow(clippy::cast_possible_truncation)]
    let size = (panel_w * cols as u32, panel_h * rows as u32);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE)?;
        let areas = root.split_evenly((rows, cols));
        let mut k = 0;
        for s in &c.stances {
            let mut chart = ChartBuilder::on(&areas[k])
                .caption(format!("{} {}", s.index, s.stance.name), ("sans-serif", 12))
                .margin(6)
                .x_label_area_size(22)
                .y_label_area_size(32)
                .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
            chart
                .configure_mesh()
                .x_labels(4)
                .y_labels(4)
                .label_style(("sans-serif", 9))
                .light_line_style(WHITE.mix(0.0))
                .draw()?;
            for p in c.polygons.iter().filter(|p| p.stance == s.index) {
                let v: Vec<geom::Point2<f64>> = p
                    .polygon
                    .vertices
                    .iter()
                    .map(|v| geom::Point2::new(v[0], v[1]))
                    .collect();
                match p.kind.as_str() {
                    "stance" => {
                        chart.draw_series(std::iter::once(Polygon::new(
                            closed(&v),
                            RGBColor(31, 119, 180).mix(0.3).filled(),
                        )))?;
                        chart.draw_series(LineSeries::new(
                            closed(&v),
                            RGBColor(31, 119, 180).stroke_width(2),
                        ))?;
                    }
                    "without_contact" => {
                        chart.draw_series(LineSeries::new(
                            closed(&v),
                            RGBColor(214, 39, 40).stroke_width(1),
                        ))?;
                    }
                    _ => {}
                }
            }
            for (i, ct) in s.stance.contacts.iter().enumerate() {
                let color = PALETTE[(i + 1) % PALETTE.len()];
                chart.draw_series(
                    ct.points
                        .iter()
                        .map(|p| TriangleMarker::new((p[0], p[1]), 3, color.filled())),
                )?;
            }
            k += 1;
        }
        for m in transitions {
            let name = |i: usize| {
                c.stances
                    .iter()
                    .find(|s| s.index == i)
                    .map_or(String::new(), |s| s.stance.name.clone())
            };
            let mut chart = ChartBuilder::on(&areas[k])
                .caption(
                    format!("{} -> {}", name(m.stance), name(m.stance + 1)),
                    ("sans-serif", 11),
                )
                .margin(6)
                .x_label_area_size(22)
                .y_label_area_size(32)
                .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
            chart
                .configure_mesh()
                .x_labels(4)
                .y_labels(4)
                .label_style(("sans-serif", 9))
                .light_line_style(WHITE.mix(0.0))
                .draw()?;
            for (kappa, color, width) in [
                (0.0, RGBColor(31, 119, 180), 2),
                (0.25, RGBColor(150, 150, 150), 1),
                (0.5, RGBColor(150, 150, 150), 1),
                (0.75, RGBColor(150, 150, 150), 1),
                (1.0, RGBColor(214, 39, 40), 2),
            ] {
                let hull = geom::hull_points(&m.points_at(kappa), 1e-12);
                chart.draw_series(LineSeries::new(closed(&hull), color.stroke_width(width)))?;
            }
            k += 1;
        }
        root.present()?;
    }
    Ok(svg)
}
