//! Figures of kanegen: planar trajectories of point R (the paper's
//! Figs. 5-12), time series such as the friction ratio Ff/Fn (Fig. 13), the
//! bowl's profile h(r) (eq. 46, Fig. 4) and outcome maps of parameter sweeps.
//!
//! Everything is drawn with `plotters` using only pure-Rust code: text is
//! rendered with the embedded DejaVu Sans font through plotters' `ab_glyph`
//! support, so no system fonts or C libraries are needed.
//!
//! The output format follows the path's extension: `.svg` or `.png`
//! (case-insensitive); anything else is an error.  The figure is written to a
//! temporary file in the target directory and renamed at the end, so a
//! half-written figure is never visible under the final name, and nothing is
//! left behind when an error occurs.
//!
//! Data are plain slices of `(x, y)` pairs: callers need nothing from
//! `plotters`.  Non-finite points are skipped (a line is broken there); a
//! figure with nothing drawable is an error, never a panic.

use std::fmt;
use std::fs::{self, File};
use std::io::{self, Write};
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};

use plotters::chart::SeriesAnno;
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::FontStyle;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// The embedded font (DejaVu Sans, Bitstream Vera license: see
/// `assets/fonts/LICENSE-DejaVu.txt`).
static FONT_BYTES: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

/// The font family every text style of this module uses; the embedded font
/// is registered under this name (plotters' default family), so any text
/// plotters draws by default finds it too.
const FONT: &str = "sans-serif";

// Nominal plotters font sizes.  plotters writes them to SVG as
// `font-size = size / 1.24` px and ab_glyph scales the PNG glyphs so that
// ascent - descent = size px (an em of 0.86 size for DejaVu Sans), so these
// give >= 24 px titles and >= 18 px axis labels in both formats.
const TITLE_SIZE: f64 = 30.0;
const SUBTITLE_SIZE: f64 = 24.0;
const AXIS_DESC_SIZE: f64 = 23.0;
const TICK_SIZE: f64 = 19.0;
const LEGEND_SIZE: f64 = 19.0;

const TRAJECTORY_SIZE: (u32, u32) = (900, 900);
const TIME_SERIES_SIZE: (u32, u32) = (1000, 600);
const PROFILE_SIZE: (u32, u32) = (1000, 600);
const MAP_SIZE: (u32, u32) = (1400, 650);

const MESH_BOLD: RGBColor = RGBColor(215, 215, 215);
const MESH_LIGHT: RGBColor = RGBColor(238, 238, 238);
const AXIS_COLOR: RGBColor = RGBColor(60, 60, 60);
const BAND_FILL: RGBColor = RGBColor(255, 228, 181);
const BAND_EDGE: RGBColor = RGBColor(230, 160, 60);
const MISSING: RGBColor = RGBColor(190, 190, 190);
const HLINE_COLOR: RGBColor = RGBColor(70, 70, 70);

/// Distinct colours for series and categories (a colour-blind friendly,
/// tab10-like palette), used in order.
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

// ---------------------------------------------------------------- public API

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SeriesKind {
    /// A thin solid line through the points (e.g. the full model).
    #[default]
    Line,
    /// A small filled dot at every point (e.g. an overlay model).
    Points,
    /// A dashed line through the points.
    DashedLine,
}

/// One data series: `points` are `(x, y)` pairs in data units.
#[derive(Debug, Clone, Copy)]
pub struct Series<'a> {
    /// Legend text (an empty label gets no legend entry).
    pub label: &'a str,
    /// The data; non-finite points are skipped (lines break there).
    pub points: &'a [(f64, f64)],
    /// How to draw the points.
    pub kind: SeriesKind,
}

/// One cell of a two-parameter sweep grid, at parameter values `(x, y)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapCell {
    /// First parameter (horizontal axis).
    pub x: f64,
    /// Second parameter (vertical axis).
    pub y: f64,
    /// Index into the `categories` passed to [`outcome_map`].
    pub category: usize,
    /// The value shown in the right panel (e.g. the time to fall); `None`
    /// (or a non-finite value) is drawn grey.
    pub value: Option<f64>,
}

/// Why a figure could not be written.  Every variant names the output path.
#[derive(Debug)]
#[non_exhaustive]
pub enum PlotError {
    /// The path's extension is neither `.svg` nor `.png`.
    UnsupportedFormat { path: PathBuf },
    /// There is nothing drawable (no series, or only empty / non-finite data).
    NoData { path: PathBuf, what: String },
    /// An argument is unusable (e.g. a torque band with r3 >= r4).
    InvalidInput { path: PathBuf, reason: String },
    /// Creating, writing or renaming the file failed.
    Io {
        path: PathBuf,
        action: &'static str,
        source: io::Error,
    },
    /// plotters failed while drawing or encoding.
    Render { path: PathBuf, message: String },
    /// The embedded font could not be registered.
    Font { path: PathBuf, message: String },
}

impl PlotError {
    /// The output path the error is about.
    pub fn path(&self) -> &Path {
        match self {
            PlotError::UnsupportedFormat { path }
            | PlotError::NoData { path, .. }
            | PlotError::InvalidInput { path, .. }
            | PlotError::Io { path, .. }
            | PlotError::Render { path, .. }
            | PlotError::Font { path, .. } => path,
        }
    }
}

impl fmt::Display for PlotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlotError::UnsupportedFormat { path } => write!(
                f,
                "cannot plot to {}: unsupported file extension (expected .svg or .png)",
                path.display()
            ),
            PlotError::NoData { path, what } => {
                write!(
                    f,
                    "cannot plot to {}: no data to draw ({what})",
                    path.display()
                )
            }
            PlotError::InvalidInput { path, reason } => {
                write!(f, "cannot plot to {}: {reason}", path.display())
            }
            PlotError::Io {
                path,
                action,
                source,
            } => write!(f, "cannot plot to {}: {action}: {source}", path.display()),
            PlotError::Render { path, message } => {
                write!(
                    f,
                    "cannot plot to {}: rendering failed: {message}",
                    path.display()
                )
            }
            PlotError::Font { path, message } => {
                write!(f, "cannot plot to {}: font: {message}", path.display())
            }
        }
    }
}

impl std::error::Error for PlotError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            PlotError::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// Planar trajectory of point R (x = q1, y = q2 in cm), like the paper's
/// Figs. 5-12: equal scale on both axes (square plot area, the same span
/// on both axes, centred on the data and the band, 6 % margin), the origin
/// marked when in view, the torque band `r3 < r < r4` (`band = Some((r3,
/// r4))`, cm) shaded as an annulus, and a legend (in a row under the title,
/// never over the data) when there is more than one series or a band.
/// A `Line` series is drawn 1 px thin, `DashedLine` and `Points` thicker.
/// 900x900 px for PNG.
pub fn trajectory(
    path: &Path,
    title: &str,
    series: &[Series],
    band: Option<(f64, f64)>,
) -> Result<(), PlotError> {
    let format = format_of(path)?;
    let series = clean_all(path, series)?;
    let band = check_band(path, band)?;
    let fig = TrajectoryFig {
        title,
        series,
        band,
    };
    render(path, format, TRAJECTORY_SIZE, &fig)
}

/// A time series (e.g. Fig. 13, Ff/Fn against time around its peak) with an
/// optional labelled horizontal reference line `hline = Some((value,
/// label))`.  A legend is drawn when there is more than one series or a
/// reference line.  1000x600 px for PNG.
pub fn time_series(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    hline: Option<(f64, &str)>,
) -> Result<(), PlotError> {
    let format = format_of(path)?;
    let series = clean_all(path, series)?;
    if let Some((v, _)) = hline
        && !v.is_finite()
    {
        return Err(PlotError::InvalidInput {
            path: path.to_path_buf(),
            reason: format!("reference line value {v} is not finite"),
        });
    }
    let fig = TimeSeriesFig {
        title,
        x_label,
        y_label,
        series,
        hline,
    };
    render(path, format, TIME_SERIES_SIZE, &fig)
}

/// The bowl's profile h(r): r (cm) on x, h (cm) on y, with the torque band
/// `r3 < r < r4` shaded as a vertical span.  1000x600 px for PNG.
pub fn profile(
    path: &Path,
    title: &str,
    points: &[(f64, f64)],
    band: Option<(f64, f64)>,
) -> Result<(), PlotError> {
    let format = format_of(path)?;
    let series = clean_all(
        path,
        &[Series {
            label: "h(r)",
            points,
            kind: SeriesKind::Line,
        }],
    )?;
    let band = check_band(path, band)?;
    let fig = ProfileFig {
        title,
        series,
        band,
    };
    render(path, format, PROFILE_SIZE, &fig)
}

