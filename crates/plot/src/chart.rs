//! Shared pieces of the figures: the palette, closed outlines, equal axes in metres, a chart in
//! world coordinates and arrow heads.

use plotters::prelude::*;

use crate::PlotError;

pub(crate) const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

pub(crate) fn closed(points: &[geom::Point2<f64>]) -> Vec<(f64, f64)> {
    let mut v: Vec<(f64, f64)> = points.iter().map(|p| (p.x, p.y)).collect();
    if let Some(first) = v.first().copied() {
        v.push(first);
    }
    v
}

/// Axis ranges with one scale on both axes for `points`, and the plot height (px) for a plot
/// `plot_w` pixels wide.
pub(crate) fn equal_axes(points: &[(f64, f64)], plot_w: u32) -> ((f64, f64), (f64, f64), u32) {
    // Only points a chart can place (finite, within 1e6 m); none: a 2 m square around the origin.
    let points: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|p| p.0.is_finite() && p.1.is_finite() && p.0.abs() <= 1e6 && p.1.abs() <= 1e6)
        .collect();
    if points.is_empty() {
        return ((-1.0, 1.0), (-1.0, 1.0), plot_w);
    }
    let (x0, x1) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
    let (y0, y1) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.1), b.max(p.1))
        });
    let span = (x1 - x0).max(y1 - y0).max(0.05);
    let pad = 0.08 * span;
    let (mut xr, mut yr) = ((x0 - pad, x1 + pad), (y0 - pad, y1 + pad));
    // The height follows the data's aspect (clamped), then the shorter range is widened so that one
    // metre has the same length on both axes.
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
    (xr, yr, plot_h)
}

/// A chart in world xy (m) over the given ranges, captioned, with labelled axes.
pub(crate) fn world_chart<'a, DB: DrawingBackend + 'a>(
    area: &'a DrawingArea<DB, plotters::coord::Shift>,
    title: String,
    (xr, yr): ((f64, f64), (f64, f64)),
    (left, bottom): (u32, u32),
) -> Result<
    ChartContext<
        'a,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    PlotError,
>
where
    DB::ErrorType: 'static,
{
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 16))
        .margin_right(20)
        .x_label_area_size(bottom)
        .y_label_area_size(left)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
    chart
        .configure_mesh()
        .x_desc("x (m, world)")
        .y_desc("y (m, world)")
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
    Ok(chart)
}

/// An arrow from `from` to `to` with a head of `head` (axis units), as one polyline.
pub(crate) fn arrow(from: (f64, f64), to: (f64, f64), head: f64) -> Vec<(f64, f64)> {
    let (dx, dy) = (to.0 - from.0, to.1 - from.1);
    let len = dx.hypot(dy);
    if len < 1e-12 {
        return vec![from];
    }
    let (ux, uy) = (dx / len, dy / len);
    let h = head.min(0.4 * len);
    let l = (to.0 - h * (ux + 0.5 * uy), to.1 - h * (uy - 0.5 * ux));
    let r = (to.0 - h * (ux - 0.5 * uy), to.1 - h * (uy + 0.5 * ux));
    vec![from, to, l, to, r]
}
