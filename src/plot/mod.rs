//! Plots (plotters): directional albedo curves E(μ) with error bars.

use std::path::Path;
use std::sync::OnceLock;

use plotters::prelude::*;

use crate::analysis::physics::CheckReport;
use crate::engine::albedo::AlbedoRow;
use crate::error::{Error, Result};

/// Font files tried for labels (Debian's fonts-dejavu-core).
const FONTS: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
];

fn register_font() -> Result<()> {
    static DONE: OnceLock<std::result::Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        let bytes = FONTS
            .iter()
            .find_map(|p| std::fs::read(p).ok())
            .ok_or_else(|| "no font for plot labels; install fonts-dejavu-core".to_string())?;
        // plotters keeps registered fonts for the life of the process.
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
            .map_err(|_| "the font file could not be parsed".to_string())
    })
    .clone()
    .map_err(Error::invalid)
}

/// A figure that draws on any plotters backend, so one function renders it to SVG or PNG.
trait Figure {
    /// Width and height in pixels.
    const SIZE: (u32, u32);
    /// This figure's size: [`Figure::SIZE`] unless its content sets it.
    fn size(&self) -> (u32, u32) {
        Self::SIZE
    }
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, plotters::coord::Shift>) -> Result<()>
    where
        DB::ErrorType: 'static;
}

/// A drawing error as the crate's error.
fn plot_err<E: std::error::Error + Send + Sync>(x: DrawingAreaErrorKind<E>) -> Error {
    Error::invalid(format!("plot: {x}"))
}

/// Renders `fig` on a white canvas to `path`: SVG for a `.svg` extension, PNG otherwise; written
/// atomically.
fn render<F: Figure>(path: &Path, fig: &F) -> Result<()> {
    fn on<DB: DrawingBackend, F: Figure>(
        root: DrawingArea<DB, plotters::coord::Shift>,
        fig: &F,
    ) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE).map_err(plot_err)?;
        fig.draw(root)
    }
    register_font()?;
    let (w, h) = fig.size();
    if path
        .extension()
        .is_some_and(|x| x.eq_ignore_ascii_case("svg"))
    {
        let mut s = String::new();
        on(
            SVGBackend::with_string(&mut s, (w, h)).into_drawing_area(),
            fig,
        )?;
        crate::io::write_bytes(path, s.as_bytes())
    } else {
        let mut buf = vec![0u8; (w * h * 3) as usize];
        on(
            BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area(),
            fig,
        )?;
        crate::io::png::write_rgb8(path, w as usize, h as usize, &buf)
    }
}

struct Albedo<'a>(&'a str, &'a [AlbedoRow]);

impl Figure for Albedo<'_> {
    const SIZE: (u32, u32) = (900, 600);
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, plotters::coord::Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        draw_albedo(root, self.0, self.1)
    }
}

fn draw_albedo<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    model: &str,
    albedo: &[AlbedoRow],
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = plot_err::<DB::ErrorType>;
    let ymax = albedo
        .iter()
        .map(|a| a.albedo.iter().fold(0.0f64, |m, &x| m.max(x)))
        .fold(1.0f64, f64::max)
        * 1.05;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("directional albedo E(mu): {model}"),
            ("sans-serif", 22),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d(0.0f64..1.0, 0.0f64..ymax)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("mu = cos(theta_o)")
        .y_desc("E (max over RGB), error bars +-2 sigma")
        .draw()
        .map_err(e)?;
    let mut roughs: Vec<f64> = albedo.iter().map(|a| a.roughness).collect();
    roughs.dedup();
    for (k, rr) in roughs.iter().enumerate() {
        let color = Palette99::pick(k).to_rgba();
        let pts: Vec<(f64, f64, f64)> = albedo
            .iter()
            .filter(|a| a.roughness == *rr && a.mu > 0.0)
            .map(|a| {
                let c = (0..3)
                    .max_by(|&x, &y| a.albedo[x].total_cmp(&a.albedo[y]))
                    .unwrap_or(0);
                (a.mu, a.albedo[c], a.albedo_err[c])
            })
            .collect();
        chart
            .draw_series(LineSeries::new(
                pts.iter().map(|p| (p.0, p.1)),
                color.stroke_width(2),
            ))
            .map_err(e)?
            .label(format!("r = {rr:.3}"))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
            });
        chart
            .draw_series(pts.iter().map(|p| {
                ErrorBar::new_vertical(
                    p.0,
                    p.1 - 2.0 * p.2,
                    p.1,
                    p.1 + 2.0 * p.2,
                    color.filled(),
                    4,
                )
            }))
            .map_err(e)?;
    }
    chart
        .draw_series(LineSeries::new([(0.0, 1.0), (1.0, 1.0)], BLACK.mix(0.4)))
        .map_err(e)?;
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::LowerRight)
        .draw()
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

