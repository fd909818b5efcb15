//! Figure builders (plotters, bitmap backend, bundled DejaVu font: no system fonts or display).
//! Each figure is drawn in memory and returned as PNG bytes; where it is kept is the caller's.

use std::sync::Once;

use plotters::prelude::*;
use plotters::style::FontStyle;

static FONT: Once = Once::new();

pub(crate) fn ensure_font() {
    FONT.call_once(|| {
        // The bundled font is valid TrueType; a failure here would only leave text out.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

/// Why a figure could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FigureError {
    /// The plotting backend failed while drawing.
    #[error("drawing failed: {0}")]
    Draw(String),
    /// The drawn bitmap could not be encoded as PNG.
    #[error("PNG encoding failed: {0}")]
    Encode(String),
}

impl From<FigureError> for somalab_core::Error {
    fn from(e: FigureError) -> Self {
        somalab_core::Error::Figure {
            name: String::new(),
            message: e.to_string(),
        }
    }
}

/// A named series of `(x, y)` points.
pub type Series = (String, Vec<(f64, f64)>);

/// One panel of a stacked plot: y label and its series.
pub type Panel = (String, Vec<Series>);

pub(crate) const PALETTE: [RGBColor; 10] = [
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

/// Encodes an RGB buffer drawn by the bitmap backend as PNG.
pub(crate) fn encode_png(rgb: &[u8], size: (u32, u32)) -> Result<Vec<u8>, FigureError> {
    use image::ImageEncoder;
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(rgb, size.0, size.1, image::ColorType::Rgb8)
        .map_err(|e| FigureError::Encode(e.to_string()))?;
    Ok(png)
}

pub(crate) fn bounds(series: &[Series]) -> ((f64, f64), (f64, f64)) {
    let mut x = (f64::INFINITY, f64::NEG_INFINITY);
    let mut y = (f64::INFINITY, f64::NEG_INFINITY);
    for (_, s) in series {
        for &(a, b) in s {
            if a.is_finite() && b.is_finite() {
                x = (x.0.min(a), x.1.max(a));
                y = (y.0.min(b), y.1.max(b));
            }
        }
    }
    let pad = |r: (f64, f64)| {
        if !r.0.is_finite() {
            (0.0, 1.0)
        } else if r.1 - r.0 < 1e-12 {
            (r.0 - 0.5, r.1 + 0.5)
        } else {
            let d = 0.05 * (r.1 - r.0);
            (r.0 - d, r.1 + d)
        }
    };
    (pad(x), pad(y))
}

pub(crate) fn err<E: std::fmt::Display>(e: E) -> FigureError {
    FigureError::Draw(e.to_string())
}

/// Vertically stacked panels sharing the x axis (time series).
pub fn stacked(title: &str, xlabel: &str, panels: &[Panel]) -> Result<Vec<u8>, FigureError> {
    ensure_font();
    let size = (1100, 60 + 260 * panels.len() as u32);
    let mut buf = vec![0u8; 3 * size.0 as usize * size.1 as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root.titled(title, ("sans-serif", 22)).map_err(err)?;
        let areas = root.split_evenly((panels.len().max(1), 1));
        for (area, (ylabel, series)) in areas.iter().zip(panels) {
            let ((x0, x1), (y0, y1)) = bounds(series);
            let mut chart = ChartBuilder::on(area)
                .margin(8)
                .x_label_area_size(36)
                .y_label_area_size(60)
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc(xlabel)
                .y_desc(ylabel.as_str())
                .label_style(("sans-serif", 13))
                .draw()
                .map_err(err)?;
            for (i, (name, s)) in series.iter().enumerate() {
                let color = PALETTE[i % PALETTE.len()];
                chart
                    .draw_series(LineSeries::new(s.iter().copied(), color.stroke_width(1)))
                    .map_err(err)?
                    .label(name.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color));
            }
            if series.len() > 1 && series.len() <= 12 {
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.8))
                    .border_style(BLACK)
                    .label_font(("sans-serif", 12))
                    .position(SeriesLabelPosition::UpperRight)
                    .draw()
                    .map_err(err)?;
            }
        }
        root.present().map_err(err)?;
    }
    encode_png(&buf, size)
}

