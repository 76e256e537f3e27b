//! Line charts to PNG and SVG, for any command of the binary: a [`Figure`] is a title over one or
//! more stacked [`Panel`]s, each with axis labels, a legend and several [`Series`] (solid, dashed
//! or dotted lines, linear or logarithmic y axis).
//!
//! Text is rendered by plotters' `ab_glyph` backend from DejaVu Sans, whose bytes the `dejavu`
//! crate ships: PNG rendering needs no system font and no fontconfig, so it works on a fresh
//! machine. SVG files carry the text as `<text>` elements (font-family `sans-serif`).
//!
//! ```ignore
//! use crate::plot::{Dash, Figure, Panel, Series};
//! let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.1).collect();
//! let y: Vec<f64> = t.iter().map(|t| t.sin()).collect();
//! Figure::new("A sine")
//!     .panel(
//!         Panel::new("time (s)", "y")
//!             .series(Series::new("sin t", &t, &y))
//!             .series(Series::new("0", &t, &vec![0.0; t.len()]).dash(Dash::Dotted)),
//!     )
//!     .save(std::path::Path::new("out"), "sine")?;
//! ```

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The font family every text element uses (registered from DejaVu Sans).
pub const FONT: &str = "sans-serif";

/// A failure to render or write a figure.
#[derive(Debug)]
pub enum PlotError {
    /// The font bytes could not be parsed.
    Font,
    /// plotters failed while drawing.
    Draw(String),
    /// Encoding or writing a file failed.
    Io { path: PathBuf, message: String },
}

impl fmt::Display for PlotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlotError::Font => write!(f, "the embedded font could not be loaded"),
            PlotError::Draw(m) => write!(f, "drawing failed: {m}"),
            PlotError::Io { path, message } => {
                write!(f, "cannot write {}: {message}", path.display())
            }
        }
    }
}

impl std::error::Error for PlotError {}

fn draw_err<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> PlotError {
    PlotError::Draw(e.to_string())
}

/// Registers DejaVu Sans under [`FONT`] (once per process).
pub fn register_fonts() -> Result<(), PlotError> {
    static OK: OnceLock<bool> = OnceLock::new();
    let ok = *OK.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok()
            && plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold()).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::Font)
    }
}

/// How a line is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dash {
    Solid,
    Dashed,
    Dotted,
}

/// One line of a panel.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend text; an empty label keeps the series out of the legend.
    pub label: String,
    pub points: Vec<(f64, f64)>,
    /// `None`: the next colour of [`PALETTE`] (by position in the panel).
    pub color: Option<RGBColor>,
    pub dash: Dash,
    /// Stroke width in pixels (PNG; SVG scales with it).
    pub width: u32,
}

/// The default colours (the ten of matplotlib's tab10).
pub const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

impl Series {
    /// y against x (the shorter length wins).
    pub fn new(label: impl Into<String>, x: &[f64], y: &[f64]) -> Self {
        Series::from_points(label, x.iter().copied().zip(y.iter().copied()).collect())
    }

    pub fn from_points(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            label: label.into(),
            points,
            color: None,
            dash: Dash::Solid,
            width: 2,
        }
    }

    pub fn color(mut self, c: RGBColor) -> Self {
        self.color = Some(c);
        self
    }

    pub fn dash(mut self, d: Dash) -> Self {
        self.dash = d;
        self
    }

    #[allow(dead_code)] // shared API: not every command uses every option
    pub fn width(mut self, w: u32) -> Self {
        self.width = w.max(1);
        self
    }
}

/// The most decades a fitted logarithmic axis spans.
pub const LOG_DECADES: f64 = 16.0;

/// The y axis of a panel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scale {
    Linear,
    /// Base 10; values ≤ 0 (and below the range) are drawn at the bottom of the range.
    Log,
}

/// Where the legend goes (inside the plot area).
#[allow(dead_code)] // shared API: not every command uses every option
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Legend {
    UpperRight,
    UpperLeft,
    LowerRight,
    LowerLeft,
    Hidden,
}

/// One chart: axes with labels, a caption, a legend and its series.
#[derive(Clone, Debug, PartialEq)]
pub struct Panel {
    pub caption: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    pub y_scale: Scale,
    /// Fixed ranges; `None` fits the data.
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
    pub legend: Legend,
}

impl Panel {
    pub fn new(x_label: impl Into<String>, y_label: impl Into<String>) -> Self {
        Panel {
            caption: String::new(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            y_scale: Scale::Linear,
            x_range: None,
            y_range: None,
            legend: Legend::UpperRight,
        }
    }

    pub fn caption(mut self, c: impl Into<String>) -> Self {
        self.caption = c.into();
        self
    }

    pub fn series(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }

    pub fn log_y(mut self) -> Self {
        self.y_scale = Scale::Log;
        self
    }

    #[allow(dead_code)] // shared API: not every command uses every option
    pub fn y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }

    pub fn legend(mut self, l: Legend) -> Self {
        self.legend = l;
        self
    }
}

/// A title over panels stacked top to bottom.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    pub title: String,
    pub panels: Vec<Panel>,
    /// Width and height in pixels (the SVG's user units).
    pub size: (u32, u32),
    /// Each series is thinned to about this many points (min/max per bucket, so peaks stay).
    pub max_points: usize,
}

impl Figure {
    pub fn new(title: impl Into<String>) -> Self {
        Figure {
            title: title.into(),
            panels: Vec::new(),
            size: (1200, 800),
            max_points: 2400,
        }
    }

    pub fn panel(mut self, p: Panel) -> Self {
        self.panels.push(p);
        self
    }

    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.size = (width.max(200), height.max(150));
        self
    }

    /// The figure as packed RGB8 pixels, row by row (width × height × 3 bytes).
    pub fn render_rgb(&self) -> Result<Vec<u8>, PlotError> {
        register_fonts()?;
        let (w, h) = self.size;
        let mut buf = vec![0u8; w as usize * h as usize * 3];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            self.draw(&root)?;
            root.present().map_err(draw_err)?;
        }
        Ok(buf)
    }

    /// The figure as an SVG document.
    pub fn to_svg(&self) -> Result<String, PlotError> {
        register_fonts()?;
        let mut s = String::new();
        {
            let root = SVGBackend::with_string(&mut s, self.size).into_drawing_area();
            self.draw(&root)?;
            root.present().map_err(draw_err)?;
        }
        Ok(s)
    }

    pub fn save_png(&self, path: &Path) -> Result<(), PlotError> {
        use image::codecs::png::{CompressionType, FilterType, PngEncoder};
        use image::ImageEncoder;
        let rgb = self.render_rgb()?;
        let io = |e: &dyn fmt::Display| PlotError::Io {
            path: path.to_owned(),
            message: e.to_string(),
        };
        let file = std::fs::File::create(path).map_err(|e| io(&e))?;
        let enc = PngEncoder::new_with_quality(
            std::io::BufWriter::new(file),
            CompressionType::Best,
            FilterType::Adaptive,
        );
        enc.write_image(&rgb, self.size.0, self.size.1, image::ColorType::Rgb8)
            .map_err(|e| io(&e))
    }

    pub fn save_svg(&self, path: &Path) -> Result<(), PlotError> {
        let svg = self.to_svg()?;
        std::fs::write(path, svg).map_err(|e| PlotError::Io {
            path: path.to_owned(),
            message: e.to_string(),
        })
    }

    /// Writes `dir/stem.png` and `dir/stem.svg`; returns both paths.
    pub fn save(&self, dir: &Path, stem: &str) -> Result<[PathBuf; 2], PlotError> {
        let png = dir.join(format!("{stem}.png"));
        let svg = dir.join(format!("{stem}.svg"));
        self.save_png(&png)?;
        self.save_svg(&svg)?;
        Ok([png, svg])
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE).map_err(draw_err)?;
        let area = if self.title.is_empty() {
            root.clone()
        } else {
            root.titled(&self.title, (FONT, 23).into_font().style(FontStyle::Bold))
                .map_err(draw_err)?
        };
        if self.panels.is_empty() {
            return Ok(());
        }
        let areas = area.split_evenly((self.panels.len(), 1));
        for (panel, a) in self.panels.iter().zip(&areas) {
            draw_panel(a, panel, self.max_points)?;
        }
        Ok(())
    }
}

/// Thins a polyline to about `max` points, keeping the minimum and maximum of every bucket.
pub fn decimate(points: &[(f64, f64)], max: usize) -> Vec<(f64, f64)> {
    if max < 4 || points.len() <= max {
        return points.to_vec();
    }
    let buckets = max / 2;
    let per = points.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets + 2);
    out.push(points[0]);
    for chunk in points.chunks(per) {
        let (mut lo, mut hi) = (0, 0);
        for (i, p) in chunk.iter().enumerate() {
            if p.1 < chunk[lo].1 {
                lo = i;
            }
            if p.1 > chunk[hi].1 {
                hi = i;
            }
        }
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        for p in [chunk[a], chunk[b]] {
            if out.last() != Some(&p) {
                out.push(p);
            }
        }
    }
    if out.last() != points.last() {
        out.push(*points.last().unwrap());
    }
    out
}

fn finite_points(s: &Series) -> impl Iterator<Item = &(f64, f64)> {
    s.points
        .iter()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
}