/// Outcome map of a two-parameter sweep: the left panel colours each cell by
/// its category (with a legend giving the counts), the right panel shows
/// `value` with a viridis-like colour map and a colour bar (cells without a
/// value are grey).  Cell sizes are inferred from the distinct sorted x and
/// y values (each cell reaches half-way to its neighbours).  Cells with a
/// non-finite x or y are skipped; a category index beyond `categories` is
/// shown as "category N".  1400x650 px for PNG.
pub fn outcome_map(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    cells: &[MapCell],
    categories: &[&str],
    value_label: &str,
) -> Result<(), PlotError> {
    let format = format_of(path)?;
    let cells: Vec<MapCell> = cells
        .iter()
        .filter(|c| c.x.is_finite() && c.y.is_finite())
        .map(|c| MapCell {
            value: c.value.filter(|v| v.is_finite()),
            ..*c
        })
        .collect();
    if cells.is_empty() {
        return Err(PlotError::NoData {
            path: path.to_path_buf(),
            what: "no map cell has finite x and y".into(),
        });
    }
    let fig = MapFig::new(title, x_label, y_label, cells, categories, value_label);
    render(path, format, MAP_SIZE, &fig)
}

// ------------------------------------------------------- input preparation

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    Svg,
    Png,
}

fn format_of(path: &Path) -> Result<Format, PlotError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("svg") if path.file_name().is_some() => Ok(Format::Svg),
        Some("png") if path.file_name().is_some() => Ok(Format::Png),
        _ => Err(PlotError::UnsupportedFormat {
            path: path.to_path_buf(),
        }),
    }
}

/// A series with its non-finite points removed: lines are split into runs
/// of consecutive finite points.
struct Clean {
    label: String,
    kind: SeriesKind,
    segments: Vec<Vec<(f64, f64)>>,
}

impl Clean {
    fn points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.segments.iter().flatten().copied()
    }
}

fn clean(s: &Series) -> Option<Clean> {
    let mut segments: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current = Vec::new();
    for &(x, y) in s.points {
        if x.is_finite() && y.is_finite() {
            current.push((x, y));
        } else if !current.is_empty() && s.kind != SeriesKind::Points {
            segments.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        segments.push(current);
    }
    (!segments.is_empty()).then(|| Clean {
        label: s.label.to_string(),
        kind: s.kind,
        segments,
    })
}

fn clean_all(path: &Path, series: &[Series]) -> Result<Vec<Clean>, PlotError> {
    let cleaned: Vec<Clean> = series.iter().filter_map(clean).collect();
    if cleaned.is_empty() {
        let what = if series.is_empty() {
            "no series given".to_string()
        } else {
            format!(
                "all {} series are empty or have no finite points",
                series.len()
            )
        };
        return Err(PlotError::NoData {
            path: path.to_path_buf(),
            what,
        });
    }
    Ok(cleaned)
}

fn check_band(path: &Path, band: Option<(f64, f64)>) -> Result<Option<(f64, f64)>, PlotError> {
    match band {
        None => Ok(None),
        Some((r3, r4)) if r3.is_finite() && r4.is_finite() && 0.0 <= r3 && r3 < r4 => {
            Ok(Some((r3, r4)))
        }
        Some((r3, r4)) => Err(PlotError::InvalidInput {
            path: path.to_path_buf(),
            reason: format!("torque band ({r3}, {r4}) must satisfy 0 <= r3 < r4 (finite)"),
        }),
    }
}

// ------------------------------------------------------------- rendering

/// A figure that can draw itself on any plotters backend.
trait Figure {
    /// `raster` is true for bitmap output (PNG).
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        raster: bool,
    ) -> Result<(), String>;
}

/// Turns any displayable error (plotters' drawing errors) into a message.
trait OrMsg<T> {
    fn msg(self) -> Result<T, String>;
}

impl<T, E: fmt::Display> OrMsg<T> for Result<T, E> {
    fn msg(self) -> Result<T, String> {
        self.map_err(|e| e.to_string())
    }
}

fn ensure_font(path: &Path) -> Result<(), PlotError> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES)
                .map_err(|_| "the embedded DejaVuSans.ttf is not a valid font".to_string())
        })
        .clone()
        .map_err(|message| PlotError::Font {
            path: path.to_path_buf(),
            message,
        })
}

/// A fresh temporary path next to `path`, keeping its extension (the bitmap
/// backend chooses the encoder by extension).
fn temp_path(path: &Path, format: Format) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = match format {
        Format::Svg => "svg",
        Format::Png => "png",
    };
    path.with_file_name(format!(".{name}.{}-{n}.tmp.{ext}", std::process::id()))
}

/// Removes the temporary file unless disarmed (also on early returns).
struct TempGuard(Option<PathBuf>);

impl Drop for TempGuard {
    fn drop(&mut self) {
        if let Some(p) = self.0.take() {
            let _ = fs::remove_file(p);
        }
    }
}

fn render<F: Figure>(
    path: &Path,
    format: Format,
    size: (u32, u32),
    fig: &F,
) -> Result<(), PlotError> {
    ensure_font(path)?;
    let io_err = |action: &'static str| {
        move |source: io::Error| PlotError::Io {
            path: path.to_path_buf(),
            action,
            source,
        }
    };
    let render_err = |message: String| PlotError::Render {
        path: path.to_path_buf(),
        message,
    };
    let tmp = temp_path(path, format);
    let mut file = File::create_new(&tmp).map_err(io_err("cannot create the temporary file"))?;
    let mut guard = TempGuard(Some(tmp.clone()));
    match format {
        Format::Svg => {
            let mut text = String::new();
            {
                let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
                draw_on(&root, fig, false).map_err(render_err)?;
            }
            file.write_all(text.as_bytes())
                .map_err(io_err("cannot write the temporary file"))?;
        }
        Format::Png => {
            drop(file);
            {
                let root = BitMapBackend::new(&tmp, size).into_drawing_area();
                draw_on(&root, fig, true).map_err(render_err)?;
            }
            file = File::open(&tmp).map_err(io_err("cannot reopen the temporary file"))?;
        }
    }
    file.sync_all()
        .map_err(io_err("cannot flush the temporary file"))?;
    drop(file);
    fs::rename(&tmp, path).map_err(io_err("cannot rename the temporary file"))?;
    guard.0 = None;
    Ok(())
}

fn draw_on<DB: DrawingBackend, F: Figure>(
    root: &DrawingArea<DB, Shift>,
    fig: &F,
    raster: bool,
) -> Result<(), String> {
    root.fill(&WHITE).msg()?;
    fig.draw(root, raster)?;
    root.present().msg()
}

// ------------------------------------------------------------ helpers

fn font(size: f64) -> TextStyle<'static> {
    (FONT, size).into_font().color(&BLACK)
}

fn title_font() -> TextStyle<'static> {
    font(TITLE_SIZE)
}

/// Draws the title (if any) and returns the area below it.
fn titled<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>, String> {
    if title.trim().is_empty() {
        return Ok(root.clone());
    }
    let area = root.margin(8, 0, 0, 0);
    area.titled(title, title_font()).msg()
}

/// Bounding box of points: (xmin, xmax, ymin, ymax), or None if empty.
fn bbox(points: impl Iterator<Item = (f64, f64)>) -> Option<(f64, f64, f64, f64)> {
    points.fold(None, |b, (x, y)| {
        Some(match b {
            None => (x, x, y, y),
            Some((x0, x1, y0, y1)) => (x0.min(x), x1.max(x), y0.min(y), y1.max(y)),
        })
    })
}

/// `lo..hi` widened by `frac` of its span on both sides (and made non-empty).
fn padded(lo: f64, hi: f64, frac: f64) -> Range<f64> {
    let span = hi - lo;
    if span > 0.0 && span.is_finite() {
        (lo - frac * span)..(hi + frac * span)
    } else {
        let d = if lo.abs() > 0.0 { lo.abs() * 0.1 } else { 1.0 };
        (lo - d)..(hi + d)
    }
}

fn series_style(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// What a legend entry looks like.
#[derive(Clone, Copy)]
enum LegendMark {
    Line(RGBColor, u32),
    Dashed(RGBColor, u32),
    Dot(RGBColor),
    Swatch(RGBColor, RGBColor),
}

type Chart2d<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Registers `mark` as the legend entry of a just-drawn series.
fn add_legend<'a, DB: DrawingBackend + 'a>(
    anno: &mut SeriesAnno<'a, DB>,
    label: &str,
    mark: LegendMark,
) {
    anno.label(label.to_string());
    match mark {
        LegendMark::Line(c, w) => {
            anno.legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(w))
            });
        }
        LegendMark::Dashed(c, w) => {
            anno.legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (7, 0)], c.stroke_width(w))
                    + PathElement::new(vec![(11, 0), (18, 0)], c.stroke_width(w))
                    + PathElement::new(vec![(22, 0), (26, 0)], c.stroke_width(w))
            });
        }
        LegendMark::Dot(c) => {
            anno.legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + Circle::new((5, 0), 3, c.filled())
                    + Circle::new((19, 0), 3, c.filled())
            });
        }
        LegendMark::Swatch(fill, edge) => {
            anno.legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + Rectangle::new([(0, -7), (24, 7)], fill.filled())
                    + Rectangle::new([(0, -7), (24, 7)], edge.stroke_width(1))
            });
        }
    }
}