/// Draws E(μ) per roughness to `path` (.png or .svg), written atomically.
pub fn albedo_plot(path: &Path, r: &CheckReport) -> Result<()> {
    render(path, &Albedo(&r.model, &r.albedo))
}

/// Draws E(μ) rows (a check report's, or read back from its JSON) under `model`'s name.
pub fn albedo_rows_plot(path: &Path, model: &str, rows: &[AlbedoRow]) -> Result<()> {
    render(path, &Albedo(model, rows))
}

/// Draws the cost report as small multiples, one log-log panel per approximation axis: max error
/// against time, filled points and the staircase on the axis' Pareto front; to .png or .svg.
pub fn cost_plot(path: &Path, rows: &[crate::analysis::cost::CostRow]) -> Result<()> {
    render(path, &Cost(rows))
}

struct Cost<'a>(&'a [crate::analysis::cost::CostRow]);

/// Panels per row of the cost plot's small multiples.
const COST_COLUMNS: usize = 4;

/// The axes of the cost plot's rows that have a time on the device's scale, in order of first
/// appearance: a sampling row's time is one sample's and its error one sample's σ/E, another
/// scale, so it stays in the table (its own figure is σ/E after one second).
fn cost_axes(rows: &[crate::analysis::cost::CostRow]) -> Vec<&str> {
    let mut axes: Vec<&str> = Vec::new();
    for r in rows {
        if !r.axis.starts_with("sampling") && !axes.contains(&r.axis.as_str()) {
            axes.push(&r.axis);
        }
    }
    axes
}

impl Figure for Cost<'_> {
    const SIZE: (u32, u32) = (1600, 360);
    fn size(&self) -> (u32, u32) {
        (Self::SIZE.0, cost_height(self.0))
    }
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, plotters::coord::Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let rows = self.0;
        let e = plot_err::<DB::ErrorType>;
        let axes = cost_axes(rows);
        let n_rows = axes.len().div_ceil(COST_COLUMNS).max(1);
        let panels = root.split_evenly((n_rows, COST_COLUMNS));
        let ms = |r: &crate::analysis::cost::CostRow| {
            (!r.axis.starts_with("sampling")).then_some(r.time_s * 1e3)
        };
        for (k, axis) in axes.iter().enumerate() {
            let mine: Vec<crate::analysis::cost::CostRow> =
                rows.iter().filter(|r| r.axis == *axis).cloned().collect();
            cost_panel(&panels[k], &mine, &ms, "time (ms)", axis)?;
        }
        root.present().map_err(e)?;
        Ok(())
    }
}

/// Pixel height of the cost plot for `rows`.
fn cost_height(rows: &[crate::analysis::cost::CostRow]) -> u32 {
    360 * cost_axes(rows).len().div_ceil(COST_COLUMNS).max(1) as u32
}