/// One panel of lines.
pub fn lines(
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[Series],
) -> Result<Vec<u8>, FigureError> {
    stacked(title, xlabel, &[(ylabel.to_string(), series.to_vec())])
}

/// A path in the plane with equal axis scales (the bob seen from above, parametric plots).
pub fn path2d(
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[Series],
) -> Result<Vec<u8>, FigureError> {
    ensure_font();
    let size = (720, 720);
    let mut buf = vec![0u8; 3 * size.0 as usize * size.1 as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let ((x0, x1), (y0, y1)) = bounds(series);
        let half = 0.5 * (x1 - x0).max(y1 - y0);
        let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(cx - half..cx + half, cy - half..cy + half)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(xlabel)
            .y_desc(ylabel)
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(err)?;
        for (i, (name, s)) in series.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            chart
                .draw_series(LineSeries::new(s.iter().copied(), color.stroke_width(1)))
                .map_err(err)?
                .label(name.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color));
        }
        if series.len() > 1 {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font(("sans-serif", 12))
                .draw()
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    encode_png(&buf, size)
}

/// A line segment between two points of a plot.
pub type Segment = ((f64, f64), (f64, f64));

/// Points (small dots) with line segments over them: data and a map lattice drawn in a 2-D
/// projection (each segment joins two neighbouring codebook vectors).
pub fn points_and_segments(
    title: &str,
    xlabel: &str,
    ylabel: &str,
    points: &[(f64, f64)],
    nodes: &[(f64, f64)],
    segments: &[Segment],
) -> Result<Vec<u8>, FigureError> {
    ensure_font();
    let size = (760, 720);
    let mut buf = vec![0u8; 3 * size.0 as usize * size.1 as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let all: Vec<Series> = vec![("".into(), points.to_vec()), ("".into(), nodes.to_vec())];
        let ((x0, x1), (y0, y1)) = bounds(&all);
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(xlabel)
            .y_desc(ylabel)
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(err)?;
        let grey = RGBColor(170, 170, 170);
        chart
            .draw_series(points.iter().map(|&p| Circle::new(p, 1, grey.filled())))
            .map_err(err)?;
        for &(a, b) in segments {
            chart
                .draw_series(LineSeries::new([a, b], PALETTE[0].stroke_width(1)))
                .map_err(err)?;
        }
        chart
            .draw_series(
                nodes
                    .iter()
                    .map(|&p| Circle::new(p, 3, PALETTE[3].filled())),
            )
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    encode_png(&buf, size)
}

/// A labelled matrix for [`heatmaps`].
pub struct Heat<'a> {
    /// Caption (e.g. the time of the snapshot).
    pub label: String,
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// Row-major values.
    pub data: &'a [f64],
    /// Axis names `(columns, rows)`, e.g. `("sensor", "motor")`.
    pub axes: (&'a str, &'a str),
}

fn diverging(v: f64, scale: f64) -> RGBColor {
    let s = (v / scale).clamp(-1.0, 1.0);
    let mix = |a: f64, b: f64, t: f64| (a + (b - a) * t).round() as u8;
    if s >= 0.0 {
        RGBColor(
            mix(255.0, 178.0, s),
            mix(255.0, 24.0, s),
            mix(255.0, 43.0, s),
        )
    } else {
        let t = -s;
        RGBColor(
            mix(255.0, 33.0, t),
            mix(255.0, 102.0, t),
            mix(255.0, 172.0, t),
        )
    }
}