/// Draws a 1-px anti-aliased polyline (pixel coordinates of `root`) for
/// bitmap output.  plotters' own 1-px line rasteriser (0.3.7) drops pixels
/// near the end of short, shallow segments, which makes dense trajectories
/// look dashed; Wu's algorithm on the integer pixel coordinates does not.
fn thin_path<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    pixels: &[(i32, i32)],
    c: RGBColor,
) -> Result<(), String> {
    let mut prev: Option<(i32, i32)> = None;
    for &p in pixels {
        match prev {
            Some(q) if q == p => continue,
            Some(q) => wu_line(q, p, |x, y, alpha| {
                root.draw(&Pixel::new((x, y), c.mix(alpha))).msg()
            })?,
            None => root.draw(&Pixel::new(p, c)).msg()?,
        }
        prev = Some(p);
    }
    Ok(())
}

/// Wu's anti-aliased line from `a` to `b` (both end pixels at full strength).
fn wu_line<E>(
    a: (i32, i32),
    b: (i32, i32),
    mut plot: impl FnMut(i32, i32, f64) -> Result<(), E>,
) -> Result<(), E> {
    let steep = (b.1 - a.1).abs() > (b.0 - a.0).abs();
    let (mut a, mut b) = if steep {
        ((a.1, a.0), (b.1, b.0))
    } else {
        (a, b)
    };
    if a.0 > b.0 {
        std::mem::swap(&mut a, &mut b);
    }
    let mut put = |x: i32, y: i32, alpha: f64| {
        if alpha < 1.0 / 255.0 {
            Ok(())
        } else if steep {
            plot(y, x, alpha)
        } else {
            plot(x, y, alpha)
        }
    };
    put(a.0, a.1, 1.0)?;
    put(b.0, b.1, 1.0)?;
    let dx = f64::from(b.0 - a.0);
    let grad = if dx > 0.0 {
        f64::from(b.1 - a.1) / dx
    } else {
        0.0
    };
    let mut y = f64::from(a.1) + grad;
    for x in a.0 + 1..b.0 {
        let yf = y.floor();
        let f = y - yf;
        put(x, yf as i32, 1.0 - f)?;
        put(x, yf as i32 + 1, f)?;
        y += grad;
    }
    Ok(())
}

/// Draws one cleaned series in colour `c`, with a legend entry if asked.
fn draw_clean<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart2d<'a, DB>,
    s: &Clean,
    c: RGBColor,
    width: u32,
    legend: bool,
    raster: Option<&DrawingArea<DB, Shift>>,
) -> Result<(), String> {
    let legend = legend && !s.label.trim().is_empty();
    match (s.kind, raster) {
        (SeriesKind::Line, Some(root)) if width == 1 => {
            for seg in &s.segments {
                let px: Vec<(i32, i32)> = seg.iter().map(|p| chart.backend_coord(p)).collect();
                thin_path(root, &px, c)?;
            }
            if legend {
                // An empty series carrying the legend entry.
                let anno = chart
                    .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
                    .msg()?;
                add_legend(anno, &s.label, LegendMark::Line(c, width));
            }
        }
        (SeriesKind::Line, _) => {
            for (k, seg) in s.segments.iter().enumerate() {
                let anno = chart
                    .draw_series(LineSeries::new(seg.iter().copied(), c.stroke_width(width)))
                    .msg()?;
                if legend && k == 0 {
                    add_legend(anno, &s.label, LegendMark::Line(c, width));
                }
            }
        }
        (SeriesKind::DashedLine, _) => {
            for (k, seg) in s.segments.iter().enumerate() {
                let anno = chart
                    .draw_series(DashedLineSeries::new(
                        seg.iter().copied(),
                        9,
                        6,
                        c.stroke_width(width.max(2)),
                    ))
                    .msg()?;
                if legend && k == 0 {
                    add_legend(anno, &s.label, LegendMark::Dashed(c, width.max(2)));
                }
            }
        }
        (SeriesKind::Points, _) => {
            let anno = chart
                .draw_series(s.points().map(|p| Circle::new(p, 2, c.filled())))
                .msg()?;
            if legend {
                add_legend(anno, &s.label, LegendMark::Dot(c));
            }
        }
    }
    Ok(())
}

/// Picks the legend corner covering the fewest data points.  `w`, `h` are
/// the legend's size as fractions of the plot area.
fn legend_corner(
    points: &[(f64, f64)],
    xr: &Range<f64>,
    yr: &Range<f64>,
    w: f64,
    h: f64,
) -> SeriesLabelPosition {
    let (w, h) = (w.clamp(0.0, 1.0), h.clamp(0.0, 1.0));
    let sx = xr.end - xr.start;
    let sy = yr.end - yr.start;
    // (position, left?, top?) in order of preference.
    let corners = [
        (SeriesLabelPosition::UpperRight, false, true),
        (SeriesLabelPosition::UpperLeft, true, true),
        (SeriesLabelPosition::LowerRight, false, false),
        (SeriesLabelPosition::LowerLeft, true, false),
    ];
    let count = |left: bool, top: bool| {
        points
            .iter()
            .filter(|&&(x, y)| {
                let u = (x - xr.start) / sx;
                let v = (y - yr.start) / sy;
                let in_x = if left { u <= w } else { u >= 1.0 - w };
                let in_y = if top { v >= 1.0 - h } else { v <= h };
                in_x && in_y
            })
            .count()
    };
    let mut best = (usize::MAX, SeriesLabelPosition::UpperRight);
    for (pos, left, top) in corners {
        let n = count(left, top);
        if n < best.0 {
            best = (n, pos);
        }
    }
    best.1
}

/// Approximate legend box size in pixels for these labels.
fn legend_size<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, labels: &[&str]) -> (f64, f64) {
    let style = font(LEGEND_SIZE);
    let text_w = labels
        .iter()
        .map(|l| area.estimate_text_size(l, &style).map(|s| s.0).unwrap_or(0))
        .max()
        .unwrap_or(0);
    let w = f64::from(text_w) + 70.0;
    let h = labels.len() as f64 * (LEGEND_SIZE + 10.0) + 20.0;
    (w, h)
}

fn draw_legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart2d<'a, DB>,
    pos: SeriesLabelPosition,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .position(pos)
        .margin(12)
        .legend_area_size(30)
        .label_font(font(LEGEND_SIZE))
        .background_style(WHITE.mix(0.88))
        .border_style(AXIS_COLOR)
        .draw()
        .msg()
}

fn mesh<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart2d<'a, DB>,
    x_desc: &str,
    y_desc: &str,
) -> Result<(), String> {
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_labels(9)
        .y_labels(9)
        .label_style(font(TICK_SIZE))
        .axis_desc_style(font(AXIS_DESC_SIZE))
        .bold_line_style(MESH_BOLD)
        .light_line_style(MESH_LIGHT)
        .axis_style(AXIS_COLOR)
        .draw()
        .msg()
}

// ------------------------------------------------------------ trajectory

struct TrajectoryFig<'a> {
    title: &'a str,
    series: Vec<Clean>,
    band: Option<(f64, f64)>,
}

/// Vertices of a circle of radius `r` about the origin.
fn circle_points(r: f64, n: usize) -> impl Iterator<Item = (f64, f64)> {
    (0..=n).map(move |k| {
        let t = std::f64::consts::TAU * k as f64 / n as f64;
        (r * t.cos(), r * t.sin())
    })
}