/// A tick label with three significant digits and no trailing zeros.
fn short_number(v: f64) -> String {
    let s = format!(
        "{:.*}",
        (2 - v.abs().log10().floor() as i32).clamp(0, 9) as usize,
        v
    );
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// One log-log panel of the cost plot: max relative error against `cost` for the rows that have
/// one, one colour per axis, filled points on their axis' Pareto front.
fn cost_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    rows: &[crate::analysis::cost::CostRow],
    cost: &dyn Fn(&crate::analysis::cost::CostRow) -> Option<f64>,
    x_desc: &str,
    caption: &str,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = plot_err::<DB::ErrorType>;
    let pts: Vec<(usize, (f64, f64))> = rows
        .iter()
        .enumerate()
        .filter_map(|(i, r)| Some((i, (cost(r)?.max(1e-3), r.max_rel_err.max(1e-9)))))
        .collect();
    if pts.is_empty() {
        return Ok(());
    }
    let fold = |f: fn(f64, f64) -> f64, init: f64, pick: fn(&(f64, f64)) -> f64| {
        pts.iter().map(|(_, p)| pick(p)).fold(init, f)
    };
    let (x0, x1) = (
        fold(f64::min, f64::MAX, |p| p.0) / 2.0,
        fold(f64::max, 0.0, |p| p.0) * 2.0,
    );
    let (y0, y1) = (
        fold(f64::min, f64::MAX, |p| p.1) / 3.0,
        fold(f64::max, 0.0, |p| p.1) * 3.0,
    );
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 16))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc("max relative error (floored at 1e-9)")
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .x_labels(5)
        .x_label_formatter(&|v| short_number(*v))
        .draw()
        .map_err(e)?;
    // Colours follow an axis' place among all rows, so both panels agree.
    let mut all_axes: Vec<&str> = rows.iter().map(|r| r.axis.as_str()).collect();
    all_axes.dedup();
    let mut axes: Vec<&str> = pts.iter().map(|&(i, _)| rows[i].axis.as_str()).collect();
    axes.dedup();
    for (k, axis) in axes.iter().enumerate() {
        let place = all_axes.iter().position(|a| a == axis).unwrap_or(k);
        let color = Palette99::pick(place).to_rgba();
        let mine: Vec<(usize, (f64, f64))> = pts
            .iter()
            .copied()
            .filter(|&(i, _)| rows[i].axis == *axis)
            .collect();
        chart
            .draw_series(mine.iter().map(|&(i, p)| {
                let on = crate::analysis::cost::pareto_by(rows, i, cost);
                Circle::new(
                    p,
                    if on { 6 } else { 4 },
                    if on {
                        color.filled()
                    } else {
                        color.stroke_width(1)
                    },
                )
            }))
            .map_err(e)?
            .label(axis.to_string())
            .legend(move |(x, y)| Circle::new((x + 8, y), 4, color.filled()));
        chart
            .draw_series(mine.iter().map(|&(i, p)| {
                Text::new(
                    rows[i].config.clone(),
                    (p.0 * 1.05, p.1),
                    ("sans-serif", 11).into_font().color(&BLACK.mix(0.7)),
                )
            }))
            .map_err(e)?;
    }
    // The front as a staircase: the least error reached at each cost.
    let mut front: Vec<(f64, f64)> = pts
        .iter()
        .filter(|&&(i, _)| crate::analysis::cost::pareto_by(rows, i, cost))
        .map(|&(_, p)| p)
        .collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    if front.len() > 1 {
        let mut stairs = Vec::with_capacity(2 * front.len());
        for w in front.windows(2) {
            stairs.push(w[0]);
            stairs.push((w[1].0, w[0].1));
        }
        stairs.extend(front.last().copied());
        chart
            .draw_series(LineSeries::new(stairs, BLACK.mix(0.35).stroke_width(1)))
            .map_err(e)?;
    }
    if axes.len() > 1 {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(e)?;
    }
    Ok(())
}

/// Draws `vkbrdf bench`'s table as grouped bars per model (log scale): GPU kernel with its range
/// over the runs, GPU end to end into a fresh and into a reused array, CPU f32 and f64, and the
/// model's roofline bound as a line over its group; to .png or .svg.
pub fn bench_plot(path: &Path, reps: &[crate::analysis::bench::BenchReport]) -> Result<()> {
    if reps.is_empty() {
        return Err(Error::invalid("bench plot: no models"));
    }
    render(path, &Bench(reps))
}

