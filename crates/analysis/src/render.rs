//! Drawing a [`Scene`] into an RGB frame without a GPU (plotters' bitmap backend): an
//! orthographic view from an azimuth and an elevation, shapes painted far to near, a time stamp,
//! and optional side panels (two channels over time with a cursor, a matrix as a heat map).

use plotters::prelude::*;
use somalab_core::{Role, Scene, Shape};

use crate::figures::{ensure_font, err, FigureError, PALETTE};

/// An orthographic camera: it looks at `center` from `azimuth` (about +Z, from +X) and
/// `elevation` (above the horizontal), and fits `span` metres into the frame's shorter side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Azimuth, degrees.
    pub azimuth_deg: f64,
    /// Elevation, degrees.
    pub elevation_deg: f64,
    /// The point at the frame's centre, m.
    pub center: [f64; 3],
    /// Metres across the shorter side of the frame.
    pub span: f64,
}

impl Camera {
    /// A camera from the front-left and a little above, framing `bounds` with a margin.
    pub fn framing(bounds: ([f64; 3], [f64; 3])) -> Self {
        let (lo, hi) = bounds;
        let center = [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k]));
        let diag = (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt();
        Camera {
            azimuth_deg: -55.0,
            elevation_deg: 20.0,
            center,
            span: (1.15 * diag).max(0.1),
        }
    }

    /// `(right, up, depth)` of a world point; depth grows towards the camera.
    pub fn project(&self, p: [f64; 3]) -> (f64, f64, f64) {
        let (a, e) = (
            self.azimuth_deg.to_radians(),
            self.elevation_deg.to_radians(),
        );
        let d = [0, 1, 2].map(|k| p[k] - self.center[k]);
        let right = [-a.sin(), a.cos(), 0.0];
        let up = [-e.sin() * a.cos(), -e.sin() * a.sin(), e.cos()];
        let toward = [e.cos() * a.cos(), e.cos() * a.sin(), e.sin()];
        let dot = |v: [f64; 3]| v[0] * d[0] + v[1] * d[1] + v[2] * d[2];
        (dot(right), dot(up), dot(toward))
    }
}

/// Two channels over time beside the body, with a cursor at `now`.
#[derive(Debug, Clone, PartialEq)]
pub struct TracePanel {
    /// Named series of `(t, value)`.
    pub series: Vec<(String, Vec<(f64, f64)>)>,
    /// Shown time range, s.
    pub window: (f64, f64),
    /// Cursor time, s.
    pub now: f64,
}

/// A matrix drawn as a heat map (row-major `rows × cols`), symmetric colour scale.
#[derive(Debug, Clone, PartialEq)]
pub struct MatrixPanel {
    /// Title above it.
    pub title: String,
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// Values, row after row.
    pub data: Vec<f64>,
    /// Largest |value| of the colour scale.
    pub scale: f64,
}

/// What goes into one frame besides the scene.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Overlay {
    /// The time stamp and any caption, drawn top left.
    pub caption: String,
    /// Channels over time.
    pub trace: Option<TracePanel>,
    /// A matrix (Ĉ).
    pub matrix: Option<MatrixPanel>,
}

fn role_color(role: Role) -> RGBColor {
    match role {
        Role::Link => RGBColor(55, 60, 72),
        Role::Base => RGBColor(165, 165, 170),
        Role::Object => PALETTE[0],
        Role::Marker => PALETTE[2],
    }
}

/// Tension colour: pale yellow at no load to deep red at full load.
fn load_color(load: f64) -> RGBColor {
    let l = load.clamp(0.0, 1.0);
    let mix = |a: f64, b: f64| (a + (b - a) * l).round() as u8;
    RGBColor(mix(250.0, 180.0), mix(200.0, 20.0), mix(90.0, 30.0))
}

fn shape_depth(cam: &Camera, s: &Shape) -> f64 {
    let mean = |ps: &[[f64; 3]]| {
        ps.iter().map(|p| cam.project(*p).2).sum::<f64>() / ps.len().max(1) as f64
    };
    match s {
        Shape::Rod { a, b, .. } | Shape::String { a, b } => mean(&[*a, *b]),
        Shape::Cable { points, .. } => mean(points),
        Shape::Ball { center, .. } => cam.project(*center).2,
        // The table is drawn first: everything stands on it.
        Shape::Slab { .. } => f64::NEG_INFINITY,
    }
}