/// The data range of the panel's x, and of its y (positive values only for a log axis).
fn fit_ranges(panel: &Panel) -> (Range<f64>, Range<f64>) {
    let mut x = (f64::INFINITY, f64::NEG_INFINITY);
    let mut y = (f64::INFINITY, f64::NEG_INFINITY);
    for s in &panel.series {
        for &(px, py) in finite_points(s) {
            x = (x.0.min(px), x.1.max(px));
            if panel.y_scale == Scale::Linear || py > 0.0 {
                y = (y.0.min(py), y.1.max(py));
            }
        }
    }
    let x = panel.x_range.unwrap_or(x);
    let x = if x.0.is_finite() && x.1 > x.0 {
        x.0..x.1
    } else if x.0.is_finite() {
        x.0 - 0.5..x.0 + 0.5
    } else {
        0.0..1.0
    };
    let y = match (panel.y_range, panel.y_scale) {
        (Some(r), _) => r.0..r.1,
        (None, Scale::Linear) => {
            if !y.0.is_finite() {
                -1.0..1.0
            } else if y.1 > y.0 {
                let pad = 0.05 * (y.1 - y.0);
                y.0 - pad..y.1 + pad
            } else {
                let pad = if y.0 == 0.0 { 1.0 } else { 0.1 * y.0.abs() };
                y.0 - pad..y.0 + pad
            }
        }
        (None, Scale::Log) => {
            if !y.0.is_finite() {
                1e-3..1.0
            } else {
                // At most LOG_DECADES decades below the top: what lies lower (e.g. an error
                // decaying towards a zero reference through the subnormals) sits on the floor.
                let top = y.1.log10().ceil();
                let bottom = y.0.log10().floor().max(top - LOG_DECADES);
                let lo = 10f64.powf(bottom);
                let hi = 10f64.powf(top).max(lo * 10.0);
                lo..hi
            }
        }
    };
    (x, y)
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    max_points: usize,
) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    let (x, y) = fit_ranges(panel);
    match panel.y_scale {
        Scale::Linear => draw_chart(area, panel, max_points, x, y.clone(), y.start),
        Scale::Log => draw_chart(area, panel, max_points, x, y.clone().log_scale(), y.start),
    }
}

fn draw_chart<DB, Y>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    max_points: usize,
    x: Range<f64>,
    y: Y,
    y_floor: f64,
) -> Result<(), PlotError>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
    Y: AsRangedCoord<Value = f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let log_axis = matches!(panel.y_scale, Scale::Log);
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(14)
        .x_label_area_size(52)
        .y_label_area_size(92);
    if !panel.caption.is_empty() {
        builder.caption(&panel.caption, (FONT, 21));
    }
    // Tick positions are computed in floating point; one that should be 0 on an axis through 0
    // can come out as −3e-17. Snap ticks far below the axis span to 0.
    let x_zero = 1e-9 * (x.end - x.start).abs();
    let x_tick = move |v: &f64| tick(if v.abs() < x_zero { 0.0 } else { *v });
    let mut chart = builder.build_cartesian_2d(x, y).map_err(draw_err)?;
    let y_zero = 1e-9 * chart.y_range().end.abs().max(chart.y_range().start.abs());
    let y_tick = move |v: &f64| {
        tick(if !log_axis && v.abs() < y_zero {
            0.0
        } else {
            *v
        })
    };
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .axis_desc_style((FONT, 18))
        .label_style((FONT, 15))
        .light_line_style(RGBColor(246, 246, 246))
        .bold_line_style(RGBColor(215, 215, 215))
        .y_label_formatter(&y_tick)
        .x_label_formatter(&x_tick)
        .draw()
        .map_err(draw_err)?;
    let log = matches!(panel.y_scale, Scale::Log);
    let mut labelled = false;
    for (i, s) in panel.series.iter().enumerate() {
        let color = s.color.unwrap_or(PALETTE[i % PALETTE.len()]);
        let style = color.stroke_width(s.width);
        let pts: Vec<(f64, f64)> = finite_points(s)
            .map(|&(px, py)| (px, if log && py <= y_floor { y_floor } else { py }))
            .collect();
        let pts = decimate(&pts, max_points);
        let anno = match s.dash {
            Dash::Solid => chart.draw_series(LineSeries::new(pts, style)),
            Dash::Dashed => chart.draw_series(DashedLineSeries::new(pts, 9, 6, style)),
            Dash::Dotted => chart.draw_series(DashedLineSeries::new(pts, 3, 4, style)),
        }
        .map_err(draw_err)?;
        if !s.label.is_empty() {
            labelled = true;
            let dash = s.dash;
            anno.label(s.label.as_str()).legend(move |(lx, ly)| {
                let (on, off) = match dash {
                    Dash::Solid => (24, 1),
                    Dash::Dashed => (9, 6),
                    Dash::Dotted => (3, 4),
                };
                DashedPathElement::new(vec![(lx, ly), (lx + 24, ly)], on, off, style)
            });
        }
    }
    let position = match panel.legend {
        Legend::UpperRight => Some(SeriesLabelPosition::UpperRight),
        Legend::UpperLeft => Some(SeriesLabelPosition::UpperLeft),
        Legend::LowerRight => Some(SeriesLabelPosition::LowerRight),
        Legend::LowerLeft => Some(SeriesLabelPosition::LowerLeft),
        Legend::Hidden => None,
    };
    if let (true, Some(position)) = (labelled, position) {
        chart
            .configure_series_labels()
            .position(position)
            .label_font((FONT, 16))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .legend_area_size(30)
            .draw()
            .map_err(draw_err)?;
    }
    Ok(())
}

