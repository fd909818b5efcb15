//! Spreads over seeds: one panel per quantity, a column per configuration, a dot per seed and
//! a bar at the median (dev-robustness, docs/model/developmental.md D12).

use plotters::prelude::*;

use crate::figures::{encode_png, ensure_font, err, FigureError, PALETTE};

/// One quantity: its axis label and, per configuration, the value of every seed (non-finite
/// values, a seed that never reached it, are left out and counted in the column's label).
pub type Spread = (String, Vec<Vec<f64>>);

/// Panels of dots, one column per name in `configs`, stacked vertically.
pub fn spreads(title: &str, configs: &[String], panels: &[Spread]) -> Result<Vec<u8>, FigureError> {
    ensure_font();
    let k = configs.len().max(1);
    let size = (
        (200 + 150 * k as u32).max(700),
        60 + 240 * panels.len().max(1) as u32,
    );
    let mut buf = vec![0u8; 3 * size.0 as usize * size.1 as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root.titled(title, ("sans-serif", 22)).map_err(err)?;
        let areas = root.split_evenly((panels.len().max(1), 1));
        for (area, (ylabel, columns)) in areas.iter().zip(panels) {
            let finite = columns.iter().flatten().copied().filter(|v| v.is_finite());
            let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
            let (lo, hi) = if !lo.is_finite() {
                (0.0, 1.0)
            } else if hi - lo < 1e-12 {
                (lo - 0.5, hi + 0.5)
            } else {
                (lo - 0.08 * (hi - lo), hi + 0.08 * (hi - lo))
            };
            let names: Vec<String> = configs
                .iter()
                .zip(columns)
                .map(|(c, v)| match v.iter().filter(|x| !x.is_finite()).count() {
                    0 => c.clone(),
                    n => format!("{c} ({n} none)"),
                })
                .collect();
            let mut chart = ChartBuilder::on(area)
                .margin(8)
                .x_label_area_size(36)
                .y_label_area_size(64)
                .build_cartesian_2d(-0.5f64..(k as f64 - 0.5), lo..hi)
                .map_err(err)?;
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(k)
                .x_label_formatter(&|x| {
                    let i = x.round();
                    if (x - i).abs() < 1e-9 && i >= 0.0 {
                        names.get(i as usize).cloned().unwrap_or_default()
                    } else {
                        String::new()
                    }
                })
                .y_desc(ylabel.as_str())
                .label_style(("sans-serif", 12))
                .draw()
                .map_err(err)?;
            for (c, values) in columns.iter().enumerate() {
                let color = PALETTE[c % PALETTE.len()];
                let n = values.len().max(1) as f64;
                // Seeds side by side within the column, so equal values stay visible.
                let dots = values
                    .iter()
                    .enumerate()
                    .filter(|(_, v)| v.is_finite())
                    .map(|(s, &v)| {
                        let x = c as f64 - 0.3 + 0.6 * (s as f64 + 0.5) / n;
                        Circle::new((x, v), 3, color.filled())
                    });
                chart.draw_series(dots).map_err(err)?;
                let mut sorted: Vec<f64> =
                    values.iter().copied().filter(|v| v.is_finite()).collect();
                sorted.sort_by(f64::total_cmp);
                if !sorted.is_empty() {
                    let m = sorted.len();
                    let median = if m % 2 == 1 {
                        sorted[m / 2]
                    } else {
                        0.5 * (sorted[m / 2 - 1] + sorted[m / 2])
                    };
                    chart
                        .draw_series(LineSeries::new(
                            [(c as f64 - 0.38, median), (c as f64 + 0.38, median)],
                            BLACK.stroke_width(2),
                        ))
                        .map_err(err)?;
                }
            }
        }
        root.present().map_err(err)?;
    }
    encode_png(&buf, size)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_every_panel_with_missing_values() {
        let png = spreads(
            "t",
            &["base".into(), "eta_x0_5".into()],
            &[
                (
                    "a".into(),
                    vec![vec![1.0, 2.0, f64::NAN], vec![3.0, 3.0, 3.0]],
                ),
                ("b".into(), vec![vec![f64::NAN; 3], vec![0.5, 0.7, 0.9]]),
            ],
        )
        .unwrap();
        let img = image::load_from_memory(&png).unwrap();
        assert_eq!(img.height(), 60 + 2 * 240);
    }
}