/// Matrices side by side on one symmetric blue–white–red scale (paper Fig. 6C).
pub fn heatmaps(title: &str, mats: &[Heat<'_>]) -> Result<Vec<u8>, FigureError> {
    ensure_font();
    let n = mats.len().max(1) as u32;
    let size = (300 * n + 40, 420);
    let mut buf = vec![0u8; 3 * size.0 as usize * size.1 as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let scale = mats
            .iter()
            .flat_map(|m| m.data.iter())
            .fold(0.0f64, |a, v| a.max(v.abs()))
            .max(1e-12);
        let root = root
            .titled(
                &format!("{title}  (colour scale ±{scale:.3})"),
                ("sans-serif", 18),
            )
            .map_err(err)?;
        let areas = root.split_evenly((1, mats.len().max(1)));
        for (area, m) in areas.iter().zip(mats) {
            let mut chart = ChartBuilder::on(area)
                .caption(&m.label, ("sans-serif", 14))
                .margin(10)
                .x_label_area_size(24)
                .y_label_area_size(30)
                .build_cartesian_2d(0..m.cols, 0..m.rows)
                .map_err(err)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc(m.axes.0)
                .y_desc(m.axes.1)
                .label_style(("sans-serif", 11))
                .draw()
                .map_err(err)?;
            chart
                .draw_series((0..m.rows).flat_map(|r| {
                    (0..m.cols).map(move |c| {
                        let v = m.data[r * m.cols + c];
                        // Row 0 at the top, as matrices are read.
                        let y = m.rows - 1 - r;
                        Rectangle::new([(c, y), (c + 1, y + 1)], diverging(v, scale).filled())
                    })
                }))
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    encode_png(&buf, size)
}

/// PNG figures placed side by side on one white canvas, top-aligned (a figure of panels drawn
/// by different functions, e.g. a sensory and a motor map of the same experience).
pub fn side_by_side(pngs: &[Vec<u8>]) -> Result<Vec<u8>, FigureError> {
    let decoded = pngs
        .iter()
        .map(|p| {
            image::load_from_memory_with_format(p, image::ImageFormat::Png)
                .map(|i| i.to_rgb8())
                .map_err(|e| FigureError::Encode(e.to_string()))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let width: u32 = decoded.iter().map(|i| i.width()).sum();
    let height = decoded.iter().map(|i| i.height()).max().unwrap_or(1);
    let mut canvas = image::RgbImage::from_pixel(width.max(1), height, image::Rgb([255, 255, 255]));
    let mut x0 = 0;
    for img in &decoded {
        for (x, y, p) in img.enumerate_pixels() {
            canvas.put_pixel(x0 + x, y, *p);
        }
        x0 += img.width();
    }
    encode_png(canvas.as_raw(), (canvas.width(), canvas.height()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Decodes a PNG and returns its size and the share of pixels that are not white.
    fn decode(png: &[u8]) -> ((u32, u32), f64) {
        let img = image::load_from_memory_with_format(png, image::ImageFormat::Png)
            .unwrap()
            .to_rgb8();
        let inked = img.pixels().filter(|p| p.0 != [255, 255, 255]).count();
        (
            img.dimensions(),
            inked as f64 / (img.width() * img.height()) as f64,
        )
    }

    #[test]
    fn figures_are_png_images_of_their_size_with_ink_on_them() {
        let s: Vec<(f64, f64)> = (0..100)
            .map(|k| (k as f64, (k as f64 * 0.1).sin()))
            .collect();
        let (size, ink) =
            decode(&lines("test", "t [s]", "y", &[("sin".into(), s.clone())]).unwrap());
        assert_eq!(size, (1100, 320));
        // Axes, labels and a line: some ink, far from a filled canvas.
        assert!(ink > 0.005 && ink < 0.5, "ink share {ink}");
        let m = [0.1, -0.2, 0.3, 0.0];
        let heat = heatmaps(
            "C",
            &[Heat {
                label: "t = 1 s".into(),
                rows: 2,
                cols: 2,
                data: &m,
                axes: ("sensor", "motor"),
            }],
        )
        .unwrap();
        assert_eq!(decode(&heat).0, (340, 420));
        let (size, ink) = decode(&path2d("path", "x", "y", &[("bob".into(), s)]).unwrap());
        assert_eq!(size, (720, 720));
        assert!(ink > 0.005, "ink share {ink}");
    }
}

/// A line of a [`three_panel`] figure: solid, or dash-dotted for targets as in [E18].
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    /// Legend text.
    pub name: String,
    /// Points.
    pub points: Vec<(f64, f64)>,
    /// Draw dashed (targets).
    pub dashed: bool,
}

fn draw_traces<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    traces: &[Trace],
    labels: (&str, &str),
    equal: bool,
) -> Result<(), FigureError>
where
    DB::ErrorType: 'static,
{
    let series: Vec<Series> = traces
        .iter()
        .map(|t| (t.name.clone(), t.points.clone()))
        .collect();
    let ((mut x0, mut x1), (mut y0, mut y1)) = bounds(&series);
    if equal {
        let half = 0.5 * (x1 - x0).max(y1 - y0);
        let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        (x0, x1, y0, y1) = (cx - half, cx + half, cy - half, cy + half);
    }
    let mut chart = ChartBuilder::on(area)
        .margin(10)
        .x_label_area_size(36)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(labels.0)
        .y_desc(labels.1)
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(err)?;
    for (i, t) in traces.iter().enumerate() {
        // A target shares the colour of the output in the same position.
        let nth = traces[..i].iter().filter(|u| u.dashed == t.dashed).count();
        let color = PALETTE[nth % PALETTE.len()];
        let anno = if t.dashed {
            chart
                .draw_series(DashedLineSeries::new(
                    t.points.iter().copied(),
                    6,
                    4,
                    color.stroke_width(2),
                ))
                .map_err(err)?
        } else {
            chart
                .draw_series(LineSeries::new(
                    t.points.iter().copied(),
                    color.stroke_width(1),
                ))
                .map_err(err)?
        };
        anno.label(t.name.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color));
    }
    if traces.len() > 1 {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 12))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(err)?;
    }
    Ok(())
}

/// The three-panel plot of [E18]'s Figs. 6–8: outputs and targets over time, the muscle
/// pressures over time, and the output against the target in the plane.
pub fn three_panel(
    title: &str,
    xlabel: &str,
    outputs: &[Trace],
    pressures: &[Trace],
    plane: &[Trace],
) -> Result<Vec<u8>, FigureError> {
    ensure_font();
    let size = (1500, 700);
    let mut buf = vec![0u8; 3 * size.0 as usize * size.1 as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root.titled(title, ("sans-serif", 22)).map_err(err)?;
        let (left, right) = root.split_horizontally(860);
        let rows = left.split_evenly((2, 1));
        draw_traces(&rows[0], outputs, (xlabel, "output"), false)?;
        draw_traces(&rows[1], pressures, (xlabel, "pressure (bar)"), false)?;
        draw_traces(&right, plane, ("x", "y"), true)?;
        root.present().map_err(err)?;
    }
    encode_png(&buf, size)
}

/// Groups of line segments, one colour per group, each segment with a dot at its end (motor
/// traces from rest, fields with the arm drawn, stage timelines). `equal` keeps the axes'
/// scales equal.
pub fn segment_groups(
    title: &str,
    labels: (&str, &str),
    groups: &[(String, Vec<Segment>)],
    equal: bool,
) -> Result<Vec<u8>, FigureError> {
    ensure_font();
    let size = (900, 760);
    let mut buf = vec![0u8; 3 * size.0 as usize * size.1 as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let all: Vec<Series> = groups
            .iter()
            .map(|(n, s)| (n.clone(), s.iter().flat_map(|(a, b)| [*a, *b]).collect()))
            .collect();
        let ((mut x0, mut x1), (mut y0, mut y1)) = bounds(&all);
        if equal {
            let half = 0.5 * (x1 - x0).max(y1 - y0);
            let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
            (x0, x1, y0, y1) = (cx - half, cx + half, cy - half, cy + half);
        }
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(labels.0)
            .y_desc(labels.1)
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(err)?;
        for (i, (name, segs)) in groups.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            for &(a, b) in segs {
                chart
                    .draw_series(LineSeries::new([a, b], color.mix(0.6).stroke_width(1)))
                    .map_err(err)?;
            }
            chart
                .draw_series(segs.iter().map(|&(_, b)| Circle::new(b, 3, color.filled())))
                .map_err(err)?
                .label(name.as_str())
                .legend(move |(x, y)| Circle::new((x + 8, y), 4, color.filled()));
        }
        if groups.len() > 1 {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font(("sans-serif", 12))
                .draw()
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    encode_png(&buf, size)
}