/// Tick labels: plain for moderate magnitudes, exponent form for the very small and large.
pub fn tick(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 {
        "0".into()
    } else if !(1e-3..1e5).contains(&a) {
        let s = format!("{v:.0e}");
        s.replace("e-0", "e-").replace("e0", "")
    } else {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        if s == "-0" {
            "0".into()
        } else {
            s.into()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn figure(title: &str, x_label: &str, y_label: &str, legend: &str) -> Figure {
        let t: Vec<f64> = (0..500).map(|i| i as f64 * 0.02).collect();
        let y: Vec<f64> = t.iter().map(|t| t.sin()).collect();
        Figure::new(title).size(600, 400).panel(
            Panel::new(x_label, y_label)
                .series(Series::new(legend, &t, &y))
                .series(Series::new("", &t, &vec![0.5; t.len()]).dash(Dash::Dotted)),
        )
    }

    /// Pixels that differ between two renders.
    fn differing(a: &[u8], b: &[u8]) -> usize {
        a.chunks(3).zip(b.chunks(3)).filter(|(p, q)| p != q).count()
    }

    #[test]
    fn text_is_rendered_from_the_embedded_font() {
        let with = figure("A title", "time (s)", "value", "sin t")
            .render_rgb()
            .unwrap();
        let without = figure("", "", "", "").render_rgb().unwrap();
        assert_eq!(with.len(), 600 * 400 * 3);
        // Title, axis descriptions and legend are text: hundreds of pixels of glyphs.
        let d = differing(&with, &without);
        assert!(d > 500, "only {d} pixels differ");
        // The title band (top 30 rows) holds dark glyph pixels.
        let dark = with[..600 * 30 * 3]
            .chunks(3)
            .filter(|p| p.iter().all(|&c| c < 128))
            .count();
        assert!(dark > 50, "{dark} dark pixels in the title band");
    }

    #[test]
    fn svg_has_the_labels_and_the_lines() {
        let svg = figure("A title", "time (s)", "value", "sin t")
            .to_svg()
            .unwrap();
        for s in ["A title", "time (s)", "value", "sin t", "<polyline"] {
            assert!(svg.contains(s), "{s} missing");
        }
    }

    #[test]
    fn log_axis_and_degenerate_data_render() {
        let t = [0.0, 1.0, 2.0, 3.0];
        let fig = Figure::new("log").size(400, 300).panel(
            Panel::new("t", "e")
                .log_y()
                .series(Series::new("e", &t, &[1.0, 1e-3, 0.0, f64::NAN])),
        );
        fig.render_rgb().unwrap();
        let flat = Figure::new("")
            .size(400, 300)
            .panel(Panel::new("t", "c").series(Series::new("c", &[1.0], &[2.0])));
        flat.render_rgb().unwrap();
        Figure::new("empty").size(400, 300).render_rgb().unwrap();
    }

    #[test]
    fn decimation_keeps_extremes_and_ends() {
        let pts: Vec<(f64, f64)> = (0..10_000)
            .map(|i| (i as f64, if i == 4321 { 100.0 } else { (i as f64).sin() }))
            .collect();
        let d = decimate(&pts, 500);
        assert!(d.len() <= 502);
        assert_eq!(d[0], pts[0]);
        assert_eq!(d.last(), pts.last());
        assert!(d.contains(&(4321.0, 100.0)));
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0));
    }

    #[test]
    fn ticks() {
        assert_eq!(tick(0.0), "0");
        assert_eq!(tick(2.5), "2.5");
        assert_eq!(tick(10.0), "10");
        assert_eq!(tick(1e-6), "1e-6");
        assert_eq!(tick(-0.00001), "-1e-5");
    }
}