struct Bench<'a>(&'a [crate::analysis::bench::BenchReport]);

impl Figure for Bench<'_> {
    const SIZE: (u32, u32) = (1000, 560);
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, plotters::coord::Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let reps = self.0;
        let e = plot_err::<DB::ErrorType>;
        let bars = |r: &crate::analysis::bench::BenchReport| {
            [
                r.gpu_evals_per_s,
                r.gpu_end_to_end_evals_per_s,
                r.gpu_end_to_end_reused_evals_per_s,
                r.cpu_f32_evals_per_s,
                r.cpu_f64_evals_per_s,
            ]
        };
        const NAMES: [&str; 5] = [
            "GPU kernel (bar: range over the runs)",
            "GPU end to end",
            "GPU end to end, reused array",
            "CPU f32 (all cores)",
            "CPU f64 (all cores)",
        ];
        let all: Vec<f64> = reps
            .iter()
            .flat_map(|r| bars(r).into_iter().chain([r.roofline_evals_per_s]))
            .filter(|v| v.is_finite() && *v > 0.0)
            .collect();
        let y0 = all.iter().copied().fold(f64::MAX, f64::min) / 3.0;
        // Headroom above the tallest bar for the legend.
        let y1 = all.iter().copied().fold(0.0, f64::max) * 12.0;
        let n = reps.len() as f64;
        let r0 = &reps[0];
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!(
                    "evaluations/s, {} points: {} ({})",
                    r0.points, r0.device, r0.driver
                ),
                ("sans-serif", 18),
            )
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(64)
            .build_cartesian_2d(0.0f64..n, (y0..y1).log_scale())
            .map_err(e)?;
        let labels: Vec<String> = reps.iter().map(|r| r.model.clone()).collect();
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(reps.len() * 2 + 1)
            .x_label_formatter(&|x| {
                let i = x.floor() as usize;
                if (x - x.floor() - 0.5).abs() < 1e-6 && i < labels.len() {
                    labels[i].clone()
                } else {
                    String::new()
                }
            })
            .y_desc("evaluations / s")
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .draw()
            .map_err(e)?;
        let width = 0.8 / NAMES.len() as f64;
        for (k, name) in NAMES.iter().enumerate() {
            let color = Palette99::pick(k).to_rgba();
            let rects: Vec<Rectangle<(f64, f64)>> = reps
                .iter()
                .enumerate()
                .map(|(i, r)| {
                    let x = i as f64 + 0.1 + k as f64 * width;
                    Rectangle::new([(x, y0), (x + width * 0.9, bars(r)[k])], color.filled())
                })
                .collect();
            chart
                .draw_series(rects)
                .map_err(e)?
                .label(name.to_string())
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 12, y + 5)], color.filled())
                });
        }
        // The kernel's range over the runs, and the roofline bound over each group.
        for (i, r) in reps.iter().enumerate() {
            let x = i as f64 + 0.1 + width * 0.45;
            if let Some((lo, hi)) = r.samples.kernel_rate_range(r.points) {
                chart
                    .draw_series([PathElement::new(
                        vec![(x, lo), (x, hi)],
                        BLACK.stroke_width(2),
                    )])
                    .map_err(e)?;
            }
        }
        chart
            .draw_series(reps.iter().enumerate().map(|(i, r)| {
                let y = r.roofline_evals_per_s;
                PathElement::new(
                    vec![(i as f64 + 0.05, y), (i as f64 + 0.95, y)],
                    RED.stroke_width(2),
                )
            }))
            .map_err(e)?
            .label("roofline bound of the model")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 12, y)], RED.stroke_width(2)));
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(e)?;
        root.present().map_err(e)?;
        Ok(())
    }
}

