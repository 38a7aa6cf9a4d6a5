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

/// Axis ranges with one scale on both axes for `points`, and the plot height (px) for a plot
/// `plot_w` pixels wide.
fn equal_axes(points: &[(f64, f64)], plot_w: u32) -> ((f64, f64), (f64, f64), u32) {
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
fn world_chart<'a, DB: DrawingBackend + 'a>(
    area: &'a DrawingArea<DB, plotters::coord::Shift>,
    title: String,
    (xr, yr): ((f64, f64), (f64, f64)),
    (left, bottom): (u32, u32),
) -> anyhow::Result<
    ChartContext<
        'a,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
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

/// Renders the polygon of `stance` as SVG text.
pub(crate) fn polygon_svg(
    stance: &geom::Stance,
    poly: &polygon::StabilityPolygon,
) -> anyhow::Result<String> {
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

fn arrow(from: (f64, f64), to: (f64, f64), head: f64) -> Vec<(f64, f64)> {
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

/// The paper's Fig. 2: start polygon (blue), target (red), interpolates at several κ (grey), the
/// motion of each point (green arrows) and the inward edge normals at `kappa` (black arrows).
pub(crate) fn morph_svg(m: &morph::Morph, kappa: f64) -> anyhow::Result<String> {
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
pub(crate) fn kappa_gamma_svg(
    name: &str,
    contact: &str,
    t: &transition::KappaGamma,
) -> anyhow::Result<String> {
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

/// Small multiples of a stance library: one panel per stance (its polygon filled, the polygons
/// without each contact in red, contact points as triangles) and one per transition (start,
/// target and the interpolates at κ = 0.25, 0.5, 0.75). One scale for every panel, equal axes.
pub(crate) fn library_svg(c: &library::Contents) -> anyhow::Result<String> {
    let mut pts: Vec<(f64, f64)> = c
        .polygons
        .iter()
        .flat_map(|p| p.vertices.iter().map(|v| (v[0], v[1])))
        .collect();
    for s in &c.stances {
        for ct in &s.stance.contacts {
            pts.extend(ct.points.iter().map(|p| (p[0], p[1])));
        }
    }
    anyhow::ensure!(!pts.is_empty(), "the library holds no polygon");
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
                let pts: Vec<geom::Point2<f64>> = m
                    .start_points
                    .iter()
                    .zip(&m.target_points)
                    .map(|(a, b)| {
                        geom::Point2::new(
                            a[0] + kappa * (b[0] - a[0]),
                            a[1] + kappa * (b[1] - a[1]),
                        )
                    })
                    .collect();
                let hull = geom::hull_points(&pts, 1e-12);
                chart.draw_series(LineSeries::new(closed(&hull), color.stroke_width(width)))?;
            }
            k += 1;
        }
        root.present()?;
    }
    Ok(svg)
}

/// Fig. 10 and Fig. 6 of a simulation run: the normal force of every contact over time (measured
/// solid, commanded dashed-light) with κ below, and the CoM path (simulated) over the polygons at
/// the start and end of every phase.
pub(crate) fn run_svg(run: &scenario::Run) -> anyhow::Result<String> {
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