/// Draws `scene` with `overlay` into a `width × height` RGB frame (3 bytes a pixel).
pub fn frame(
    scene: &Scene,
    cam: &Camera,
    overlay: &Overlay,
    width: u32,
    height: u32,
) -> Result<Vec<u8>, FigureError> {
    ensure_font();
    let mut buf = vec![0u8; 3 * width as usize * height as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let panels = overlay.trace.is_some() || overlay.matrix.is_some();
        let scene_w = if panels {
            (width as f64 * 0.6) as u32
        } else {
            width
        };
        let (view, side) = root.split_horizontally(scene_w);
        draw_scene(&view, scene, cam, scene_w, height)?;
        view.draw(&Text::new(
            overlay.caption.clone(),
            (8, 6),
            ("sans-serif", 16).into_font().color(&BLACK),
        ))
        .map_err(err)?;
        if panels {
            let (top, bottom) = side.split_vertically(height / 2);
            if let Some(t) = &overlay.trace {
                draw_trace(&top, t)?;
            }
            if let Some(m) = &overlay.matrix {
                draw_matrix(&bottom, m)?;
            }
        }
        root.present().map_err(err)?;
    }
    Ok(buf)
}

fn draw_scene<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    scene: &Scene,
    cam: &Camera,
    w: u32,
    h: u32,
) -> Result<(), FigureError>
where
    DB::ErrorType: 'static,
{
    let px = w.min(h) as f64 / cam.span;
    let to_px = |p: [f64; 3]| {
        let (x, y, _) = cam.project(p);
        (
            (w as f64 / 2.0 + x * px) as i32,
            (h as f64 / 2.0 - y * px) as i32,
        )
    };
    let mut order: Vec<(f64, &Shape)> = scene
        .shapes
        .iter()
        .map(|s| (shape_depth(cam, s), s))
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (_, s) in order {
        match s {
            Shape::Rod { a, b, radius, role } => {
                let width = ((2.0 * radius * px).round() as u32).max(2);
                area.draw(&PathElement::new(
                    vec![to_px(*a), to_px(*b)],
                    role_color(*role).stroke_width(width),
                ))
                .map_err(err)?;
            }
            Shape::Cable {
                points,
                load,
                slack,
            } => {
                let style = if *slack {
                    RGBColor(150, 150, 150).stroke_width(1)
                } else {
                    load_color(*load).stroke_width(2 + (3.0 * load) as u32)
                };
                area.draw(&PathElement::new(
                    points.iter().map(|p| to_px(*p)).collect::<Vec<_>>(),
                    style,
                ))
                .map_err(err)?;
            }
            Shape::Ball {
                center,
                radius,
                role,
            } => {
                let r = ((radius * px).round() as i32).max(2);
                area.draw(&Circle::new(to_px(*center), r, role_color(*role).filled()))
                    .map_err(err)?;
                area.draw(&Circle::new(to_px(*center), r, BLACK.stroke_width(1)))
                    .map_err(err)?;
            }
            Shape::String { a, b } => {
                area.draw(&PathElement::new(
                    vec![to_px(*a), to_px(*b)],
                    BLACK.stroke_width(1),
                ))
                .map_err(err)?;
            }
            Shape::Slab { center, half } => {
                let c = *center;
                let corners = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
                    .map(|(sx, sy)| to_px([c[0] + sx * half[0], c[1] + sy * half[1], c[2]]));
                area.draw(&Polygon::new(
                    corners.to_vec(),
                    RGBColor(222, 200, 160).filled(),
                ))
                .map_err(err)?;
            }
        }
    }
    Ok(())
}

