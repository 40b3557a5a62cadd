//! Heat maps on a rectangular grid with one contour level, rendered with plotters' SVG
//! backend; the CSV holds exactly the plotted grid values.

use super::plot::PlotError;
use plotters::prelude::*;

/// Values `z[j][i]` at grid points `(x[i], y[j])`, drawn as cells around each point, with the
/// contour `z = level` marked.
#[derive(Debug, Clone, PartialEq)]
pub struct Heatmap {
    /// File stem.
    pub label: String,
    /// What it shows.
    pub caption: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// Name of the plotted quantity (CSV header, colour bar).
    pub z_label: String,
    /// Grid x values, increasing.
    pub x: Vec<f64>,
    /// Grid y values, increasing.
    pub y: Vec<f64>,
    /// `z[j][i]` at `(x[i], y[j])`; non-finite where not computed.
    pub z: Vec<Vec<f64>>,
    /// The contour level (the 1% line of the validity map).
    pub level: f64,
}

/// Cell edges around increasing grid values: midpoints between neighbours, half a spacing
/// beyond the ends.
#[doc(hidden)]
pub fn edges(v: &[f64]) -> Vec<f64> {
    match v {
        [] => vec![],
        [only] => vec![only - 0.5, only + 0.5],
        _ => {
            let mut e = Vec::with_capacity(v.len() + 1);
            e.push(v[0] - 0.5 * (v[1] - v[0]));
            e.extend(v.windows(2).map(|w| 0.5 * (w[0] + w[1])));
            let n = v.len();
            e.push(v[n - 1] + 0.5 * (v[n - 1] - v[n - 2]));
            e
        }
    }
}

