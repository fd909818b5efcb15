//! The figures of a parameter sweep: a metric over two keys as a map of cells (seed means, each
//! cell labelled with its mean and its number of runs), and a metric over one key as a line of
//! seed means with a band of ± one standard deviation.

use plotters::prelude::*;

use crate::figures::{bounds, encode_png, ensure_font, err, FigureError, PALETTE};

/// A metric over two swept keys: `values[r * x.len() + c]` is the seed mean at `(x[c], y[r])`
/// (NaN: no finite value there) and `counts` the runs it averages.
pub struct GridMap<'a> {
    /// Title, e.g. the metric's name.
    pub title: &'a str,
    /// The x key and its values (as swept, in order).
    pub x: (&'a str, &'a [String]),
    /// The y key and its values.
    pub y: (&'a str, &'a [String]),
    /// Row-major seed means (rows: y values).
    pub values: &'a [f64],
    /// Finite runs behind each mean.
    pub counts: &'a [usize],
}

/// A sequential colour scale (dark blue → yellow), `t` in [0, 1].
fn sequential(t: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let i = (t.floor() as usize).min(STOPS.len() - 2);
    let f = t - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |p: f64, q: f64| (p + (q - p) * f).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

fn short(v: f64) -> String {
    if !v.is_finite() {
        "–".into()
    } else if v != 0.0 && (v.abs() >= 1e4 || v.abs() < 1e-3) {
        format!("{v:.2e}")
    } else {
        format!("{v:.3}")
    }
}

/// The map of a metric over two keys (empty cells grey), as PNG.
pub fn grid_map(m: &GridMap<'_>) -> Result<Vec<u8>, FigureError> {
    ensure_font();
    let (nx, ny) = (m.x.1.len().max(1), m.y.1.len().max(1));
    let (lo, hi) = m
        .values
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    let span = if hi > lo { hi - lo } else { 1.0 };
    let caption = format!(
        "{}  (seed means; colour {} … {}; cell: mean, runs)",
        m.title,
        short(lo),
        short(hi)
    );
    // Wide enough for the caption (about 8 px a character at 16 px) and 70 px a cell.
    let size = (
        (140 + 70 * nx as u32)
            .max(60 + 8 * caption.chars().count() as u32)
            .clamp(500, 2400),
        (160 + 40 * ny as u32).clamp(360, 1800),
    );
    let mut buf = vec![0u8; 3 * size.0 as usize * size.1 as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;

        let mut chart = ChartBuilder::on(&root)
            .caption(caption, ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(70)
            // A segmented range holds its end value too: 0..n−1 gives n cells.
            .build_cartesian_2d((0..nx - 1).into_segmented(), (0..ny - 1).into_segmented())
            .map_err(err)?;
        let (xs, ys) = (m.x.1, m.y.1);
        // Labels at the cells' centres, one per swept value.
        let name = |names: &[String], v: &SegmentValue<usize>| match v {
            SegmentValue::CenterOf(i) => names.get(*i).cloned().unwrap_or_default(),
            _ => String::new(),
        };
        let exact = |c: usize, r: usize| (SegmentValue::Exact(c), SegmentValue::Exact(r));
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(m.x.0)
            .y_desc(m.y.0)
            .x_labels(nx.min(24))
            .y_labels(ny.min(24))
            .x_label_formatter(&|c| name(xs, c))
            .y_label_formatter(&|r| name(ys, r))
            .label_style(("sans-serif", 12))
            .draw()
            .map_err(err)?;
        chart
            .draw_series((0..ny).flat_map(|r| {
                (0..nx).map(move |c| {
                    let v = m.values.get(r * nx + c).copied().unwrap_or(f64::NAN);
                    let colour = if v.is_finite() {
                        sequential((v - lo) / span)
                    } else {
                        RGBColor(210, 210, 210)
                    };
                    Rectangle::new([exact(c, r), exact(c + 1, r + 1)], colour.filled())
                })
            }))
            .map_err(err)?;
        if nx * ny <= 400 {
            for r in 0..ny {
                for c in 0..nx {
                    let i = r * nx + c;
                    let v = m.values.get(i).copied().unwrap_or(f64::NAN);
                    let n = m.counts.get(i).copied().unwrap_or(0);
                    let ink = if v.is_finite() && (v - lo) / span > 0.6 {
                        BLACK
                    } else if v.is_finite() {
                        WHITE
                    } else {
                        BLACK
                    };
                    let label = format!("{} ({n})", short(v));
                    let (x0, y0) = chart.backend_coord(&exact(c, r + 1));
                    let (x1, y1) = chart.backend_coord(&exact(c + 1, r));
                    let style = ("sans-serif", 11).into_font().color(&ink);
                    let (tw, th) = root.estimate_text_size(&label, &style).map_err(err)?;
                    let at = ((x0 + x1) / 2 - tw as i32 / 2, (y0 + y1) / 2 - th as i32 / 2);
                    root.draw(&Text::new(label, at, style)).map_err(err)?;
                }
            }
        }
        root.present().map_err(err)?;
    }
    encode_png(&buf, size)
}

/// A metric over one key: `(x, mean, std, runs)` per swept value, drawn as the line of means
/// with a band of ± one standard deviation over seeds.
pub fn band(
    title: &str,
    xlabel: &str,
    ylabel: &str,
    points: &[(f64, f64, f64, usize)],
) -> Result<Vec<u8>, FigureError> {
    ensure_font();
    let size = (900, 480);
    let ok: Vec<(f64, f64, f64)> = points
        .iter()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .map(|p| (p.0, p.1, if p.2.is_finite() { p.2 } else { 0.0 }))
        .collect();
    // The band's edges set the axes, padded as every other figure's.
    let edges: Vec<(f64, f64)> = ok
        .iter()
        .flat_map(|&(x, m, sd)| [(x, m - sd), (x, m + sd)])
        .collect();
    let ((x0, x1), (y0, y1)) = bounds(&[(String::new(), edges)]);
    let mut buf = vec![0u8; 3 * size.0 as usize * size.1 as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("{title}  (mean over seeds, band ± 1 s.d.)"),
                ("sans-serif", 16),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(xlabel)
            .y_desc(ylabel)
            .label_style(("sans-serif", 12))
            .draw()
            .map_err(err)?;
        let colour = PALETTE[0];
        let mut outline: Vec<(f64, f64)> = ok.iter().map(|p| (p.0, p.1 + p.2)).collect();
        outline.extend(ok.iter().rev().map(|p| (p.0, p.1 - p.2)));
        chart
            .draw_series(std::iter::once(Polygon::new(outline, colour.mix(0.25))))
            .map_err(err)?;
        chart
            .draw_series(LineSeries::new(
                ok.iter().map(|p| (p.0, p.1)),
                colour.stroke_width(2),
            ))
            .map_err(err)?;
        chart
            .draw_series(
                ok.iter()
                    .map(|p| Circle::new((p.0, p.1), 3, colour.filled())),
            )
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    encode_png(&buf, size)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inked(png: &[u8]) -> ((u32, u32), usize) {
        let img = image::load_from_memory_with_format(png, image::ImageFormat::Png)
            .unwrap()
            .to_rgb8();
        let n = img.pixels().filter(|p| p.0 != [255, 255, 255]).count();
        (img.dimensions(), n)
    }

    #[test]
    fn a_map_colours_its_cells_and_a_band_draws_its_line() {
        let xs: Vec<String> = ["0.1", "0.2", "0.3"].map(String::from).to_vec();
        let ys: Vec<String> = ["1", "2"].map(String::from).to_vec();
        let values = [0.0, 0.5, 1.0, f64::NAN, 2.0, 3.0];
        let png = grid_map(&GridMap {
            title: "m",
            x: ("brain.kappa", &xs),
            y: ("body.damping", &ys),
            values: &values,
            counts: &[3, 3, 3, 0, 3, 3],
        })
        .unwrap();
        let (size, ink) = inked(&png);
        // The cells fill most of the plot area.
        assert!(
            ink as f64 > 0.3 * (size.0 * size.1) as f64,
            "{ink} of {size:?}"
        );
        // The lowest mean is drawn dark, the highest light.
        assert_eq!(sequential(0.0), RGBColor(68, 1, 84));
        assert_eq!(sequential(1.0), RGBColor(253, 231, 37));
        let png = band(
            "m",
            "brain.kappa",
            "m",
            &[(0.1, 1.0, 0.1, 3), (0.2, 2.0, 0.2, 3), (0.3, 1.5, 0.0, 3)],
        )
        .unwrap();
        let (size, ink) = inked(&png);
        assert_eq!(size, (900, 480));
        assert!(ink > 2000, "{ink}");
    }
}