/// Draws a χ² test's histogram as Mitsuba's test does, three panels over the upper hemisphere's
/// (φ, cos θ) cells: the observed counts, the expected ones (one linear scale for both), and the
/// normalised difference (o − e)/√e (blue −5 … red +5; a sample in a cell the density does not
/// reach shows +5), to .png or .svg.
pub fn chi2_plot(path: &Path, title: &str, cells: &crate::analysis::chi2::Cells) -> Result<()> {
    let n = cells.res * cells.res;
    if cells.observed.len() != n || cells.expected.len() != n {
        return Err(Error::invalid(
            "chi2 plot: the cells do not match their resolution",
        ));
    }
    render(path, &Chi2Fig { title, cells })
}

struct Chi2Fig<'a> {
    title: &'a str,
    cells: &'a crate::analysis::chi2::Cells,
}

/// The residual of a cell, clamped to ±5 for the colour scale.
fn residual(o: u64, e: f64) -> f64 {
    if e > 0.0 {
        ((o as f64 - e) / e.sqrt()).clamp(-5.0, 5.0)
    } else if o > 0 {
        5.0
    } else {
        0.0
    }
}

impl Figure for Chi2Fig<'_> {
    const SIZE: (u32, u32) = (1500, 560);
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, plotters::coord::Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        use plotters::style::colors::colormaps::ViridisRGB;
        let e = plot_err::<DB::ErrorType>;
        let c = self.cells;
        let res = c.res;
        let top = root.titled(self.title, ("sans-serif", 20)).map_err(e)?;
        let panels = top.split_evenly((1, 3));
        let peak = c
            .expected
            .iter()
            .copied()
            .chain(c.observed.iter().map(|&o| o as f64))
            .fold(0.0f64, f64::max)
            .max(1.0);
        // The upper hemisphere: from the cell that holds cos θ = 0 up.
        let first = (res - 1) / 2;
        let (dc, dp) = (2.0 / res as f64, 360.0 / res as f64);
        let names = [
            "observed",
            "expected",
            "(observed - expected)/sqrt(expected)",
        ];
        for (k, area) in panels.iter().enumerate() {
            let mut chart = ChartBuilder::on(area)
                .caption(names[k], ("sans-serif", 16))
                .margin(8)
                .x_label_area_size(34)
                .y_label_area_size(44)
                .build_cartesian_2d(0.0f64..360.0, (-1.0 + dc * first as f64)..1.0f64)
                .map_err(e)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc("phi (degrees)")
                .y_desc("cos theta")
                .draw()
                .map_err(e)?;
            let rects = (first..res).flat_map(|ic| (0..res).map(move |ip| (ic, ip)));
            chart
                .draw_series(rects.map(|(ic, ip)| {
                    let i = ic * res + ip;
                    let (o, x) = (c.observed[i], c.expected[i]);
                    let color = match k {
                        0 => ViridisRGB::get_color_normalized(o as f64, 0.0, peak),
                        1 => ViridisRGB::get_color_normalized(x, 0.0, peak),
                        _ => diverging(residual(o, x) / 5.0),
                    };
                    let (y0, x0) = (-1.0 + dc * ic as f64, dp * ip as f64);
                    Rectangle::new([(x0, y0), (x0 + dp, y0 + dc)], color.filled())
                }))
                .map_err(e)?;
        }
        root.present().map_err(e)?;
        Ok(())
    }
}

/// Blue (−1) through white (0) to red (+1).
fn diverging(t: f64) -> RGBColor {
    let t = t.clamp(-1.0, 1.0);
    let mix = |a: u8, b: u8, s: f64| (f64::from(a) + (f64::from(b) - f64::from(a)) * s) as u8;
    if t < 0.0 {
        RGBColor(mix(255, 33, -t), mix(255, 102, -t), mix(255, 172, -t))
    } else {
        RGBColor(mix(255, 178, t), mix(255, 24, t), mix(255, 43, t))
    }
}

/// One curve of [`lines_plot`]: its label, its points and whether it is dashed.
pub struct Curve {
    /// Legend label.
    pub label: String,
    /// (x, y) points; y ≤ 0 is left out of a log axis.
    pub points: Vec<(f64, f64)>,
    /// Drawn dashed (a fit beside its data, say); curves share a colour by pairs when dashed
    /// follows solid.
    pub dashed: bool,
}