impl Figure for TrajectoryFig<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        raster: bool,
    ) -> Result<(), String> {
        let area = titled(root, self.title)?;

        // The legend goes in rows under the title, never over the data.
        let band_label = self
            .band
            .map(|(r3, r4)| format!("torque band {} < r < {} cm", fmt_num(r3), fmt_num(r4)));
        let legend = self.series.len() > 1 || self.band.is_some();
        let area = if legend {
            let mut entries: Vec<(&str, LegendMark)> = Vec::new();
            if let Some(label) = &band_label {
                entries.push((label, LegendMark::Swatch(BAND_FILL, BAND_EDGE)));
            }
            for (i, s) in self.series.iter().enumerate() {
                let c = series_style(i);
                let mark = match s.kind {
                    SeriesKind::Line => LegendMark::Line(c, 2),
                    SeriesKind::DashedLine => LegendMark::Dashed(c, 2),
                    SeriesKind::Points => LegendMark::Dot(c),
                };
                if !s.label.trim().is_empty() {
                    entries.push((&s.label, mark));
                }
            }
            legend_strip(&area, &entries)?
        } else {
            area
        };

        // Extent: the data and the band, as a square.
        let mut extra = Vec::new();
        if let Some((_, r4)) = self.band {
            extra.extend([(-r4, -r4), (r4, r4)]);
        }
        let all = self.series.iter().flat_map(Clean::points);
        let (x0, x1, y0, y1) = bbox(all.chain(extra.iter().copied())).ok_or("no finite points")?;
        let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
        let mut half = 0.5 * (x1 - x0).max(y1 - y0) * 1.06;
        if !(half > 0.0 && half.is_finite()) {
            half = 1.0;
        }

        // Square plot area: fixed label areas, the spare length goes into
        // the margins.
        let (w, h) = area.dim_in_pixel();
        let (ylab, xlab, m) = (95_i32, 75_i32, 16_i32);
        let aw = w as i32 - ylab - 2 * m;
        let ah = h as i32 - xlab - 2 * m;
        let side = aw.min(ah).max(50);
        let (extra_w, extra_h) = ((aw - side).max(0), (ah - side).max(0));
        let builder = || {
            let mut b = ChartBuilder::on(&area);
            b.margin_left(m + extra_w / 2)
                .margin_right(m + extra_w - extra_w / 2)
                .margin_top(m + extra_h / 2)
                .margin_bottom(m + extra_h - extra_h / 2)
                .x_label_area_size(xlab)
                .y_label_area_size(ylab);
            b
        };
        // Exactly equal units per pixel, whatever rounding did to the area.
        let (pw, ph) = builder()
            .build_cartesian_2d(0.0..1.0, 0.0..1.0)
            .msg()?
            .plotting_area()
            .dim_in_pixel();
        let unit = 2.0 * half / f64::from(pw.min(ph).max(1));
        let (hx, hy) = (unit * f64::from(pw) / 2.0, unit * f64::from(ph) / 2.0);
        let xr = (cx - hx)..(cx + hx);
        let yr = (cy - hy)..(cy + hy);
        let mut chart = builder().build_cartesian_2d(xr.clone(), yr.clone()).msg()?;

        if let Some((r3, r4)) = self.band {
            let n = 360;
            let ring: Vec<(f64, f64)> = circle_points(r4, n)
                .chain(circle_points(r3, n).collect::<Vec<_>>().into_iter().rev())
                .collect();
            chart
                .draw_series(std::iter::once(Polygon::new(ring, BAND_FILL.filled())))
                .msg()?;
        }
        mesh(&mut chart, "x = q1 (cm)", "y = q2 (cm)")?;
        if let Some((r3, r4)) = self.band {
            for r in [r3, r4] {
                if r <= 0.0 {
                    continue;
                }
                if raster {
                    let px: Vec<(i32, i32)> = circle_points(r, 360)
                        .map(|p| chart.backend_coord(&p))
                        .collect();
                    thin_path(root, &px, BAND_EDGE)?;
                } else {
                    chart
                        .draw_series(LineSeries::new(
                            circle_points(r, 360),
                            BAND_EDGE.stroke_width(1),
                        ))
                        .msg()?;
                }
            }
        }
        for (i, s) in self.series.iter().enumerate() {
            draw_clean(
                &mut chart,
                s,
                series_style(i),
                1,
                false,
                raster.then_some(root),
            )?;
        }
        // The origin O, when it is in view (plotters does not clip).
        if xr.contains(&0.0) && yr.contains(&0.0) {
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at((0.0, 0.0))
                        + Cross::new((0, 0), 7, BLACK.stroke_width(2))
                        + Text::new("O", (6, 4), font(TICK_SIZE)),
                ))
                .msg()?;
        }
        Ok(())
    }
}

/// Draws a legend mark centred vertically at `(x, y)` (pixels of `area`),
/// 26 px wide.
fn draw_mark<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    mark: LegendMark,
    (x, y): (i32, i32),
) -> Result<(), String> {
    match mark {
        LegendMark::Line(c, w) => area
            .draw(&PathElement::new(
                vec![(x, y), (x + 26, y)],
                c.stroke_width(w),
            ))
            .msg(),
        LegendMark::Dashed(c, w) => {
            for (a, b) in [(0, 7), (10, 17), (20, 26)] {
                area.draw(&PathElement::new(
                    vec![(x + a, y), (x + b, y)],
                    c.stroke_width(w),
                ))
                .msg()?;
            }
            Ok(())
        }
        LegendMark::Dot(c) => {
            for dx in [5, 13, 21] {
                area.draw(&Circle::new((x + dx, y), 3, c.filled())).msg()?;
            }
            Ok(())
        }
        LegendMark::Swatch(fill, edge) => {
            area.draw(&Rectangle::new(
                [(x, y - 8), (x + 26, y + 8)],
                fill.filled(),
            ))
            .msg()?;
            area.draw(&Rectangle::new(
                [(x, y - 8), (x + 26, y + 8)],
                edge.stroke_width(1),
            ))
            .msg()
        }
    }
}

/// Draws the legend entries in centred rows at the top of `area` and
/// returns the area below them.
fn legend_strip<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(&str, LegendMark)],
) -> Result<DrawingArea<DB, Shift>, String> {
    if entries.is_empty() {
        return Ok(area.clone());
    }
    let style = font(LEGEND_SIZE);
    let (w, _) = area.dim_in_pixel();
    let avail = w as i32 - 40;
    let (mark_w, gap, sep, row_h) = (26, 8, 34, 30);
    // Lay the entries out in rows of at most `avail` pixels.
    let mut rows: Vec<Vec<(usize, i32)>> = vec![Vec::new()];
    let mut row_w = 0;
    for (i, (label, _)) in entries.iter().enumerate() {
        let tw = area.estimate_text_size(label, &style).map_or(0, |s| s.0) as i32;
        let ew = mark_w + gap + tw;
        let row = rows.last_mut().expect("rows is never empty");
        let need = if row.is_empty() { ew } else { row_w + sep + ew };
        if need > avail && !row.is_empty() {
            rows.push(vec![(i, ew)]);
            row_w = ew;
        } else {
            row.push((i, ew));
            row_w = need;
        }
    }
    for (r, row) in rows.iter().enumerate() {
        let total: i32 = row.iter().map(|e| e.1).sum::<i32>() + sep * (row.len() as i32 - 1);
        let mut x = (w as i32 - total) / 2;
        let y = 6 + row_h * r as i32 + row_h / 2;
        for &(i, ew) in row {
            let (label, mark) = entries[i];
            draw_mark(area, mark, (x, y))?;
            let text = style.pos(Pos::new(HPos::Left, VPos::Center));
            area.draw(&Text::new(label, (x + mark_w + gap, y), text))
                .msg()?;
            x += ew + sep;
        }
    }
    let h = 6 + row_h * rows.len() as i32 + 4;
    Ok(area.split_vertically(h).1)
}

/// A short decimal rendering of a number (no trailing zeros).
fn fmt_num(v: f64) -> String {
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
}

// ----------------------------------------------------------- time series

struct TimeSeriesFig<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    series: Vec<Clean>,
    hline: Option<(f64, &'a str)>,
}