fn draw_trace<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    t: &TracePanel,
) -> Result<(), FigureError>
where
    DB::ErrorType: 'static,
{
    let (lo, hi) = t
        .series
        .iter()
        .flat_map(|(_, s)| s.iter().map(|p| p.1))
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    let (lo, hi) = if lo < hi {
        (lo, hi)
    } else {
        (lo - 1.0, lo + 1.0)
    };
    let pad = 0.05 * (hi - lo);
    let (t0, t1) = if t.window.0 < t.window.1 {
        t.window
    } else {
        (t.window.0, t.window.0 + 1.0)
    };
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .x_label_area_size(28)
        .y_label_area_size(44)
        .build_cartesian_2d(t0..t1, (lo - pad)..(hi + pad))
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .label_style(("sans-serif", 11))
        .draw()
        .map_err(err)?;
    for (i, (name, s)) in t.series.iter().enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        chart
            .draw_series(LineSeries::new(
                s.iter().copied().filter(|p| p.0 <= t.now),
                color.stroke_width(1),
            ))
            .map_err(err)?
            .label(name.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], color));
    }
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(t.now, lo - pad), (t.now, hi + pad)],
            BLACK.mix(0.5).stroke_width(1),
        )))
        .map_err(err)?;
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .label_font(("sans-serif", 11))
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(err)?;
    Ok(())
}

fn draw_matrix<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    m: &MatrixPanel,
) -> Result<(), FigureError>
where
    DB::ErrorType: 'static,
{
    let (w, h) = area.dim_in_pixel();
    area.draw(&Text::new(
        m.title.clone(),
        (8, 4),
        ("sans-serif", 13).into_font().color(&BLACK),
    ))
    .map_err(err)?;
    if m.rows == 0 || m.cols == 0 {
        return Ok(());
    }
    let cell = ((w as i32 - 16) / m.cols as i32)
        .min((h as i32 - 28) / m.rows as i32)
        .max(1);
    let scale = if m.scale > 0.0 { m.scale } else { 1.0 };
    for i in 0..m.rows {
        for j in 0..m.cols {
            let v = (m.data[i * m.cols + j] / scale).clamp(-1.0, 1.0);
            // Red for positive, blue for negative, white at zero.
            let fade = |c: f64| (255.0 - (255.0 - c) * v.abs()).round() as u8;
            let color = if v >= 0.0 {
                RGBColor(fade(214.0), fade(39.0), fade(40.0))
            } else {
                RGBColor(fade(31.0), fade(119.0), fade(180.0))
            };
            let (x, y) = (8 + j as i32 * cell, 24 + i as i32 * cell);
            area.draw(&Rectangle::new(
                [(x, y), (x + cell, y + cell)],
                color.filled(),
            ))
            .map_err(err)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_camera_projects_its_axes_as_an_orthonormal_frame() {
        let cam = Camera {
            azimuth_deg: 30.0,
            elevation_deg: 40.0,
            center: [0.1, 0.2, 0.3],
            span: 1.0,
        };
        // Z up projects straight up by cos(elevation); the centre projects to the origin.
        let (x, y, _) = cam.project([0.1, 0.2, 1.3]);
        assert!(x.abs() < 1e-12 && (y - 40f64.to_radians().cos()).abs() < 1e-12);
        let (x, y, z) = cam.project([0.1, 0.2, 0.3]);
        assert_eq!((x, y, z), (0.0, 0.0, 0.0));
        // Lengths are kept: orthographic projection of a unit vector plus its depth is unit.
        let (x, y, z) = cam.project([1.1, 0.2, 0.3]);
        assert!((x * x + y * y + z * z - 1.0).abs() < 1e-12);
    }

    #[test]
    fn a_ball_is_painted_where_the_camera_puts_it() {
        let mut s = Scene::default();
        s.push(Shape::Ball {
            center: [0.0, 0.0, 0.0],
            radius: 0.05,
            role: Role::Object,
        });
        let cam = Camera {
            azimuth_deg: 0.0,
            elevation_deg: 0.0,
            center: [0.0; 3],
            span: 1.0,
        };
        let rgb = frame(&s, &cam, &Overlay::default(), 100, 80).unwrap();
        let px = |x: usize, y: usize| &rgb[3 * (y * 100 + x)..3 * (y * 100 + x) + 3];
        assert_eq!(px(50, 40), &[PALETTE[0].0, PALETTE[0].1, PALETTE[0].2]);
        assert_eq!(px(5, 75), &[255, 255, 255]);
    }
}