/// Curves against one x axis, y linear or log, to .png or .svg: `fit --plot`'s θh slices (the
/// data solid, the fit dashed in the same colour).
pub fn lines_plot(
    path: &Path,
    title: &str,
    axes: (&str, &str),
    log_y: bool,
    curves: &[Curve],
) -> Result<()> {
    if curves.iter().all(|c| c.points.is_empty()) {
        return Err(Error::invalid("plot: no points"));
    }
    render(
        path,
        &Lines {
            title,
            axes,
            log_y,
            curves,
        },
    )
}

struct Lines<'a> {
    title: &'a str,
    axes: (&'a str, &'a str),
    log_y: bool,
    curves: &'a [Curve],
}

impl Figure for Lines<'_> {
    const SIZE: (u32, u32) = (900, 600);
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, plotters::coord::Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let e = plot_err::<DB::ErrorType>;
        let pts = || self.curves.iter().flat_map(|c| c.points.iter());
        let x0 = pts().map(|p| p.0).fold(f64::INFINITY, f64::min);
        let x1 = pts()
            .map(|p| p.0)
            .fold(f64::NEG_INFINITY, f64::max)
            .max(x0 + 1e-9);
        let ys: Vec<f64> = pts()
            .map(|p| p.1)
            .filter(|y| y.is_finite() && (!self.log_y || *y > 0.0))
            .collect();
        let y1 = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let y0 = ys.iter().copied().fold(f64::INFINITY, f64::min);
        let mut colour = 0usize;
        let mut style = |c: &Curve| {
            if !c.dashed {
                colour += 1;
            }
            Palette99::pick(colour.saturating_sub(1)).to_rgba()
        };
        macro_rules! draw {
            ($chart:expr) => {{
                let mut chart = $chart;
                chart
                    .configure_mesh()
                    .x_desc(self.axes.0)
                    .y_desc(self.axes.1)
                    .y_label_formatter(&|v: &f64| short_number(*v))
                    .draw()
                    .map_err(e)?;
                for c in self.curves {
                    let col = style(c);
                    let keep: Vec<(f64, f64)> = c
                        .points
                        .iter()
                        .copied()
                        .filter(|p| p.1.is_finite() && (!self.log_y || p.1 > 0.0))
                        .collect();
                    if c.dashed {
                        chart
                            .draw_series(DashedLineSeries::new(keep, 6, 4, col.stroke_width(2)))
                            .map_err(e)?
                            .label(c.label.clone())
                            .legend(move |(x, y)| {
                                PathElement::new(vec![(x, y), (x + 18, y)], col.stroke_width(1))
                            });
                    } else {
                        chart
                            .draw_series(LineSeries::new(keep, col.stroke_width(2)))
                            .map_err(e)?
                            .label(c.label.clone())
                            .legend(move |(x, y)| {
                                PathElement::new(vec![(x, y), (x + 18, y)], col.stroke_width(3))
                            });
                    }
                }
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.8))
                    .border_style(BLACK)
                    .position(SeriesLabelPosition::UpperRight)
                    .draw()
                    .map_err(e)?;
            }};
        }
        if self.log_y {
            let (lo, hi) = (y0.max(1e-12) / 1.5, y1.max(1e-12) * 1.5);
            draw!(
                ChartBuilder::on(&root)
                    .caption(self.title, ("sans-serif", 16))
                    .margin(12)
                    .x_label_area_size(40)
                    .y_label_area_size(64)
                    .build_cartesian_2d(x0..x1, (lo..hi).log_scale())
                    .map_err(e)?
            );
        } else {
            let pad = 0.05 * (y1 - y0).abs().max(1e-12);
            draw!(
                ChartBuilder::on(&root)
                    .caption(self.title, ("sans-serif", 16))
                    .margin(12)
                    .x_label_area_size(40)
                    .y_label_area_size(64)
                    .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
                    .map_err(e)?
            );
        }
        root.present().map_err(e)?;
        Ok(())
    }
}