impl Figure for TimeSeriesFig<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        _raster: bool,
    ) -> Result<(), String> {
        let area = titled(root, self.title)?;
        let all = self.series.iter().flat_map(Clean::points);
        let (x0, x1, mut y0, mut y1) = bbox(all).ok_or("no finite points")?;
        let hline = self.hline.map(|(v, label)| {
            let text = if label.trim().is_empty() {
                fmt_num(v)
            } else {
                label.to_string()
            };
            (v, text)
        });
        if let Some((v, _)) = hline {
            y0 = y0.min(v);
            y1 = y1.max(v);
        }
        let legend = self.series.len() > 1 || hline.is_some();
        let mut labels: Vec<&str> = hline.iter().map(|(_, t)| t.as_str()).collect();
        labels.extend(self.series.iter().map(|s| s.label.as_str()));
        labels.retain(|l| !l.trim().is_empty());

        let xr = padded(x0, x1, 0.01);
        let mut yr = padded(y0, y1, 0.08);
        // Headroom above the data for the legend, if that costs less than
        // 40 % of the height; otherwise the emptiest corner is used.
        let (x_area, y_area, margin) = (70, 100, 16);
        let mut corner = None;
        if legend && !labels.is_empty() {
            let (_, lh) = legend_size(&area, &labels);
            let ph = f64::from(area.dim_in_pixel().1) - f64::from(x_area + 2 * margin);
            let f = (lh + 16.0) / ph.max(1.0);
            if f < 0.4 {
                yr.end = yr.start + (yr.end - yr.start) / (1.0 - f);
                corner = Some(SeriesLabelPosition::UpperRight);
            }
        }
        let mut chart = ChartBuilder::on(&area)
            .margin(margin)
            .margin_right(36)
            .x_label_area_size(x_area)
            .y_label_area_size(y_area)
            .build_cartesian_2d(xr.clone(), yr.clone())
            .msg()?;
        mesh(&mut chart, self.x_label, self.y_label)?;

        let mut pts: Vec<(f64, f64)> = Vec::new();
        if let Some((v, text)) = &hline {
            let anno = chart
                .draw_series(DashedLineSeries::new(
                    [(xr.start, *v), (xr.end, *v)],
                    12,
                    7,
                    HLINE_COLOR.stroke_width(2),
                ))
                .msg()?;
            if !text.trim().is_empty() {
                add_legend(anno, text, LegendMark::Dashed(HLINE_COLOR, 2));
            }
            let n = 50;
            pts.extend((0..=n).map(|k| (xr.start + (xr.end - xr.start) * k as f64 / n as f64, *v)));
        }
        for (i, s) in self.series.iter().enumerate() {
            draw_clean(&mut chart, s, series_style(i), 2, legend, None)?;
            pts.extend(s.points());
        }
        if legend && !labels.is_empty() {
            let pos = match corner {
                Some(pos) => pos,
                None => {
                    let (lw, lh) = legend_size(&area, &labels);
                    let (pw, ph) = chart.plotting_area().dim_in_pixel();
                    legend_corner(&pts, &xr, &yr, lw / f64::from(pw), lh / f64::from(ph))
                }
            };
            draw_legend(&mut chart, pos)?;
        }
        Ok(())
    }
}

// --------------------------------------------------------------- profile

struct ProfileFig<'a> {
    title: &'a str,
    series: Vec<Clean>,
    band: Option<(f64, f64)>,
}

impl Figure for ProfileFig<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        _raster: bool,
    ) -> Result<(), String> {
        let area = titled(root, self.title)?;
        let all = self.series.iter().flat_map(Clean::points);
        let (mut x0, mut x1, y0, y1) = bbox(all).ok_or("no finite points")?;
        if let Some((r3, r4)) = self.band {
            x0 = x0.min(r3);
            x1 = x1.max(r4);
        }
        let xr = padded(x0, x1, 0.01);
        let yr = padded(y0, y1, 0.08);
        let mut chart = ChartBuilder::on(&area)
            .margin(16)
            .margin_right(36)
            .x_label_area_size(70)
            .y_label_area_size(110)
            .build_cartesian_2d(xr.clone(), yr.clone())
            .msg()?;
        if let Some((r3, r4)) = self.band {
            let anno = chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(r3, yr.start), (r4, yr.end)],
                    BAND_FILL.filled(),
                )))
                .msg()?;
            add_legend(
                anno,
                &format!("torque band {} < r < {} cm", fmt_num(r3), fmt_num(r4)),
                LegendMark::Swatch(BAND_FILL, BAND_EDGE),
            );
        }
        mesh(&mut chart, "r (cm)", "h (cm)")?;
        if let Some((r3, r4)) = self.band {
            for r in [r3, r4] {
                chart
                    .draw_series(LineSeries::new(
                        [(r, yr.start), (r, yr.end)],
                        BAND_EDGE.stroke_width(1),
                    ))
                    .msg()?;
            }
        }
        let legend = self.band.is_some();
        for (i, s) in self.series.iter().enumerate() {
            draw_clean(&mut chart, s, series_style(i), 2, legend, None)?;
        }
        if legend {
            let mut labels: Vec<String> = self.series.iter().map(|s| s.label.clone()).collect();
            if let Some((r3, r4)) = self.band {
                labels.push(format!(
                    "torque band {} < r < {} cm",
                    fmt_num(r3),
                    fmt_num(r4)
                ));
            }
            let labels: Vec<&str> = labels.iter().map(String::as_str).collect();
            let (lw, lh) = legend_size(&area, &labels);
            let (pw, ph) = chart.plotting_area().dim_in_pixel();
            let pts: Vec<(f64, f64)> = self.series.iter().flat_map(Clean::points).collect();
            let pos = legend_corner(&pts, &xr, &yr, lw / f64::from(pw), lh / f64::from(ph));
            draw_legend(&mut chart, pos)?;
        }
        Ok(())
    }
}

// ----------------------------------------------------------- outcome map

/// Viridis-like colour ramp: `t` in [0, 1] (clamped; NaN gives the start).
fn viridis(t: f64) -> RGBColor {
    const STOPS: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (71, 44, 122),
        (59, 81, 139),
        (44, 113, 142),
        (33, 145, 140),
        (39, 173, 129),
        (92, 200, 99),
        (170, 220, 50),
        (253, 231, 37),
    ];
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let s = t * (STOPS.len() - 1) as f64;
    let i = (s.floor() as usize).min(STOPS.len() - 2);
    let f = s - i as f64;
    let lerp = |a: u8, b: u8| (f64::from(a) + (f64::from(b) - f64::from(a)) * f).round() as u8;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    RGBColor(lerp(a.0, b.0), lerp(a.1, b.1), lerp(a.2, b.2))
}

/// Distinct sorted values (merging values closer than a tiny tolerance) and
/// the cell boundaries half-way between neighbours.
struct Axis {
    values: Vec<f64>,
    edges: Vec<f64>,
}

impl Axis {
    fn new(raw: impl Iterator<Item = f64>) -> Axis {
        let mut v: Vec<f64> = raw.collect();
        v.sort_by(f64::total_cmp);
        let scale = v
            .iter()
            .fold(0.0_f64, |m, x| m.max(x.abs()))
            .max(f64::MIN_POSITIVE);
        let tol = scale * 1e-9;
        let mut values: Vec<f64> = Vec::new();
        for x in v {
            if values.last().is_none_or(|&l| x - l > tol) {
                values.push(x);
            }
        }
        let n = values.len();
        let mut edges = Vec::with_capacity(n + 1);
        if n == 1 {
            let d = if values[0] != 0.0 {
                values[0].abs() * 0.1
            } else {
                0.5
            };
            edges.extend([values[0] - d, values[0] + d]);
        } else {
            edges.push(values[0] - (values[1] - values[0]) / 2.0);
            for w in values.windows(2) {
                edges.push((w[0] + w[1]) / 2.0);
            }
            edges.push(values[n - 1] + (values[n - 1] - values[n - 2]) / 2.0);
        }
        Axis { values, edges }
    }

    /// Index of the value nearest to `x`.
    fn index(&self, x: f64) -> usize {
        let i = self.values.partition_point(|&v| v < x);
        if i == 0 {
            0
        } else if i == self.values.len() || x - self.values[i - 1] <= self.values[i] - x {
            i - 1
        } else {
            i
        }
    }

    fn span(&self, x: f64) -> (f64, f64) {
        let i = self.index(x);
        (self.edges[i], self.edges[i + 1])
    }

    fn range(&self) -> Range<f64> {
        self.edges[0]..self.edges[self.edges.len() - 1]
    }
}

struct MapFig<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    cells: Vec<MapCell>,
    names: Vec<String>,
    /// How many of `names` the caller gave.
    named: usize,
    counts: Vec<usize>,
    value_label: &'a str,
    xa: Axis,
    ya: Axis,
}

impl<'a> MapFig<'a> {
    fn new(
        title: &'a str,
        x_label: &'a str,
        y_label: &'a str,
        cells: Vec<MapCell>,
        categories: &[&str],
        value_label: &'a str,
    ) -> Self {
        let ncat = cells
            .iter()
            .map(|c| c.category + 1)
            .max()
            .unwrap_or(0)
            .max(categories.len());
        let names = (0..ncat)
            .map(|i| match categories.get(i) {
                Some(n) => n.to_string(),
                None => format!("category {i}"),
            })
            .collect();
        let mut counts = vec![0; ncat];
        for c in &cells {
            counts[c.category] += 1;
        }
        let xa = Axis::new(cells.iter().map(|c| c.x));
        let ya = Axis::new(cells.iter().map(|c| c.y));
        MapFig {
            title,
            x_label,
            y_label,
            cells,
            names,
            named: categories.len(),
            counts,
            value_label,
            xa,
            ya,
        }
    }