/// Colour of `z` on a log scale from `lo` to `hi` (viridis-like: dark blue to yellow).
fn colour(z: f64, lo: f64, hi: f64) -> RGBColor {
    if !z.is_finite() || z <= 0.0 {
        return RGBColor(200, 200, 200);
    }
    let s = ((z.ln() - lo.ln()) / (hi.ln() - lo.ln())).clamp(0.0, 1.0);
    let stops = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let pos = s * (stops.len() - 1) as f64;
    let i = (pos.floor() as usize).min(stops.len() - 2);
    let f = pos - i as f64;
    let mix = |a: f64, b: f64| (a + f * (b - a)).round() as u8;
    let (a, b) = (stops[i], stops[i + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

impl Heatmap {
    /// The CSV: `x,y,z`, one row per grid point.
    pub fn csv(&self) -> String {
        let mut out = format!("x,y,{}\n", self.z_label);
        for (j, row) in self.z.iter().enumerate() {
            for (i, z) in row.iter().enumerate() {
                out.push_str(&format!("{:e},{:e},{z:e}\n", self.x[i], self.y[j]));
            }
        }
        out
    }

    /// The cell edges where `z` crosses `level` between horizontal or vertical neighbours
    /// (the contour, as segments between cells).
    pub fn contour_segments(&self) -> Vec<((f64, f64), (f64, f64))> {
        let (xe, ye) = (edges(&self.x), edges(&self.y));
        let above = |j: usize, i: usize| self.z[j][i] > self.level;
        let mut segs = Vec::new();
        for j in 0..self.y.len() {
            for i in 0..self.x.len() {
                if i + 1 < self.x.len() && above(j, i) != above(j, i + 1) {
                    segs.push(((xe[i + 1], ye[j]), (xe[i + 1], ye[j + 1])));
                }
                if j + 1 < self.y.len() && above(j, i) != above(j + 1, i) {
                    segs.push(((xe[i], ye[j + 1]), (xe[i + 1], ye[j + 1])));
                }
            }
        }
        segs
    }

    /// The SVG document.
    ///
    /// # Errors
    /// [`PlotError`] for an empty or ragged grid or a drawing failure.
    pub fn svg(&self) -> Result<String, PlotError> {
        let ragged = self.z.len() != self.y.len() || self.z.iter().any(|r| r.len() != self.x.len());
        if self.x.is_empty() || self.y.is_empty() || ragged {
            return Err(PlotError::Empty {
                figure: self.label.clone(),
                panel: 1,
            });
        }
        let finite: Vec<f64> = self
            .z
            .iter()
            .flatten()
            .copied()
            .filter(|z| z.is_finite() && *z > 0.0)
            .collect();
        let lo = finite.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = finite.iter().copied().fold(0.0, f64::max);
        let (xe, ye) = (edges(&self.x), edges(&self.y));
        let mut buffer = String::new();
        let err = |e: &dyn std::fmt::Display| PlotError::Draw {
            figure: self.label.clone(),
            message: e.to_string(),
        };
        {
            let root = SVGBackend::with_string(&mut buffer, (860, 520)).into_drawing_area();
            root.fill(&WHITE).map_err(|e| err(&e))?;
            let (plot_area, bar_area) = root.split_horizontally(740);
            let title = format!("{}: {}", self.label, self.caption);
            let mut chart = ChartBuilder::on(&plot_area)
                .caption(title, ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(44)
                .y_label_area_size(64)
                .build_cartesian_2d(xe[0]..xe[xe.len() - 1], ye[0]..ye[ye.len() - 1])
                .map_err(|e| err(&e))?;
            // Rows at whole numbers (counts, such as small granules per gap) are labelled at
            // whole numbers only.
            let whole_rows = self.y.iter().all(|y| y.fract() == 0.0);
            let whole = |v: &f64| {
                if (v - v.round()).abs() < 1e-9 {
                    format!("{}", v.round())
                } else {
                    String::new()
                }
            };
            let mut mesh = chart.configure_mesh();
            mesh.disable_mesh()
                .x_desc(&self.x_label)
                .y_desc(&self.y_label)
                .axis_desc_style(("sans-serif", 17))
                .label_style(("sans-serif", 14));
            if whole_rows {
                mesh.y_label_formatter(&whole);
            }
            mesh.draw().map_err(|e| err(&e))?;
            let cells = self.z.iter().enumerate().flat_map(|(j, row)| {
                let (xe, ye) = (&xe, &ye);
                row.iter().enumerate().map(move |(i, &z)| {
                    Rectangle::new(
                        [(xe[i], ye[j]), (xe[i + 1], ye[j + 1])],
                        colour(z, lo, hi).filled(),
                    )
                })
            });
            chart.draw_series(cells).map_err(|e| err(&e))?;
            let contour = self.contour_segments();
            chart
                .draw_series(
                    contour
                        .iter()
                        .map(|&(a, b)| PathElement::new(vec![a, b], WHITE.stroke_width(3))),
                )
                .map_err(|e| err(&e))?;
            self.colour_bar(&bar_area, lo, hi).map_err(|e| err(&e))?;
            root.present().map_err(|e| err(&e))?;
        }
        Ok(buffer)
    }
}

impl Heatmap {
    /// The colour bar of the cells' log scale from `lo` to `hi`, labelled with the quantity and
    /// its unit, and under it the key of the contour line: both beside the map, outside the
    /// data. Nothing is drawn when no cell has a positive finite value.
    fn colour_bar<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, plotters::coord::Shift>,
        lo: f64,
        hi: f64,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0) {
            return Ok(());
        }
        // A bar of one value still gets a height.
        let hi = if hi > lo { hi } else { lo * 1.01 };
        let mut bar = ChartBuilder::on(area)
            .margin_top(48)
            .margin_bottom(120)
            .margin_left(8)
            .margin_right(18)
            .set_label_area_size(LabelAreaPosition::Right, 70)
            .build_cartesian_2d(0.0..1.0, (lo..hi).log_scale())?;
        bar.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc(&self.z_label)
            .axis_desc_style(("sans-serif", 13))
            .label_style(("sans-serif", 12))
            .y_labels(6)
            .y_label_formatter(&|v| {
                let text = format!("{v:.3}");
                text.trim_end_matches('0').trim_end_matches('.').to_string()
            })
            .draw()?;
        let steps = 64;
        let ratio = (hi / lo).powf(1.0 / f64::from(steps));
        bar.draw_series((0..steps).map(|k| {
            let (a, b) = (lo * ratio.powi(k), lo * ratio.powi(k + 1));
            Rectangle::new(
                [(0.0, a), (1.0, b)],
                colour(a.sqrt() * b.sqrt(), lo, hi).filled(),
            )
        }))?;
        let (_, height) = area.dim_in_pixel();
        let key_y = i32::try_from(height).unwrap_or(520) - 100;
        area.draw(&PathElement::new(
            vec![(8, key_y), (36, key_y)],
            BLACK.stroke_width(3),
        ))?;
        let key = [
            ("white line: the".to_string(), 10),
            (format!("level {}", self.level), 26),
            ("grey: not computed".to_string(), 48),
        ];
        for (line, dy) in key {
            area.draw(&Text::new(line, (8, key_y + dy), ("sans-serif", 12)))?;
        }
        Ok(())
    }
}