/// A table of values as a heatmap (log colour scale, each cell labelled), to .png or .svg:
/// `fit --heatmap`'s materials × models errors.
pub fn heatmap(
    path: &Path,
    title: &str,
    rows: &[String],
    cols: &[String],
    values: &[f64],
) -> Result<()> {
    if rows.is_empty() || cols.is_empty() || values.len() != rows.len() * cols.len() {
        return Err(Error::invalid("heatmap: the table is empty or ragged"));
    }
    render(
        path,
        &Heat {
            title,
            rows,
            cols,
            values,
        },
    )
}

struct Heat<'a> {
    title: &'a str,
    rows: &'a [String],
    cols: &'a [String],
    values: &'a [f64],
}

/// Heatmap cell size and margins, pixels.
const HEAT_CELL: (u32, u32) = (150, 44);
const HEAT_LEFT: u32 = 260;

/// The first row's top: under the title and the list of column names.
fn heat_top(cols: usize) -> u32 {
    70 + 18 * cols as u32
}

impl Figure for Heat<'_> {
    const SIZE: (u32, u32) = (900, 600);
    fn size(&self) -> (u32, u32) {
        (
            (HEAT_LEFT + HEAT_CELL.0 * self.cols.len() as u32 + 20).max(640),
            heat_top(self.cols.len()) + HEAT_CELL.1 * self.rows.len() as u32 + 20,
        )
    }
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, plotters::coord::Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let e = plot_err::<DB::ErrorType>;
        let logs: Vec<f64> = self
            .values
            .iter()
            .map(|v| if *v > 0.0 { v.log10() } else { f64::NAN })
            .collect();
        let fin = || logs.iter().copied().filter(|v| v.is_finite());
        let lo = fin().fold(f64::INFINITY, f64::min);
        let hi = fin().fold(f64::NEG_INFINITY, f64::max).max(lo + 1e-9);
        let font = ("sans-serif", 14).into_font();
        root.draw(&Text::new(
            self.title.to_string(),
            (12, 12),
            ("sans-serif", 20).into_font(),
        ))
        .map_err(e)?;
        // Columns are numbered over the cells and named in full in a list under the title.
        let top = heat_top(self.cols.len());
        for (j, c) in self.cols.iter().enumerate() {
            root.draw(&Text::new(
                format!("{}: {c}", j + 1),
                (12, 44 + 18 * j as i32),
                font.clone(),
            ))
            .map_err(e)?;
            let x = (HEAT_LEFT + HEAT_CELL.0 * j as u32) as i32 + 60;
            root.draw(&Text::new(
                format!("{}", j + 1),
                (x, top as i32 - 22),
                font.clone(),
            ))
            .map_err(e)?;
        }
        for (i, r) in self.rows.iter().enumerate() {
            let y = (top + HEAT_CELL.1 * i as u32) as i32;
            root.draw(&Text::new(r.clone(), (8, y + 14), font.clone()))
                .map_err(e)?;
            for j in 0..self.cols.len() {
                let k = i * self.cols.len() + j;
                let x = (HEAT_LEFT + HEAT_CELL.0 * j as u32) as i32;
                let t = if logs[k].is_finite() {
                    (logs[k] - lo) / (hi - lo)
                } else {
                    0.5
                };
                let fill = diverging(2.0 * t - 1.0);
                root.draw(&Rectangle::new(
                    [
                        (x, y),
                        (x + HEAT_CELL.0 as i32 - 2, y + HEAT_CELL.1 as i32 - 2),
                    ],
                    fill.filled(),
                ))
                .map_err(e)?;
                root.draw(&Text::new(
                    format!("{:.3e}", self.values[k]),
                    (x + 30, y + 14),
                    font.clone(),
                ))
                .map_err(e)?;
            }
        }
        root.present().map_err(e)?;
        Ok(())
    }
}