    /// Builds a panel's chart (with its subtitle) on `area`.
    fn panel<'b, DB: DrawingBackend>(
        &self,
        area: &'b DrawingArea<DB, Shift>,
        subtitle: &str,
    ) -> Result<Chart2d<'b, DB>, String> {
        ChartBuilder::on(area)
            .caption(subtitle, font(SUBTITLE_SIZE))
            .margin(12)
            .margin_right(18)
            .x_label_area_size(70)
            .y_label_area_size(95)
            .build_cartesian_2d(self.xa.range(), self.ya.range())
            .msg()
    }

    fn draw_cells<DB: DrawingBackend>(
        &self,
        chart: &mut Chart2d<'_, DB>,
        color: impl Fn(&MapCell) -> RGBColor,
    ) -> Result<(), String> {
        let (pw, ph) = chart.plotting_area().dim_in_pixel();
        let borders = f64::from(pw) / self.xa.values.len() as f64 >= 10.0
            && f64::from(ph) / self.ya.values.len() as f64 >= 10.0;
        chart
            .draw_series(self.cells.iter().map(|c| {
                let (x0, x1) = self.xa.span(c.x);
                let (y0, y1) = self.ya.span(c.y);
                Rectangle::new([(x0, y0), (x1, y1)], color(c).filled())
            }))
            .msg()?;
        if borders {
            chart
                .draw_series(self.cells.iter().map(|c| {
                    let (x0, x1) = self.xa.span(c.x);
                    let (y0, y1) = self.ya.span(c.y);
                    Rectangle::new([(x0, y0), (x1, y1)], WHITE.stroke_width(1))
                }))
                .msg()?;
        }
        Ok(())
    }

    fn map_mesh<'b, DB: DrawingBackend + 'b>(
        &self,
        chart: &mut Chart2d<'b, DB>,
    ) -> Result<(), String> {
        let nx = self.xa.values.len().clamp(2, 9);
        let ny = self.ya.values.len().clamp(2, 9);
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(self.x_label)
            .y_desc(self.y_label)
            .x_labels(nx)
            .y_labels(ny)
            .label_style(font(TICK_SIZE))
            .axis_desc_style(font(AXIS_DESC_SIZE))
            .axis_style(AXIS_COLOR)
            .draw()
            .msg()
    }
}

fn category_color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

impl Figure for MapFig<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        _raster: bool,
    ) -> Result<(), String> {
        let area = titled(root, self.title)?;
        let (w, _) = area.dim_in_pixel();
        let (left, right) = area.split_horizontally(w / 2);
        let (lw, _) = left.dim_in_pixel();
        let (rw, _) = right.dim_in_pixel();

        // Left panel: categories, with a legend strip on its right.
        let style = font(LEGEND_SIZE);
        // Named categories always, unnamed ones only when they occur.
        let entries: Vec<(usize, String)> = self
            .names
            .iter()
            .zip(&self.counts)
            .enumerate()
            .filter(|&(i, (_, &n))| i < self.named || n > 0)
            .map(|(i, (name, n))| (i, format!("{name} ({n})")))
            .collect();
        let text_w = entries
            .iter()
            .map(|(_, e)| area.estimate_text_size(e, &style).map_or(0, |s| s.0))
            .max()
            .unwrap_or(0);
        let strip = (text_w + 56).clamp(110, lw / 2);
        let (cat_area, legend_area) = left.split_horizontally(lw - strip);
        let mut chart = self.panel(&cat_area, "outcome")?;
        self.draw_cells(&mut chart, |c| category_color(c.category))?;
        self.map_mesh(&mut chart)?;
        let plot_y = chart.plotting_area().get_pixel_range().1;
        let base_y = legend_area.get_base_pixel().1;
        for (row, (i, entry)) in entries.iter().enumerate() {
            let y = plot_y.start - base_y + 8 + 32 * row as i32;
            let c = category_color(*i);
            legend_area
                .draw(&Rectangle::new([(6, y), (28, y + 22)], c.filled()))
                .msg()?;
            legend_area
                .draw(&Rectangle::new(
                    [(6, y), (28, y + 22)],
                    AXIS_COLOR.stroke_width(1),
                ))
                .msg()?;
            legend_area
                .draw(&Text::new(entry.as_str(), (36, y + 2), style.clone()))
                .msg()?;
        }

        // Right panel: the value, with a colour bar.
        let (val_area, bar_area) = right.split_horizontally(rw.saturating_sub(170));
        let subtitle = if self.value_label.trim().is_empty() {
            "value"
        } else {
            self.value_label
        };
        let mut chart = self.panel(&val_area, subtitle)?;
        let finite: Vec<f64> = self.cells.iter().filter_map(|c| c.value).collect();
        let (vmin, vmax) = finite
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        let vr = if finite.is_empty() {
            0.0..1.0
        } else if vmax > vmin {
            vmin..vmax
        } else {
            padded(vmin, vmax, 0.0)
        };
        let to_color = |v: f64| viridis((v - vr.start) / (vr.end - vr.start));
        self.draw_cells(&mut chart, |c| c.value.map_or(MISSING, to_color))?;
        self.map_mesh(&mut chart)?;

        // Colour bar aligned with the value panel's plotting area.
        let plot_y = chart.plotting_area().get_pixel_range().1;
        let bar_y = bar_area.get_pixel_range().1;
        let top = (plot_y.start - bar_y.start).max(0);
        let bottom = (bar_y.end - plot_y.end).max(0);
        if !finite.is_empty() {
            let mut bar = ChartBuilder::on(&bar_area)
                .margin_top(top)
                .margin_bottom(bottom)
                .margin_left(10)
                .margin_right(8)
                .right_y_label_area_size(110)
                .build_cartesian_2d(0.0..1.0, vr.clone())
                .msg()?;
            let steps = 128;
            let dv = (vr.end - vr.start) / steps as f64;
            bar.draw_series((0..steps).map(|k| {
                let v0 = vr.start + dv * k as f64;
                Rectangle::new(
                    [(0.0, v0), (1.0, v0 + dv)],
                    to_color(v0 + dv / 2.0).filled(),
                )
            }))
            .msg()?;
            bar.configure_mesh()
                .set_tick_mark_size(LabelAreaPosition::Right, 6)
                .disable_mesh()
                .disable_x_axis()
                .y_labels(7)
                .y_desc(subtitle)
                .label_style(font(TICK_SIZE))
                .axis_desc_style(font(AXIS_DESC_SIZE))
                .axis_style(AXIS_COLOR)
                .draw()
                .msg()?;
            bar.plotting_area()
                .draw(&Rectangle::new(
                    [(0.0, vr.start), (1.0, vr.end)],
                    AXIS_COLOR.stroke_width(1),
                ))
                .msg()?;
        }
        // "no value" swatch under the bar.
        if self.cells.iter().any(|c| c.value.is_none()) {
            let (_, bh) = bar_area.dim_in_pixel();
            let y = (bh as i32 - bottom + 24).min(bh as i32 - 30);
            bar_area
                .draw(&Rectangle::new([(10, y), (32, y + 22)], MISSING.filled()))
                .msg()?;
            bar_area
                .draw(&Rectangle::new(
                    [(10, y), (32, y + 22)],
                    AXIS_COLOR.stroke_width(1),
                ))
                .msg()?;
            bar_area
                .draw(&Text::new("no value", (40, y + 2), style.clone()))
                .msg()?;
        }
        Ok(())
    }
}

// ----------------------------------------------------------- scaling (log-log)

const SCALING_SIZE: (u32, u32) = (1500, 680);

/// One panel of a [`scaling`] figure: series of `(N, value)` pairs.
#[derive(Debug, Clone, Copy)]
pub struct ScalingPanel<'a> {
    /// Panel title (may be empty).
    pub title: &'a str,
    /// Vertical axis description.
    pub y_label: &'a str,
    /// The series; points with a non-finite or non-positive coordinate are
    /// skipped. `Line` and `DashedLine` are drawn with a dot at every point.
    pub series: &'a [Series<'a>],
}

/// Least-squares power law through the points with `x >= x_min` (and both
/// coordinates positive and finite): the slope `k` and intercept `c` of
/// `log10 y = k log10 x + c`, i.e. `y ≈ 10^c x^k`. None with fewer than two
/// distinct x.
pub fn loglog_fit(points: &[(f64, f64)], x_min: f64) -> Option<(f64, f64)> {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|&&(x, y)| x.is_finite() && y.is_finite() && x > 0.0 && y > 0.0 && x >= x_min)
        .map(|&(x, y)| (x.log10(), y.log10()))
        .collect();
    let n = pts.len() as f64;
    let (mx, my) = pts
        .iter()
        .fold((0.0, 0.0), |(a, b), &(x, y)| (a + x / n, b + y / n));
    let sxx: f64 = pts.iter().map(|&(x, _)| (x - mx) * (x - mx)).sum();
    let sxy: f64 = pts.iter().map(|&(x, y)| (x - mx) * (y - my)).sum();
    if pts.len() < 2 || sxx.is_nan() || sxx <= 0.0 {
        return None;
    }
    let k = sxy / sxx;
    Some((k, my - k * mx))
}

