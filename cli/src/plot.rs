//! SVG of a stability polygon: contacts projected on the ground plane, inner and outer polygons,
//! support points; equal axes in metres.

use plotters::prelude::*;

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

fn closed(points: &[geom::Point2<f64>]) -> Vec<(f64, f64)> {
    let mut v: Vec<(f64, f64)> = points.iter().map(|p| (p.x, p.y)).collect();
    if let Some(first) = v.first().copied() {
        v.push(first);
    }
    v
}

/// Renders the polygon of `stance` as SVG text.
pub(crate) fn polygon_svg(stance: &geom::Stance, poly: &polygon::StabilityPolygon) -> anyhow::Result<String> {
    // Data bounds: polygons and contact points, padded, then widened so both axes get one scale.
    let mut xs: Vec<f64> = poly.outer_vertices.iter().chain(&poly.vertices).map(|p| p.x).collect();
    let mut ys: Vec<f64> = poly.outer_vertices.iter().chain(&poly.vertices).map(|p| p.y).collect();
    for c in &stance.contacts {
        xs.extend(c.points.iter().map(|p| p.x));
        ys.extend(c.points.iter().map(|p| p.y));
    }
    let (x0, x1) = xs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(*x), b.max(*x)));
    let (y0, y1) = ys.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| (a.min(*y), b.max(*y)));
    let span = (x1 - x0).max(y1 - y0).max(0.05);
    let pad = 0.08 * span;
    let (mut xr, mut yr) = ((x0 - pad, x1 + pad), (y0 - pad, y1 + pad));
    // Plot area of fixed width; its height follows the data's aspect (clamped), then the shorter
    // range is widened so that one metre has the same length on both axes.
    let (left, bottom, top, right) = (70u32, 50u32, 40u32, 170u32);
    let plot_w = 640u32;
    let aspect = ((yr.1 - yr.0) / (xr.1 - xr.0)).clamp(0.4, 1.6);
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let plot_h = (f64::from(plot_w) * aspect).round() as u32;
    let want = f64::from(plot_h) / f64::from(plot_w);
    let (w, h) = (xr.1 - xr.0, yr.1 - yr.0);
    if h / w < want {
        let extra = (want * w - h) / 2.0;
        yr = (yr.0 - extra, yr.1 + extra);
    } else {
        let extra = (h / want - w) / 2.0;
        xr = (xr.0 - extra, xr.1 + extra);
    }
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
        let mut chart = ChartBuilder::on(&area)
            .caption(title, ("sans-serif", 16))
            .margin_right(20)
            .x_label_area_size(bottom)
            .y_label_area_size(left)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
        chart.configure_mesh().x_desc("x (m, world)").y_desc("y (m, world)").light_line_style(WHITE.mix(0.0)).draw()?;

        let outer = closed(&poly.outer_vertices);
        chart
            .draw_series(std::iter::once(Polygon::new(outer.clone(), RGBColor(200, 200, 200).mix(0.35).filled())))?;
        chart.draw_series(LineSeries::new(outer, RGBColor(120, 120, 120).stroke_width(1)))?;
        let inner = closed(&poly.vertices);
        if poly.vertices.len() >= 3 {
            chart
                .draw_series(std::iter::once(Polygon::new(inner.clone(), RGBColor(31, 119, 180).mix(0.25).filled())))?;
        }
        chart.draw_series(LineSeries::new(inner, RGBColor(31, 119, 180).stroke_width(2)))?;
        chart
            .draw_series(poly.supports.iter().map(|s| Circle::new((s.point.x, s.point.y), 2, BLACK.filled())))?;
        for (i, c) in stance.contacts.iter().enumerate() {
            let color = PALETTE[(i + 1) % PALETTE.len()];
            chart
                .draw_series(
                    c.points.iter().map(|p| TriangleMarker::new((p.x, p.y), 5, color.filled())),
                )?;
        }
        // Legend in the right margin, in pixels of the whole picture.
        #[allow(clippy::cast_possible_wrap)]
        let x = (left + plot_w + 30) as i32;
        let font = ("sans-serif", 12).into_font();
        let mut y = 50;
        let entry = |label: String, y: i32| root.draw(&Text::new(label, (x + 16, y - 6), font.clone()));
        root.draw(&Rectangle::new([(x, y - 5), (x + 10, y + 5)], RGBColor(200, 200, 200).filled()))?;
        entry("outer approximation".into(), y)?;
        y += 20;
        root.draw(&Rectangle::new([(x, y - 5), (x + 10, y + 5)], RGBColor(31, 119, 180).mix(0.4).filled()))?;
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