/// How cost grows with problem size: side-by-side panels on log-log axes,
/// one line with dots per series, each with its least-squares power law
/// over `x >= fit_from` ([`loglog_fit`]) drawn dashed in the same colour and
/// its exponent appended to the legend label ("label: exponent k"). The
/// horizontal ticks are the distinct x of the data, the vertical ones the
/// decades.  1500x680 px for PNG.
pub fn scaling(
    path: &Path,
    title: &str,
    x_label: &str,
    panels: &[ScalingPanel],
    fit_from: f64,
) -> Result<(), PlotError> {
    let format = format_of(path)?;
    if panels.is_empty() {
        return Err(PlotError::NoData {
            path: path.to_path_buf(),
            what: "no panels given".into(),
        });
    }
    let mut out = Vec::new();
    for (k, p) in panels.iter().enumerate() {
        let positive: Vec<Vec<(f64, f64)>> = p
            .series
            .iter()
            .map(|s| {
                s.points
                    .iter()
                    .map(|&(x, y)| {
                        if x > 0.0 && y > 0.0 {
                            (x, y)
                        } else {
                            (f64::NAN, f64::NAN)
                        }
                    })
                    .collect()
            })
            .collect();
        let series: Vec<Series> = p
            .series
            .iter()
            .zip(&positive)
            .map(|(s, pts)| Series { points: pts, ..*s })
            .collect();
        let series = clean_all(path, &series).map_err(|e| match e {
            PlotError::NoData { path, what } => PlotError::NoData {
                path,
                what: format!("panel {} ({}): {what}", k + 1, p.title),
            },
            e => e,
        })?;
        let fits = series
            .iter()
            .map(|s| loglog_fit(&s.points().collect::<Vec<_>>(), fit_from))
            .collect();
        out.push(ScalingPanelData {
            title: p.title.to_string(),
            y_label: p.y_label.to_string(),
            series,
            fits,
        });
    }
    let fig = ScalingFig {
        title,
        x_label,
        panels: out,
        fit_from,
    };
    render(path, format, SCALING_SIZE, &fig)
}

struct ScalingPanelData {
    title: String,
    y_label: String,
    series: Vec<Clean>,
    fits: Vec<Option<(f64, f64)>>,
}

struct ScalingFig<'a> {
    title: &'a str,
    x_label: &'a str,
    panels: Vec<ScalingPanelData>,
    fit_from: f64,
}

/// A linear axis in log10 units with given bold (labelled) and light
/// grid positions (plotters' `WithKeyPoints` over `f64` has no formatter).
#[derive(Clone)]
struct LogAxis {
    inner: RangedCoordf64,
    bold: Vec<f64>,
    light: Vec<f64>,
}

impl plotters::coord::ranged1d::Ranged for LogAxis {
    type ValueType = f64;
    type FormatOption = plotters::coord::ranged1d::NoDefaultFormatting;

    fn range(&self) -> Range<f64> {
        self.inner.range()
    }

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<Hint: plotters::coord::ranged1d::KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.light.clone()
        } else {
            self.bold.clone()
        }
    }
}

impl plotters::coord::ranged1d::ValueFormatter<f64> for LogAxis {
    fn format(value: &f64) -> String {
        pow10_label(*value)
    }
}

/// A tick label for `10^v`.
fn pow10_label(v: f64) -> String {
    let x = 10f64.powf(v);
    if !(1e-3..1e5).contains(&x) {
        format!("1e{}", v.round())
    } else if x >= 1.0 {
        format!("{}", x.round())
    } else {
        fmt_num(x)
    }
}

impl ScalingFig<'_> {
    fn draw_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        p: &ScalingPanelData,
    ) -> Result<(), String> {
        let area = if p.title.trim().is_empty() {
            area.clone()
        } else {
            area.titled(&p.title, font(SUBTITLE_SIZE)).msg()?
        };
        let log = |(x, y): (f64, f64)| (x.log10(), y.log10());
        let pts: Vec<(f64, f64)> = p.series.iter().flat_map(Clean::points).map(log).collect();
        let (x0, x1, y0, y1) = bbox(pts.iter().copied()).ok_or("no finite points")?;
        let xr = padded(x0, x1, 0.04);
        let mut yr = padded(y0, y1, 0.06);
        // the legend goes above the data: room for it at the top
        let labels: Vec<String> = p
            .series
            .iter()
            .zip(&p.fits)
            .map(|(s, fit)| match fit {
                Some((k, _)) => format!("{}: exponent {k:.2}", s.label),
                None => s.label.clone(),
            })
            .collect();
        let refs: Vec<&str> = labels.iter().map(String::as_str).collect();
        let (x_area, y_area, margin) = (70, 95, 16);
        let (_, lh) = legend_size(&area, &refs);
        let ph = f64::from(area.dim_in_pixel().1) - f64::from(x_area + 2 * margin);
        let f = ((lh + 16.0) / ph.max(1.0)).min(0.45);
        yr.end = yr.start + (yr.end - yr.start) / (1.0 - f);

        let mut xs: Vec<f64> = pts.iter().map(|p| p.0).collect();
        xs.sort_by(f64::total_cmp);
        xs.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        let (d0, d1) = (yr.start.ceil() as i32, yr.end.floor() as i32);
        let decades: Vec<f64> = (d0..=d1).map(f64::from).collect();
        let minor: Vec<f64> = (d0 - 1..=d1)
            .flat_map(|d| (2..10).map(move |m| f64::from(d) + f64::from(m).log10()))
            .filter(|v| yr.contains(v))
            .collect();
        let mut chart = ChartBuilder::on(&area)
            .margin(margin)
            .margin_right(30)
            .x_label_area_size(x_area)
            .y_label_area_size(y_area)
            .build_cartesian_2d(
                LogAxis {
                    inner: xr.clone().into(),
                    bold: xs,
                    light: Vec::new(),
                },
                LogAxis {
                    inner: yr.clone().into(),
                    bold: decades,
                    light: minor,
                },
            )
            .msg()?;
        chart
            .configure_mesh()
            .x_desc(self.x_label)
            .y_desc(p.y_label.as_str())
            .x_label_formatter(&|v| pow10_label(*v))
            .y_label_formatter(&|v| pow10_label(*v))
            .label_style(font(TICK_SIZE))
            .axis_desc_style(font(AXIS_DESC_SIZE))
            .bold_line_style(MESH_BOLD)
            .light_line_style(MESH_LIGHT)
            .axis_style(AXIS_COLOR)
            .draw()
            .msg()?;
        for (i, (s, label)) in p.series.iter().zip(&labels).enumerate() {
            let c = series_style(i);
            let dashed = s.kind == SeriesKind::DashedLine;
            for (k, seg) in s.segments.iter().enumerate() {
                let seg: Vec<(f64, f64)> = seg.iter().copied().map(log).collect();
                let anno = if s.kind == SeriesKind::Points {
                    chart
                        .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
                        .msg()?
                } else if dashed {
                    chart
                        .draw_series(DashedLineSeries::new(seg.clone(), 9, 6, c.stroke_width(2)))
                        .msg()?
                } else {
                    chart
                        .draw_series(LineSeries::new(seg.clone(), c.stroke_width(2)))
                        .msg()?
                };
                if k == 0 && !s.label.trim().is_empty() {
                    let mark = match s.kind {
                        SeriesKind::Line => LegendMark::Line(c, 2),
                        SeriesKind::DashedLine => LegendMark::Dashed(c, 2),
                        SeriesKind::Points => LegendMark::Dot(c),
                    };
                    add_legend(anno, label, mark);
                }
                chart
                    .draw_series(seg.iter().map(|&q| Circle::new(q, 4, c.filled())))
                    .msg()?;
            }
        }
        // the fitted power laws, thin and dashed, over the fitted range
        for (i, fit) in p.fits.iter().enumerate() {
            let Some((k, c0)) = fit else { continue };
            let a = self.fit_from.max(10f64.powf(x0)).log10();
            let line = [(a, k * a + c0), (x1, k * x1 + c0)];
            chart
                .draw_series(DashedLineSeries::new(
                    line,
                    5,
                    5,
                    series_style(i).mix(0.7).stroke_width(1),
                ))
                .msg()?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .margin(12)
            .legend_area_size(30)
            .label_font(font(LEGEND_SIZE))
            .background_style(WHITE.mix(0.88))
            .border_style(AXIS_COLOR)
            .draw()
            .msg()
    }
}

impl Figure for ScalingFig<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        _raster: bool,
    ) -> Result<(), String> {
        let area = titled(root, self.title)?;
        let cells = area.split_evenly((1, self.panels.len()));
        for (p, cell) in self.panels.iter().zip(&cells) {
            self.draw_panel(cell, p)?;
        }
        Ok(())
    }
}

// ------------------------------------------------------- log-log time series

/// Series against time on log-log axes (e.g. running estimates of a
/// Lyapunov exponent: a zero exponent's estimate falls like 1/t, a slope
/// of −1), with an optional labelled reference line `y = c / x`
/// (`reference = Some((c, label))`, dashed). Points with a non-positive or
/// non-finite coordinate are skipped (lines break there). Decades are
/// labelled on both axes, with light lines at 2-9 times each. A legend is
/// drawn when there is more than one series or a reference line (a series
/// with an empty label has no entry). Each series is given with its colour,
/// an index into the palette (so that two series can share one).
/// 1000x600 px for PNG.
pub fn loglog(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[(Series, usize)],
    reference: Option<(f64, &str)>,
) -> Result<(), PlotError> {
    let format = format_of(path)?;
    let colors: Vec<usize> = series.iter().map(|(_, c)| *c).collect();
    let series: Vec<Series> = series.iter().map(|(s, _)| *s).collect();
    let positive: Vec<Vec<(f64, f64)>> = series
        .iter()
        .map(|s| {
            s.points
                .iter()
                .map(|&(x, y)| {
                    if x > 0.0 && y > 0.0 {
                        (x, y)
                    } else {
                        (f64::NAN, f64::NAN)
                    }
                })
                .collect()
        })
        .collect();
    let series: Vec<Series> = series
        .iter()
        .zip(&positive)
        .map(|(s, pts)| Series { points: pts, ..*s })
        .collect();
    // clean_all drops series without a finite point: keep the colours in step
    let colors: Vec<usize> = series
        .iter()
        .zip(&colors)
        .filter(|(s, _)| clean(s).is_some())
        .map(|(_, c)| *c)
        .collect();
    let series = clean_all(path, &series)?;
    if let Some((c, _)) = reference
        && !(c.is_finite() && c > 0.0)
    {
        return Err(PlotError::InvalidInput {
            path: path.to_path_buf(),
            reason: format!("reference line constant {c} is not finite and positive"),
        });
    }
    let fig = LogLogFig {
        title,
        x_label,
        y_label,
        series,
        colors,
        reference,
    };
    render(path, format, TIME_SERIES_SIZE, &fig)
}

struct LogLogFig<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    series: Vec<Clean>,
    colors: Vec<usize>,
    reference: Option<(f64, &'a str)>,
}

/// Decades (bold) and 2-9 times each (light) inside `r`, in log10 units.
fn log_ticks(r: &Range<f64>) -> (Vec<f64>, Vec<f64>) {
    let (d0, d1) = (r.start.floor() as i32, r.end.ceil() as i32);
    let bold = (d0..=d1).map(f64::from).filter(|v| r.contains(v)).collect();
    let light = (d0..=d1)
        .flat_map(|d| (2..10).map(move |m| f64::from(d) + f64::from(m).log10()))
        .filter(|v| r.contains(v))
        .collect();
    (bold, light)
}

impl Figure for LogLogFig<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        _raster: bool,
    ) -> Result<(), String> {
        let area = titled(root, self.title)?;
        let log = |(x, y): (f64, f64)| (x.log10(), y.log10());
        let logged: Vec<Vec<Vec<(f64, f64)>>> = self
            .series
            .iter()
            .map(|s| {
                s.segments
                    .iter()
                    .map(|seg| seg.iter().copied().map(log).collect())
                    .collect()
            })
            .collect();
        let all = logged.iter().flatten().flatten().copied();
        let (x0, x1, y0, y1) = bbox(all).ok_or("no finite points")?;
        let xr = padded(x0, x1, 0.02);
        let mut yr = padded(y0, y1, 0.06);
        let legend = self.series.len() > 1 || self.reference.is_some();
        let mut labels: Vec<&str> = self.reference.iter().map(|(_, t)| *t).collect();
        labels.extend(self.series.iter().map(|s| s.label.as_str()));
        labels.retain(|l| !l.trim().is_empty());
        let (x_area, y_area, margin) = (70, 100, 16);
        let mut corner = None;
        if legend && !labels.is_empty() {
            let (_, lh) = legend_size(&area, &labels);
            let ph = f64::from(area.dim_in_pixel().1) - f64::from(x_area + 2 * margin);
            let f = (lh + 16.0) / ph.max(1.0);
            if f < 0.4 {
                yr.end = yr.start + (yr.end - yr.start) / (1.0 - f);
                corner = Some(SeriesLabelPosition::UpperRight);
            }
        }
        let (xb, xl) = log_ticks(&xr);
        let (yb, yl) = log_ticks(&yr);
        let mut chart = ChartBuilder::on(&area)
            .margin(margin)
            .margin_right(36)
            .x_label_area_size(x_area)
            .y_label_area_size(y_area)
            .build_cartesian_2d(
                LogAxis {
                    inner: xr.clone().into(),
                    bold: xb,
                    light: xl,
                },
                LogAxis {
                    inner: yr.clone().into(),
                    bold: yb,
                    light: yl,
                },
            )
            .msg()?;
        chart
            .configure_mesh()
            .x_desc(self.x_label)
            .y_desc(self.y_label)
            .x_label_formatter(&|v| pow10_label(*v))
            .y_label_formatter(&|v| pow10_label(*v))
            .label_style(font(TICK_SIZE))
            .axis_desc_style(font(AXIS_DESC_SIZE))
            .bold_line_style(MESH_BOLD)
            .light_line_style(MESH_LIGHT)
            .axis_style(AXIS_COLOR)
            .draw()
            .msg()?;
        let mut pts: Vec<(f64, f64)> = Vec::new();
        if let Some((c, text)) = self.reference {
            // log10 y = log10 c − log10 x
            let line = [
                (xr.start, c.log10() - xr.start),
                (xr.end, c.log10() - xr.end),
            ];
            let anno = chart
                .draw_series(DashedLineSeries::new(
                    line,
                    12,
                    7,
                    HLINE_COLOR.stroke_width(2),
                ))
                .msg()?;
            if !text.trim().is_empty() {
                add_legend(anno, text, LegendMark::Dashed(HLINE_COLOR, 2));
            }
            let n = 50;
            pts.extend((0..=n).map(|k| {
                let x = xr.start + (xr.end - xr.start) * f64::from(k) / f64::from(n);
                (x, c.log10() - x)
            }));
        }
        for ((s, segs), &ci) in self.series.iter().zip(&logged).zip(&self.colors) {
            let c = series_style(ci);
            let legend = legend && !s.label.trim().is_empty();
            for (k, seg) in segs.iter().enumerate() {
                let anno = match s.kind {
                    SeriesKind::DashedLine => chart
                        .draw_series(DashedLineSeries::new(
                            seg.iter().copied(),
                            9,
                            6,
                            c.stroke_width(2),
                        ))
                        .msg()?,
                    SeriesKind::Line => chart
                        .draw_series(LineSeries::new(seg.iter().copied(), c.stroke_width(2)))
                        .msg()?,
                    SeriesKind::Points => chart
                        .draw_series(seg.iter().map(|&p| Circle::new(p, 2, c.filled())))
                        .msg()?,
                };
                if legend && k == 0 {
                    let mark = match s.kind {
                        SeriesKind::Line => LegendMark::Line(c, 2),
                        SeriesKind::DashedLine => LegendMark::Dashed(c, 2),
                        SeriesKind::Points => LegendMark::Dot(c),
                    };
                    add_legend(anno, &s.label, mark);
                }
                pts.extend(seg.iter().copied());
            }
        }
        if legend && !labels.is_empty() {
            let pos = match corner {
                Some(pos) => pos,
                None => {
                    let (lw, lh) = legend_size(&area, &labels);
                    let (pw, ph) = chart.plotting_area().dim_in_pixel();
                    legend_corner(&pts, &xr, &yr, lw / f64::from(pw), lh / f64::from(ph))
                }
            };
            chart
                .configure_series_labels()
                .position(pos)
                .margin(12)
                .legend_area_size(30)
                .label_font(font(LEGEND_SIZE))
                .background_style(WHITE.mix(0.88))
                .border_style(AXIS_COLOR)
                .draw()
                .msg()?;
        }
        Ok(())
    }
}
